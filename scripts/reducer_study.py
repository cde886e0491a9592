"""Reducer study: the sprung legs through a radius change, MuJoCo against the spring and the corrected model.

Table 3 climbing a vertical pipe (SMC on ``phi_d = 5 t``, ``alpha_d = 0.4``) through a reducer
from ``R = b + r`` to ``R - 6 mm`` over 0.15 m (cone slope 0.04), on the MuJoCo plant with the
wall planes at the local radius (``wall_tilt=False``; the tilted cone steers the sphere wheels
off, see the README) and, for comparison, with the tilt. Along the pipe:

* each wheel's normal force against the spring's ``F_N0 + k (R - rho(z_wheel))``;
* the motor torque against the corrected model seated at the rotor ring's local radius (Eq. 13's
  friction follows ``F_N``; steady ``T_m = h_phi(phi_dot, alpha, 0)``) and against the analytic
  plant run through the same profile with the same loop;
* the climbing limit: the steering angle at which the rotor wheels' wall friction can no longer
  carry the weight, ``acos(W / (3 mu_wall F_N))`` (Coulomb; W the robot's weight), from the
  spring force along the pipe.

Writes ``docs/figures/reducer_study.png`` and ``docs/reducer_study.csv`` and prints the
largest relative F_N deviation. Run: ``python scripts/reducer_study.py``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipesim.controllers import make_controller  # noqa: E402
from pipesim.dynamics import make_model  # noqa: E402
from pipesim.params import load_params  # noqa: E402
from pipesim.pipe import Pipe  # noqa: E402
from pipesim.plants import make_plant  # noqa: E402
from pipesim.plants.mujoco_plant import MujocoPlant  # noqa: E402
from pipesim.references import PolynomialReference  # noqa: E402
from pipesim.simulate import simulate  # noqa: E402

W_RATE, ALPHA = 5.0, 0.4
DR = 0.006
Z0, Z1 = 0.25, 0.40


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/figures/reducer_study.png")
    ap.add_argument("--csv", default="docs/reducer_study.csv")
    args = ap.parse_args()
    p = load_params("table3")
    R = p.pipe_radius
    pipe = Pipe.parse({"inclination": "vertical",
                       "radius_profile": [[0.0, R], [Z0, R], [Z1, R - DR], [3.0, R - DR]]})
    t_end = round((Z1 + 0.05) / (R * math.tan(ALPHA) * W_RATE), 3)
    runs = {}
    for tilt in (False, True):
        pl = MujocoPlant(p, pipe=pipe, wall_tilt=tilt)
        smc = make_controller("smc", model=make_model("corrected", p))
        res = simulate(pl, smc, PolynomialReference(phi=(W_RATE, 0.0), alpha=(ALPHA,)), t_end=t_end,
                       x0=np.array([0.0, W_RATE, ALPHA, 0.0]))
        print(f"wall_tilt={tilt}: {res.summary_line()}")
        runs[tilt] = res
    res = runs[False]
    c = res.channels
    fn0, k = p.normal_force, p.spring_stiffness
    weight = (p.stator_mass + p.rotor_mass + 3 * (p.wheel_mass + p.leg_mass + p.stator_leg_mass
                                                  + p.stator_wheel_mass) + p.steer_input_mass) * p.gravity
    rows = []
    worst = 0.0
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for w, style in (("rotor_0", "C0"), ("rotor_1", "C1"), ("rotor_2", "C2"), ("stator_0", "C3")):
        zw = c[f"wheel_z_{w}"]
        pred = fn0 + k * (R - pipe.radius_at(p, zw))
        fn = c[f"normal_force_{w}"]
        rel = np.abs(fn[5:] / pred[5:] - 1.0)
        worst = max(worst, float(rel.max()))
        ax[0].plot(zw, fn, style, lw=1.2, label=f"MuJoCo {w}")
        ax[0].plot(zw, pred, style, ls="--", lw=0.8)
        tfn = runs[True].channels[f"normal_force_{w}"]
        ax[0].plot(runs[True].channels[f"wheel_z_{w}"], tfn, style, ls=":", lw=0.8)
    ax[0].set_ylabel("normal force [N]")
    ax[0].set_title("F_N along the reducer: MuJoCo (solid), F_N0 + k (R - rho) (dashed), tilted planes (dotted)",
                    fontsize=9)
    ax[0].legend(fontsize=7)
    # motor torque against the corrected model seated at the rotor ring's local radius
    zr = c["wheel_z_rotor_0"]
    rho = pipe.radius_at(p, zr)
    steady = np.array([make_model("corrected", p, pipe=Pipe(radius=float(r))).bias(
        np.array([0.0, W_RATE, ALPHA, 0.0]))[0] for r in rho[::20]])
    tm = c["motor_torque"]
    ax[1].plot(zr, tm, "C0", lw=0.8, label="MuJoCo T_m (SMC)")
    ax[1].plot(zr[::20], steady, "k--", lw=1.2, label="corrected model, seated at rho(z): steady T_m")
    ana = simulate(make_plant("analytic", p, pipe=pipe), make_controller("smc", model=make_model("corrected", p)),
                   PolynomialReference(phi=(W_RATE, 0.0), alpha=(ALPHA,)), t_end=t_end,
                   x0=np.array([0.0, W_RATE, ALPHA, 0.0]))
    print(f"analytic plant (corrected, re-seated along the profile): {ana.summary_line()}")
    za = ana.channels["z"] + p.ring_spacing
    ax[1].plot(za, ana.u[:, 0], "C1", lw=0.8, ls="-.", label="analytic plant in the profile, T_m (SMC)")
    n = min(len(tm), len(ana.u))
    print(f"T_m analytic plant vs MuJoCo: max rel. difference {100 * np.max(np.abs(ana.u[10:n, 0] / tm[10:n] - 1)):.2f} %")
    ax[1].set_ylabel("T_m [N m]")
    ax[1].legend(fontsize=7)
    fn_pred = fn0 + k * (R - rho)
    limit = np.arccos(np.clip(weight / (3 * p.wall_friction * fn_pred), -1, 1))
    ax[2].plot(zr, limit, "C4", label="climbing limit acos(W / (3 mu F_N(z)))")
    ax[2].axhline(ALPHA, color="k", lw=0.8, ls=":", label="alpha of this run")
    ax[2].set_ylabel("alpha [rad]")
    ax[2].set_xlabel("axial position of the rotor wheels [m]")
    ax[2].legend(fontsize=7)
    for a in ax:
        a.axvspan(Z0, Z1, color="0.9", zorder=0)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    for i in range(0, len(res.t), 10):
        rows.append([res.t[i], zr[i], rho[i], c["normal_force_rotor_0"][i], fn_pred[i], tm[i], limit[i]])
    np.savetxt(args.csv, np.array(rows), delimiter=",", fmt="%.6g",
               header="t_s,z_rotor_m,rho_m,F_N_rotor_0_N,F_N_spring_N,T_m_Nm,climb_limit_alpha_rad", comments="")
    print(f"largest |F_N / (F_N0 + k dr) - 1| over the run (wall_tilt=False, 4 wheels): {100 * worst:.2f} %")
    print(f"climbing limit: {limit[0]:.4f} rad at R, {limit[-1]:.4f} rad at R - {1e3 * DR:g} mm")
    print(f"wrote {args.out} and {args.csv}")


if __name__ == "__main__":
    main()
