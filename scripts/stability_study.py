"""Stability study behind docs/stability.md: growth rates of steady screw motion.

Writes into ``docs/`` (or ``--out``):

* ``stability_sweep.csv``: per table, alpha and rotor speed, MuJoCo's Floquet exponents (the
  two leading non-neutral ones), the growth measured in a MuJoCo run from a 1 um stator offset,
  the rolling model's exponents, and the creep model's (rolling model plus MuJoCo's own lateral
  creep coefficients ``B / R``, read at the operating point);
* ``stability_sensitivity.csv``: Table 3, alpha 0.3, 2 and 10 rad/s: MuJoCo's leading exponent
  with leg stiffness, preload, leg damping, masses and contact settings changed one at a time,
  beside the creep model's (with MuJoCo's creep coefficients read at each setting) and its
  onset speed;
* ``figures/stability_growth.png``: growth rate per unit rotor speed against rotor speed.

Zero gravity, horizontal pipe, speed and steering held (see pipesim.stability.held).
About 10 minutes on one core (the 0.5 rad/s points take 20-60 s each); ``--quick``: 2, 10 rad/s.

    PYTHONPATH=src python scripts/stability_study.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pipesim.multibody.mjcf import ContactSettings
from pipesim.params import load_params, with_overrides
from pipesim.stability.held import HeldScrew, OperatingPoint
from pipesim.stability.measured import measure_growth
from pipesim.stability.mujoco_linear import floquet
from pipesim.stability.rolling import RollingGeometry, creep_exponents, floquet_exponents, onset_speed


def _leg_damping(factor):
    def edit(m):
        for k in range(3):
            for kind in ("rotor", "stator"):
                m.dof_damping[m.joint(f"{kind}_leg_{k}_slide").dofadr[0]] *= factor
    return edit


def sweep(speeds, out_csv):
    rows = []
    for table in ("table3", "table1"):
        p = load_params(table)
        geo = RollingGeometry.from_params(p)
        for alpha in (0.3, 0.8, -0.3):
            kin = floquet_exponents(geo, alpha).kappa
            for w in speeds:
                t0 = time.perf_counter()
                fl = floquet(p, OperatingPoint(w, alpha))
                sec = time.perf_counter() - t0
                idx = fl.physical()
                s1 = fl.rates[idx[0]]
                # the next mode: not the leading one's conjugate, not the stator's (neutral) roll
                rest = [fl.rates[i] for i in idx[1:] if abs(fl.rates[i] - np.conj(s1)) > 1e-6 * abs(s1)
                        and abs(fl.rates[i]) > 1e-3]
                s2 = rest[0] if rest else complex("nan")
                try:
                    g = measure_growth(p, OperatingPoint(fl.omega, alpha))
                    meas, window = g.rate, f"{g.window[0]:.2f}-{g.window[1]:.2f}"
                except ValueError as exc:
                    meas, window = float("nan"), str(exc)
                k1 = kin[0] * fl.omega
                k2 = kin[3] * fl.omega
                held = HeldScrew(p, OperatingPoint(fl.omega, alpha))
                held.start()
                creep = held.creep_coefficients()
                cr = creep_exponents(geo, alpha, fl.omega, p.spring_stiffness, p.normal_force, creep)[0]
                row = {"table": table, "alpha": alpha, "speed": fl.omega,
                       "mujoco_growth": s1.real, "mujoco_frequency": abs(s1.imag), "mujoco_kind": fl.kinds[idx[0]],
                       "mujoco_second": s2.real, "measured_growth": meas, "measured_window_s": window,
                       "model_growth": k1.real, "model_frequency": abs(k1.imag), "model_second": k2.real,
                       "creep_model_growth": cr.real, "creep_model_frequency": abs(cr.imag),
                       "creep_rotor_wheel": creep[0], "creep_stator_wheel": creep[3],
                       "ratio_mujoco_model": s1.real / k1.real, "ratio_mujoco_creep_model": s1.real / cr.real,
                       "floquet_seconds": sec}
                rows.append(row)
                _print_row(row)
    return _write_csv(rows, out_csv)


def _print_row(row) -> None:
    print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)


def _write_csv(rows, out_csv):
    """Write ``rows`` (dicts with the same keys) to ``out_csv``; returns ``rows``."""
    with open(out_csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return rows


def sensitivity(speeds, out_csv):
    p0 = load_params("table3")
    C = ContactSettings()
    variants = [
        ("base", p0, {}),
        ("spring_stiffness x0.3", with_overrides(p0, {"spring_stiffness": 900.0}), {}),
        ("spring_stiffness x3", with_overrides(p0, {"spring_stiffness": 9000.0}), {}),
        ("normal_force x0.5", with_overrides(p0, {"normal_force": 7.5}), {}),
        ("normal_force x2", with_overrides(p0, {"normal_force": 30.0}), {}),
        ("leg damping x0.2", p0, {"model_edit": _leg_damping(0.2)}),
        ("leg damping x5", p0, {"model_edit": _leg_damping(5.0)}),
        ("stator_mass x2", with_overrides(p0, {"stator_mass": 2.4}), {}),
        ("wheel_mass x3", with_overrides(p0, {"wheel_mass": 0.036}), {}),
        ("contact timeconst 2e-3 s", p0, {"plant_options": {"contact": replace(C, timeconst=2e-3)}}),
        ("contact timeconst 5e-4 s, dt 2.5e-4 s", p0, {"plant_options": {
            "contact": replace(C, timeconst=5e-4, equality_timeconst=5e-4, friction_timeconst=5e-4),
            "timestep": 2.5e-4}}),
        ("impratio 10", p0, {"plant_options": {"contact": replace(C, impratio=10.0)}}),
        ("impratio 1000", p0, {"plant_options": {"contact": replace(C, impratio=1000.0)}}),
        ("noslip_iterations 10", p0, {"plant_options": {"contact": replace(C, noslip_iterations=10)}}),
    ]
    rows = []
    for name, p, opts in variants:
        geo = RollingGeometry.from_params(p)
        kin = floquet_exponents(geo, 0.3).kappa[0]
        for w in speeds:
            fl = floquet(p, OperatingPoint(w, 0.3), **opts)
            i = fl.physical()[0]
            held = HeldScrew(p, OperatingPoint(fl.omega, 0.3), **opts)
            held.start()
            creep = held.creep_coefficients()
            cr = creep_exponents(geo, 0.3, fl.omega, p.spring_stiffness, p.normal_force, creep)[0]
            row = {"variant": name, "speed": fl.omega, "mujoco_growth": fl.rates[i].real,
                   "mujoco_frequency": abs(fl.rates[i].imag), "model_growth": kin.real * fl.omega,
                   "creep_model_growth": cr.real, "creep_rotor_wheel": creep[0], "creep_stator_wheel": creep[3],
                   "onset_speed_creep_model": onset_speed(geo, 0.3, p.spring_stiffness, p.normal_force, creep)}
            rows.append(row)
            _print_row(row)
    return _write_csv(rows, out_csv)


def figure(rows, path):
    """Growth rate per unit rotor speed against the speed: the rolling model's is a constant
    (kappa); MuJoCo's creep lowers it at low speed, where the creep model's dotted line follows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 5), sharey=True)
    for ax, table in zip(axes, ("table3", "table1")):
        for alpha, colour in ((0.3, "C0"), (0.8, "C1"), (-0.3, "C2")):
            sel = [r for r in rows if r["table"] == table and float(r["alpha"]) == alpha]
            sp = np.array([float(r["speed"]) for r in sel])
            get = lambda key: np.array([float(r[key]) for r in sel]) / sp  # noqa: E731
            ax.plot(sp, get("model_growth"), "-", color=colour, label=f"alpha {alpha:g}: rolling model")
            ax.plot(sp, get("creep_model_growth"), ":", color=colour, label="  + MuJoCo's creep")
            ax.plot(sp, get("mujoco_growth"), "o", color=colour, mfc="none", label="  MuJoCo Floquet")
            ax.plot(sp, get("measured_growth"), "x", color=colour, label="  MuJoCo run")
        ax.set_xscale("log")
        ax.set_xlabel("rotor speed [rad/s]")
        ax.set_title(f"{table}: zero gravity, speed and alpha held", fontsize=9)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("growth rate / rotor speed [1/rad]")
    axes[0].set_ylim(-0.15, 1.15)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.2, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=7)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="docs")
    ap.add_argument("--skip-sensitivity", action="store_true")
    ap.add_argument("--figure-only", action="store_true", help="redraw the figure from stability_sweep.csv")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.figure_only:
        with open(out / "stability_sweep.csv") as fh:
            figure(list(csv.DictReader(fh)), out / "figures" / "stability_growth.png")
        return
    speeds = (2.0, 10.0) if args.quick else (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0)
    rows = sweep(speeds, out / "stability_sweep.csv")
    figure(rows, out / "figures" / "stability_growth.png")
    if not args.skip_sensitivity:
        sensitivity((2.0, 10.0), out / "stability_sensitivity.csv")


if __name__ == "__main__":
    main()
