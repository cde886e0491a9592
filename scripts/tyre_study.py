"""What the tyre law (pipesim.tyres) is and what it changes: the CSVs behind docs/tyres.md.

Writes, into ``--out`` (default ``docs/``):

* ``tyres_coefficients.csv``: each shipped material's tyre on each table's wheels (patch, Kalker's
  coefficients, C_y, C_x, C_z, sigma) and the creep model's verdict ``k / C`` against its threshold;
* ``tyres_bench.csv``: the single-wheel bench (imposed creepages; the wall's force from the
  carriage's dynamics against the law) and the standing wheel under side loads;
* ``tyres_holding.csv``: holding still in a vertical pipe, both tables, rigid against tyre;
* ``tyres_stability.csv``: MuJoCo's Floquet exponents on tyres against Kane's 3-D model with the
  same creep (Table 3, horizontal, zero gravity, no spin moment), with the wall planes normal to
  the legs (the plant's default) and to the pipe at the fast points;
* ``tyres_gentle.csv``: the gentle corner (pipesim.study.validation.dynamics_comparison) on
  rigid wheels, on tyres, and on tyres without the spin moment;
* ``tyres_adams.csv``: the ADAMS study's SMC and FL runs (Eq. 61, Eq. 60 drag at 4 m/s) on the
  three;
* ``tyres_features.csv``: SMC, FL and LQR over a 3 mm deposit (rotor-wheel path, stator-wheel line)
  and through 1 mm reducers (slope 0.05, 0.01) on the three.

Run: ``PYTHONPATH=src python scripts/tyre_study.py [--out DIR]`` (about 2 minutes).
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from pipesim.errors import SimulationFailure
from pipesim.params import load_params, with_overrides
from pipesim.tyres import materials, tyre_of

URETHANE = {"tyre_law": "creep", "wheel_material": "urethane"}
NO_SPIN = {**URETHANE, "spin_creep_scale": 0.0}
VARIANTS = {"rigid": {}, "tyre": URETHANE, "tyre, no spin moment": NO_SPIN}


def _write(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {path} ({len(rows)} rows)")


def coefficients() -> list[dict]:
    from pipesim.stability.rolling import RollingGeometry, rolling_speed_creep_threshold

    rows = []
    for table in ("table1", "table3"):
        p = load_params(table)
        thr = rolling_speed_creep_threshold(RollingGeometry.from_params(p), 0.3, p.normal_force / p.spring_stiffness)
        for mat in materials():
            t = tyre_of(with_overrides(p, {"tyre_law": "creep", "wheel_material": mat}))
            rows.append({"table": table, "wheel_material": mat, "wall_material": t.wall_material,
                         "patch_c_mm": round(t.patch.c * 1e3, 4), "aspect": round(t.aspect, 4),
                         "C11": round(t.kalker[0], 3), "C22": round(t.kalker[1], 3),
                         "lateral_creep_N": round(t.lateral, 2), "longitudinal_creep_N": round(t.longitudinal, 2),
                         "spin_creep_Nm2": f"{t.spin:.4g}", "relaxation_length_mm": round(t.relaxation_length * 1e3, 4),
                         "k_over_C_per_m": round(p.spring_stiffness / t.lateral, 3),
                         "threshold_alpha0.3_per_m": round(thr, 3),
                         "creep_model": "stable" if p.spring_stiffness / t.lateral > thr else "whirls"})
    return rows


def bench() -> list[dict]:
    from pipesim.multibody.tyre_bench import bench_of
    from pipesim.tyres import steady_forces

    b = bench_of(with_overrides(load_params("table3"), URETHANE))
    rows = []
    for cr in [(0.005, 0, 0), (0.02, 0, 0), (0, 0.01, 0), (0, 0.03, 0), (0.01, -0.02, 0), (0, 0, 2.0), (0, 0, 10.0),
               (0.5, 0, 0), (0.3, 0.3, 0)]:
        r = b.roll(cr, speed=1.0, normal_force=15.0)
        law = steady_forces(b.tyre, r.creepages, r.normal_force)
        rows.append({"case": "rolling 1 m/s", "nu_y": cr[0], "nu_x": cr[1], "psi_per_m": cr[2],
                     "F_y_N": f"{r.forces[0]:.6g}", "F_x_N": f"{r.forces[1]:.6g}", "M_z_Nm": f"{r.forces[2]:.6g}",
                     "law_F_y_N": f"{law[0]:.6g}", "law_F_x_N": f"{law[1]:.6g}", "law_M_z_Nm": f"{law[2]:.6g}",
                     "creep_speed_m_s": ""})
    for side in (5.0, 15.0, 30.0):
        h = b.hold(side, normal_force=15.0, duration=1.0 if side < 22.5 else 0.2, window=0.5 if side < 22.5 else 0.05)
        rows.append({"case": f"standing, side load {side:g} N", "nu_y": "", "nu_x": "", "psi_per_m": "",
                     "F_y_N": f"{h.callback_forces[0]:.6g}", "F_x_N": "", "M_z_Nm": "", "law_F_y_N": "",
                     "law_F_x_N": "", "law_M_z_Nm": "", "creep_speed_m_s": f"{h.creep_speed:.3g}"})
    return rows


def holding() -> list[dict]:
    from pipesim.study.holding import holding_creep

    rows = []
    for table in ("table1", "table3"):
        for law, over in (("rigid", {}), ("tyre", URETHANE)):
            p = with_overrides(load_params(table), over)
            for alpha in (0.0, 0.3, 0.6, 0.9, 1.1, 1.2):
                try:
                    r = holding_creep(p, alpha, t_end=2.0)
                    z = f"{r['z_dot'] * 1e3:.3g}"
                except SimulationFailure as exc:
                    z = f"failed: {exc.cause}"
                rows.append({"table": table, "law": law, "alpha": alpha, "z_dot_mm_s": z})
    return rows


def stability_rows() -> list[dict]:
    from pipesim.stability.analysis import stability
    from pipesim.stability.held import OperatingPoint
    from pipesim.stability.mujoco_linear import floquet

    p = with_overrides(load_params("table3"), NO_SPIN)
    rows = []
    for alpha in (0.3, 0.8):
        for w in (2.0, 10.0, 40.0, 100.0):
            k = stability(p, w, alpha, plant="kane")
            f = stability(p, w, alpha, plant="mujoco")
            kl = k.rates[np.argmax(k.rates.real)]
            fl = f.rates[np.argmax(f.rates.real)]
            row = {"alpha": alpha, "omega": w, "kane": f"{kl.real:+.4f}{abs(kl.imag):+.3f}i",
                   "mujoco_leg_normal": f"{fl.real:+.4f}{abs(fl.imag):+.3f}i",
                   "ratio": round(fl.real / kl.real, 4), "mujoco_pipe_normal": ""}
            if w >= 40:
                try:
                    g = floquet(p, OperatingPoint(w, alpha), shoot=2,
                                plant_options={"wall_normal": "pipe", "wall_update": "step"})
                    gl = g.rates[g.physical()[0]]
                    row["mujoco_pipe_normal"] = f"{gl.real:+.4f}{abs(gl.imag):+.3f}i"
                except ValueError as exc:     # the shooting did not find the orbit
                    row["mujoco_pipe_normal"] = f"not found: {str(exc)[:60]}"
            rows.append(row)
            print(row, flush=True)
    return rows


def gentle() -> list[dict]:
    from pipesim.study import validation as mv

    rows = []
    for table in ("table1", "table3"):
        for pipe, g in (("horizontal", False), ("vertical", True)):
            for name, over in VARIANTS.items():
                r = mv.dynamics_comparison(with_overrides(load_params(table), over), pipe, gravity=g)
                rows.append({"table": table, "pipe": pipe, "gravity": g, "wheels": name,
                             **{k: f"{r[k] * 100:.3g}" for k in ("phi_rrms", "phi_dot_rrms", "alpha_rrms", "z_rrms")}})
    return rows


def adams() -> list[dict]:
    from pipesim.runs import RunSpec, execute

    rows = []
    for ctrl in ("smc", "fl"):
        for name, over in VARIANTS.items():
            spec = RunSpec(params="table3", plant="mujoco", controller=ctrl, reference="eq61", drag="eq60",
                           flow_speed=4.0, t_end=4.0, set=dict(over))
            res = execute(spec)
            rows.append({"controller": ctrl, "wheels": name, "summary": res.summary_line()})
    return rows


def features() -> list[dict]:
    """SMC, FL and LQR (each on the corrected model with the plant's tyre) climbing a vertical pipe on
    ``phi_d = 5 t``, ``alpha_d = 0.4`` for 3 s over one pipe feature: a 3 mm cap on rotor wheel 0's
    path (placed where the model's own screw puts that wheel: with tyres the creep shortens the
    pitch), a 3 mm cap on stator wheel 0's line, and 1 mm reducers of slope 0.05 and 0.01 (walls
    tilted, the plant's default); Table 3 on rigid wheels, tyres, tyres without the spin moment, and
    table3_actuated on rigid wheels and tyres."""
    from pipesim.controllers import make_controller
    from pipesim.dynamics import make_model
    from pipesim.pipe import Pipe
    from pipesim.plants.mujoco_plant import MujocoPlant
    from pipesim.references import PolynomialReference
    from pipesim.simulate import simulate

    ref = PolynomialReference(phi=(5.0, 0.0), alpha=(0.4,))
    rows = []
    sets = [("table3", name, over) for name, over in VARIANTS.items()]
    # the actuated set (motors' reflected inertias, a steering drive); its contact patch is the
    # rigid law's scrub, which a tyre replaces with its own spin moment
    sets += [("table3_actuated", "rigid", {}),
             ("table3_actuated", "tyre", {**URETHANE, "contact_patch_radius": 0.0})]
    for table, name, over in sets:
        p = with_overrides(load_params(table), over)
        model = make_model("corrected", p, pipe="vertical")
        lam = float(model.axial_velocity(np.array([0.0, 5.0, 0.4, 0.0]))) / 5.0     # advance per radian
        z_dep = 0.30
        theta = (z_dep - p.ring_spacing) / lam
        cap = {"height": 0.003, "length": 0.015, "width": 0.25, "shape": "cap"}
        R = p.pipe_radius
        pipes = {
            "deposit on a rotor-wheel path": {"inclination": "vertical", "deposits": [{"z": z_dep, "angle": theta, **cap}]},
            "deposit on a stator-wheel line": {"inclination": "vertical", "deposits": [{"z": 0.15, "angle": 0.0, **cap}]},
            "1 mm reducer, slope 0.05": {"inclination": "vertical", "radius_profile": [[0.25, R], [0.27, R - 0.001]]},
            "1 mm reducer, slope 0.01": {"inclination": "vertical", "radius_profile": [[0.25, R], [0.35, R - 0.001]]},
        }
        for feature, pipe_table in pipes.items():
            for ctrl in ("smc", "fl", "lqr"):
                plant = MujocoPlant(p, pipe=Pipe.parse(pipe_table))
                c = make_controller(ctrl, model=make_model("corrected", p, pipe="vertical"))
                res = simulate(plant, c, ref, t_end=3.0)
                rows.append({"params": table, "wheels": name, "feature": feature, "controller": ctrl,
                             "outcome": res.status if hasattr(res, "status") else "",
                             "summary": res.summary_line(), "z_end_m": f"{float(res.channels['z'][-1]):.4f}"
                             if hasattr(res, "channels") and "z" in res.channels else ""})
                print(rows[-1], flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs"))
    ap.add_argument("--only", nargs="*", default=None, help="coefficients bench holding stability gentle adams")
    args = ap.parse_args()
    parts = {"coefficients": coefficients, "bench": bench, "holding": holding, "stability": stability_rows,
             "gentle": gentle, "adams": adams, "features": features}
    for name, fn in parts.items():
        if args.only is None or name in args.only:
            _write(args.out / f"tyres_{name}.csv", fn())


if __name__ == "__main__":
    main()
