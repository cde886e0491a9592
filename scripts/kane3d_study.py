"""The dynamic 3-D model (Kane's method) against MuJoCo: docs/kane3d_sweep.csv, docs/kane3d_timeconst.csv.

* ``kane3d_sweep.csv``: Table 1 and 3, alpha 0.3 and 0.8, rotor speed 2-40 rad/s, three pipes
  (horizontal without gravity, horizontal and vertical with gravity): MuJoCo's Floquet exponent
  (leading, and the offset of its orbit), MuJoCo's lateral creep ``B / R`` read at the operating
  point, and the exponents of the 3-D model rolling without slip (``kane_rolling``), of the 3-D
  model with MuJoCo's creep (``kane_creep``, leading and second, steady offset and tilt) and of
  the kinematic creep model without inertia (``creep_model``, rolling.creep_exponents).
* ``kane3d_timeconst.csv``: Table 3, alpha 0.3, 10-40 rad/s, no gravity: MuJoCo's contact time
  constant 2, 1, 0.5, 0.25 ms (timestep 0.5, 0.5, 0.25, 0.125 ms): the difference between
  MuJoCo and the 3-D creep model against ``omega * timeconst``.
* ``kane3d_speed.csv``: the 3-D creep model alone, Table 3, alpha 0.3 and 0.8, 0.05-400 rad/s
  (MuJoCo's creep of 10 rad/s): the four whirl exponents against rotor speed, beside the creep
  model's without inertia (figure ``figures/kane3d_eigenvalues.png``).
* ``kane3d_kalker.csv``: wheels with a rolling-speed creep law (Kalker) at ``k / C`` 2 and 5 times
  the quasi-static threshold: the largest growth of the 3-D model against speed (the critical
  speed where inertia destabilises what the creep model without inertia calls stable).
* ``kane3d_critical.csv``: that critical speed (``alpha`` 0.3, ``C`` fixed) against leg
  stiffness, preload and leg damping.

About 25 minutes on one core (MuJoCo's shooting where gravity acts across the pipe dominates).

    PYTHONPATH=src python scripts/kane3d_study.py [--quick] [--out DIR] [--only sweep,timeconst,speed]
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pipesim.multibody.mjcf import ContactSettings
from pipesim.params import load_params
from pipesim.stability.held import HeldScrew, OperatingPoint
from pipesim.stability.kane3d import Kane3D
from pipesim.stability.mujoco_linear import floquet
from pipesim.stability.rolling import (RollingGeometry, creep_exponents, floquet_exponents,
                                       rolling_speed_creep_threshold)

CASES = (("horizontal", False), ("horizontal", True), ("vertical", True))


def _write(rows, path):
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, restval="")
        w.writeheader()
        w.writerows(rows)


def _print(row):
    print(" ".join(f"{k}={v:.5g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)


def _mujoco(p, w, alpha, pipe, gravity, opts=None):
    opts = opts or {}
    t0 = time.perf_counter()
    fl = floquet(p, OperatingPoint(w, alpha, pipe, gravity), **opts)
    sec = time.perf_counter() - t0
    held = HeldScrew(p, OperatingPoint(fl.omega, alpha, pipe, gravity), **opts)
    held.start(0.1, max_offset=math.inf)
    return fl, held.creep_coefficients(), sec


def sweep(speeds, out_csv, tables=("table3", "table1"), alphas=(0.3, 0.8), resume=False):
    """``resume``: keep the rows of an existing ``out_csv`` and run only the missing points."""
    rows = _read(out_csv) if resume and Path(out_csv).exists() else []

    def done(table, alpha, pipe, gravity, w):
        return any(r["table"] == table and float(r["alpha"]) == alpha and r["pipe"] == pipe
                   and int(r["gravity"]) == int(gravity) and abs(float(r["speed"]) / w - 1.0) < 0.01 for r in rows)

    for table in tables:
        p = load_params(table)
        geo = RollingGeometry.from_params(p)
        for alpha in alphas:
            kappa = floquet_exponents(geo, alpha).kappa[0]
            for pipe, gravity in CASES:
                for w in speeds:
                    if done(table, alpha, pipe, gravity, w):
                        continue
                    try:
                        fl, c, sec = _mujoco(p, w, alpha, pipe, gravity)
                    except ValueError as exc:     # MuJoCo's shooting did not find the orbit
                        row = {"table": table, "alpha": alpha, "pipe": pipe, "gravity": int(gravity), "speed": w,
                               "mujoco_error": str(exc)}
                        rows.append(row)
                        _print(row)
                        _write(rows, out_csv)
                        continue
                    top = fl.physical()[0]
                    s_mj = fl.rates[top]
                    t0 = time.perf_counter()
                    roll = Kane3D(p, contact="rolling", pipe=pipe, gravity=gravity).screw(fl.omega, alpha)
                    cr = Kane3D(p, contact="creep", creep=c, pipe=pipe, gravity=gravity).screw(fl.omega, alpha)
                    ksec = time.perf_counter() - t0
                    tr = cr.transverse()
                    s1 = tr[0]
                    rest = [r for r in tr if abs(r - s1) > 1e-6 * abs(s1) and abs(r - np.conj(s1)) > 1e-6 * abs(s1)]
                    nc = creep_exponents(geo, alpha, fl.omega, p.spring_stiffness, p.normal_force, c)[0]
                    row = {
                        "table": table, "alpha": alpha, "pipe": pipe, "gravity": int(gravity), "speed": fl.omega,
                        "mujoco_growth": s_mj.real, "mujoco_frequency": abs(s_mj.imag), "mujoco_kind": fl.kinds[top],
                        "mujoco_offset_x": fl.offset[0], "mujoco_offset_y": fl.offset[1],
                        "mujoco_tilt_x": fl.offset[2], "mujoco_tilt_y": fl.offset[3],
                        "creep_rotor_wheel": float(np.mean(c[:3])), "creep_stator_wheel": float(np.mean(c[3:])),
                        "kinematic_growth": (kappa * fl.omega).real,
                        "kane_rolling_growth": roll.rates[0].real, "kane_rolling_frequency": abs(roll.rates[0].imag),
                        "kane_creep_growth": s1.real, "kane_creep_frequency": abs(s1.imag),
                        "kane_creep_second": rest[0].real if rest else float("nan"),
                        "kane_offset_x": cr.steady["offset"][0], "kane_offset_y": cr.steady["offset"][1],
                        "kane_tilt_x": cr.steady["tilt"][0], "kane_tilt_y": cr.steady["tilt"][1],
                        "creep_model_growth": nc.real, "creep_model_frequency": abs(nc.imag),
                        "ratio_mujoco_kane_creep": s_mj.real / s1.real,
                        "ratio_mujoco_creep_model": s_mj.real / nc.real,
                        "eig_error_mujoco_kane_creep": abs(complex(s_mj.real, abs(s_mj.imag)) - complex(s1.real, abs(s1.imag))) / abs(s1),
                        "floquet_seconds": sec, "kane_seconds": ksec, "mujoco_error": "",
                    }
                    rows.append(row)
                    _print(row)
                    _write(rows, out_csv)
    return rows


def timeconst(speeds, out_csv):
    p = load_params("table3")
    C = ContactSettings()
    rows = []
    for tc, dt in ((2e-3, 5e-4), (1e-3, 5e-4), (5e-4, 2.5e-4), (2.5e-4, 1.25e-4)):
        contact = replace(C, timeconst=tc)          # the wheel contacts only
        opts = {"plant_options": {"timestep": dt, "contact": contact}}
        for w in speeds:
            fl, c, sec = _mujoco(p, w, 0.3, "horizontal", False, opts)
            s_mj = fl.rates[fl.physical()[0]]
            s = Kane3D(p, contact="creep", creep=c).screw(fl.omega, 0.3).transverse()[0]
            row = {"timeconst": tc, "timestep": dt, "speed": fl.omega, "omega_timeconst": fl.omega * tc,
                   "mujoco_growth": s_mj.real, "mujoco_frequency": abs(s_mj.imag),
                   "kane_creep_growth": s.real, "kane_creep_frequency": abs(s.imag),
                   "creep_rotor_wheel": c[0], "creep_stator_wheel": c[3],
                   "growth_deficit": 1.0 - s_mj.real / s.real, "frequency_excess": abs(s_mj.imag) / abs(s.imag) - 1.0,
                   "floquet_seconds": sec}
            rows.append(row)
            _print(row)
            _write(rows, out_csv)
    return rows


def _whirls(lin, n=4):
    """The ``n`` offset/tilt exponents of largest real part (the whirls; the lateral slips'
    relaxations, -1e4 1/s and faster at MuJoCo's creep, come after them)."""
    tr = lin.transverse()
    return tr[np.argsort(-tr.real)][:n]


def speed_sweep(speeds, out_csv):
    """Eigenvalues against rotor speed (the Whipple-benchmark plot): the four whirl exponents of
    the 3-D model with MuJoCo's creep (read at 10 rad/s), beside the kinematic creep model's."""
    p = load_params("table3")
    geo = RollingGeometry.from_params(p)
    rows = []
    for alpha in (0.3, 0.8):
        held = HeldScrew(p, OperatingPoint(10.0, alpha))
        held.start(0.1)
        c = held.creep_coefficients()
        k3 = Kane3D(p, contact="creep", creep=c)
        for w in speeds:
            lin = k3.screw(float(w), alpha)
            s = _whirls(lin)
            nc = creep_exponents(geo, alpha, w, p.spring_stiffness, p.normal_force, c)
            row = {"alpha": alpha, "speed": w, "largest_growth": lin.largest_growth()}
            for i in range(4):
                row[f"kane_{i}_re"], row[f"kane_{i}_im"] = s[i].real, s[i].imag
            for i in range(4):
                row[f"creep_model_{i}_re"], row[f"creep_model_{i}_im"] = nc[i].real, nc[i].imag
            row.update({"kinematic_growth": (floquet_exponents(geo, alpha).kappa[0] * w).real,
                        "creep_rotor_wheel": c[0], "creep_stator_wheel": c[3]})
            rows.append(row)
            _print(row)
    _write(rows, out_csv)
    return rows


def kalker(speeds, out_csv, factors=(2.0, 5.0)):
    """Wheels with a rolling-speed creep law ``F = -C s / v`` (``c_i = C / v_i``), ``k / C`` a
    factor above the quasi-static stability threshold (rolling.rolling_speed_creep_threshold):
    the creep model without inertia is stable at every speed, the 3-D model finds the speed
    where inertia takes over (the largest growth of all its modes)."""
    p = load_params("table3")
    geo = RollingGeometry.from_params(p)
    rows = []
    for alpha in (0.3, 0.8):
        thr = rolling_speed_creep_threshold(geo, alpha, p.normal_force / p.spring_stiffness)
        v = np.array([geo.R / math.cos(alpha)] * 3 + [geo.R * abs(math.tan(alpha))] * 3)
        for fac in factors:
            C = p.spring_stiffness / (fac * thr)
            for w in speeds:
                c = C / (v * w)
                lin = Kane3D(p, contact="creep", creep=c).screw(float(w), alpha)
                i = int(np.argmax([r.real if k != "neutral" else -np.inf for r, k in zip(lin.rates, lin.kinds)]))
                nc = creep_exponents(geo, alpha, float(w), p.spring_stiffness, p.normal_force, c)[0]
                row = {"alpha": alpha, "k_over_C_threshold": thr, "k_over_C": fac * thr, "C": C, "speed": w,
                       "kane_growth": lin.rates[i].real, "kane_frequency": abs(lin.rates[i].imag),
                       "kane_kind": lin.kinds[i], "creep_model_growth": nc.real}
                rows.append(row)
                _print(row)
    _write(rows, out_csv)
    return rows


def critical_speed(rows):
    """Bisect-free estimate: linear interpolation of the growth's first sign change per (alpha, factor)."""
    out = {}
    keys = sorted({(r["alpha"], r["k_over_C"]) for r in rows})
    for key in keys:
        sel = [r for r in rows if (r["alpha"], r["k_over_C"]) == key]
        for a, b in zip(sel, sel[1:]):
            if a["kane_growth"] < 0 <= b["kane_growth"]:
                out[key] = a["speed"] + (b["speed"] - a["speed"]) * (-a["kane_growth"]) / (b["kane_growth"] - a["kane_growth"])
                break
    return out


def figure(speed_rows, sweep_rows, path):
    """Eigenvalues against rotor speed: real (solid) and imaginary (dashed) parts of the 3-D
    creep model's four whirl exponents, the creep model's without inertia (thin), MuJoCo's
    leading Floquet exponent (circles), Table 3, zero gravity."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6), sharey=False)
    for ax, alpha in zip(axes, (0.3, 0.8)):
        sel = [r for r in speed_rows if float(r["alpha"]) == alpha]
        sp = np.array([float(r["speed"]) for r in sel])
        for i in range(4):
            re = np.array([float(r[f"kane_{i}_re"]) for r in sel])
            im = np.array([float(r[f"kane_{i}_im"]) for r in sel])
            ax.plot(sp, re / sp, "-", color="C0", label="3-D model: Re s / phi_dot" if i == 0 else None)
            ax.plot(sp, np.abs(im) / sp, "--", color="C1", label="|Im s| / phi_dot" if i == 0 else None)
            cre = np.array([float(r[f"creep_model_{i}_re"]) for r in sel])
            ax.plot(sp, cre / sp, ":", color="k", lw=0.8, label="creep model, no inertia" if i == 0 else None)
        mj = [r for r in sweep_rows if r["table"] == "table3" and float(r["alpha"]) == alpha
              and r["pipe"] == "horizontal" and int(r["gravity"]) == 0]
        msp = np.array([float(r["speed"]) for r in mj])
        ax.plot(msp, [float(r["mujoco_growth"]) / w for r, w in zip(mj, msp)], "o", mfc="none", color="C3",
                label="MuJoCo Floquet: Re")
        ax.plot(msp, [float(r["mujoco_frequency"]) / w for r, w in zip(mj, msp)], "s", mfc="none", color="C3",
                label="MuJoCo Floquet: |Im|")
        ax.set_xscale("log")
        ax.set_ylim(-0.8, 0.8) if alpha < 0.5 else ax.set_ylim(-1.2, 1.4)   # the low-speed decay runs off below
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("rotor speed phi_dot [rad/s]")
        ax.set_title(f"table3, alpha {alpha:g}: whirl exponents per unit rotor speed", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("exponent / phi_dot [1/rad]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _read(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def critical_vs_legs(out_csv, alpha=0.3, factor=2.0):
    """Critical speed of the Kalker-creep robot (C fixed at ``factor`` times the nominal
    threshold's k / C) against leg stiffness, leg damping and preload, by bisection of the 3-D
    model's largest growth between 10 and 2000 rad/s (``inf``: stable up to 2000)."""
    from pipesim.params import with_overrides

    p0 = load_params("table3")
    geo = RollingGeometry.from_params(p0)
    v = np.array([geo.R / math.cos(alpha)] * 3 + [geo.R * abs(math.tan(alpha))] * 3)
    C = p0.spring_stiffness / (factor * rolling_speed_creep_threshold(geo, alpha, p0.normal_force / p0.spring_stiffness))
    variants = [("nominal", {}, 1.0), ("spring_stiffness x0.3", {"spring_stiffness": 900.0}, 1.0),
                ("spring_stiffness x3", {"spring_stiffness": 9000.0}, 1.0),
                ("normal_force x0.5", {"normal_force": 7.5}, 1.0), ("normal_force x2", {"normal_force": 30.0}, 1.0),
                ("leg damping x0.2", {}, 0.2), ("leg damping x5", {}, 5.0), ("leg damping 0", {}, 0.0)]
    rows = []
    for name, over, damp in variants:
        p = with_overrides(p0, {k: str(val) for k, val in over.items()}) if over else p0
        k3 = Kane3D(p, contact="creep", creep=C / v)
        k3.bd = replace(k3.bd, leg_damping=tuple(d * damp for d in k3.bd.leg_damping))

        def top(w):
            k3.creep = C / (v * w)
            return k3.screw(float(w), alpha).largest_growth()

        lo, hi = 10.0, 2000.0
        if top(lo) > 0:
            crit = float("nan")
        elif top(hi) < 0:
            crit = math.inf
        else:
            for _ in range(14):
                mid = math.sqrt(lo * hi)
                lo, hi = (mid, hi) if top(mid) < 0 else (lo, mid)
            crit = math.sqrt(lo * hi)
        thr = rolling_speed_creep_threshold(geo, alpha, p.normal_force / p.spring_stiffness)
        row = {"variant": name, "alpha": alpha, "C": C, "k_over_C": p.spring_stiffness / C,
               "k_over_C_threshold": thr, "leg_damping_rotor": k3.bd.leg_damping[0], "critical_speed": crit}
        rows.append(row)
        _print(row)
    _write(rows, out_csv)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="Table 3, alpha 0.3, 10 rad/s only")
    ap.add_argument("--out", default="docs")
    ap.add_argument("--resume", action="store_true", help="sweep: keep the rows already in kane3d_sweep.csv")
    ap.add_argument("--only", default="sweep,timeconst,speed,kalker,critical",
                    help="comma-separated parts: sweep, timeconst, speed, kalker, critical, figure (redraw only)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    parts = set(args.only.split(","))
    if "sweep" in parts:
        if args.quick:
            sweep((10.0,), out / "kane3d_sweep.csv", tables=("table3",), alphas=(0.3,))
        else:
            sweep((2.0, 5.0, 10.0, 20.0, 40.0), out / "kane3d_sweep.csv", resume=args.resume)
    if "timeconst" in parts:
        timeconst((10.0,) if args.quick else (10.0, 20.0, 40.0), out / "kane3d_timeconst.csv")
    if "speed" in parts:
        speed_sweep((0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 40, 100, 200, 400), out / "kane3d_speed.csv")
    if "speed" in parts or "figure" in parts:
        figure(_read(out / "kane3d_speed.csv"), _read(out / "kane3d_sweep.csv"), out / "figures" / "kane3d_eigenvalues.png")
    if "critical" in parts:
        critical_vs_legs(out / "kane3d_critical.csv")
    if "kalker" in parts:
        rows = kalker((10, 50, 100, 120, 140, 160, 180, 200, 300, 400), out / "kane3d_kalker.csv")
        for (alpha, ratio), w in critical_speed(rows).items():
            print(f"critical speed alpha {alpha:g}, k/C {ratio:.3g} 1/m: {w:.4g} rad/s")


if __name__ == "__main__":
    main()
