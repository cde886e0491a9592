"""MuJoCo plant against the corrected and the paper model: numbers and a figure.

Replays the dynamics scenario of :func:`pipesim.study.validation.dynamics_comparison` (T_m
steps, alpha 0.3 -> 0.6 rad, 2 s) on Tables 1 and 3, zero gravity and vertical climbing, against
both analytic models; prints the relative RMS differences and writes
``docs/figures/mujoco_vs_models.png``. The paper-model numbers are reported, not asserted.

The figure: one row per case (parameter table, pipe, gravity); columns the motor torque T_m
applied to every plant, the rotor speed phi', the steering angle alpha with its target
alpha_d(t), and the axial position z. MuJoCo is the wide grey band, the corrected model the
dashed green line with circles, the paper model the dotted red line with crosses; each panel
names the relative RMS difference of each model from MuJoCo. Drawn in the style of
:data:`pipesim.study.figures.STYLE`.

Run: ``python scripts/mujoco_vs_models.py [--out FILE.png]``.
"""

from __future__ import annotations

import argparse
import functools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipesim.dynamics.corrected import CorrectedModel  # noqa: E402
from pipesim.params import load_params  # noqa: E402
from pipesim.study import validation as mv  # noqa: E402
from pipesim.study.figures import STYLE  # noqa: E402
from pipesim.study.formatting import percent  # noqa: E402

CASES = [("table1", "horizontal", False), ("table1", "vertical", True),
         ("table3", "horizontal", False), ("table3", "vertical", True)]
#: MuJoCo a wide band, each model its own dash pattern and marker (coincident curves stay visible).
PLANT_STYLE = {
    "mujoco": {"color": "0.45", "linestyle": "-", "linewidth": 3.2, "alpha": 0.55, "label": "MuJoCo plant"},
    "corrected": {"color": "tab:green", "linestyle": "--", "linewidth": 1.4, "marker": "o", "markersize": 3.2,
                  "fillstyle": "none", "label": "corrected model"},
    "paper": {"color": "tab:red", "linestyle": ":", "linewidth": 1.5, "marker": "x", "markersize": 3.2,
              "label": "paper model (Eqs. 14-16)"},
}
INPUTS = ("Inputs, the same on every plant: T_m = holding torque M g_ax R tan(alpha_d) + steps of 0.3 / 0.6 / "
          "0.2 N m at 0.8 s and 1.4 s;\nT_s from one steering law (omega = 60 rad/s) on each plant's own state, "
          "taking alpha along the smooth step alpha_d: 0.3 -> 0.6 rad between 0.5 s and 1.5 s; "
          "x0 = (0, 2 rad/s, 0.3 rad, 0), no loads.")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/figures/mujoco_vs_models.png")
    args = ap.parse_args()
    print(f"{'case':28s} {'model':9s} {'phi':>10s} {'phi_dot':>10s} {'alpha':>10s} {'z':>10s}  (relative RMS vs MuJoCo)")
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(CASES), 4, figsize=(14, 2.4 * len(CASES) + 1.4), sharex=True,
                                 layout="constrained", squeeze=False)
        for row, (name, pipe, grav) in enumerate(CASES):
            p = load_params(name)
            label = f"{name}, {pipe} pipe, {'gravity' if grav else 'no gravity'}"
            cm = CorrectedModel(p, pipe=pipe, gravity=grav)
            rrms = {}
            for against in ("corrected", "paper"):
                try:
                    r = mv.dynamics_comparison(p, pipe, gravity=grav, against=against)
                except Exception as exc:  # the paper model may fail (singular alpha): report it
                    print(f"{label:28s} {against:9s} failed: {exc}")
                    continue
                print(f"{label:28s} {against:9s} " + " ".join(f"{percent(100 * r[k]):>10s}" for k in
                                                               ("phi_rrms", "phi_dot_rrms", "alpha_rrms", "z_rrms")))
                rrms[against] = r
                s = r["series"]
                t = s["t"]
                every = max(1, len(t) // 20)
                if against == "corrected":
                    tm = [mv.profile_motor_torque(cm, tk) for tk in t]
                    axes[row, 0].plot(t, tm, color="k", linewidth=1.2, label="T_m(t), every plant")
                    axes[row, 2].plot(t, [mv.profile_alpha_ref(tk) for tk in t], color="k", linestyle="--",
                                      linewidth=1.0, label="target alpha_d(t)", zorder=5)
                    for col, y in ((1, s["x_mujoco"][:, 1]), (2, s["x_mujoco"][:, 2]), (3, s["z_mujoco"])):
                        axes[row, col].plot(t, y, **PLANT_STYLE["mujoco"])
                st = dict(PLANT_STYLE[against], markevery=every)
                for col, y in ((1, s["x_model"][:, 1]), (2, s["x_model"][:, 2]), (3, s["z_model"])):
                    axes[row, col].plot(t, y, **st)
            for col, key in ((1, "phi_dot_rrms"), (2, "alpha_rrms"), (3, "z_rrms")):
                txt = "\n".join(f"{m}: {percent(100 * r[key])}" for m, r in rrms.items())
                axes[row, col].text(0.02, 0.97, "rel. RMS vs MuJoCo\n" + txt, transform=axes[row, col].transAxes,
                                    va="top", fontsize=7, bbox={"facecolor": "white", "edgecolor": "0.8",
                                                                "alpha": 0.85})
            axes[row, 0].set_ylabel(f"{label}\nmotor torque T_m [N m]")
            axes[row, 1].set_ylabel("rotor speed phi' [rad/s]")
            axes[row, 2].set_ylabel("steering angle alpha [rad]")
            axes[row, 3].set_ylabel("axial position z [m]")
        for ax in axes[-1]:
            ax.set_xlabel("time t [s]")
        handles = [axes[0, 0].get_lines()[0], *axes[0, 2].get_lines()]
        fig.legend(handles, [h.get_label() for h in handles], loc="outside lower center", ncol=len(handles),
                   frameon=False)
        fig.suptitle("MuJoCo plant against the corrected and the paper model: the same inputs on each plant\n"
                     + INPUTS, fontsize=9)
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=110, bbox_inches="tight")
        plt.close(fig)
    print(f"figure: {out}")


if __name__ == "__main__":
    main()
