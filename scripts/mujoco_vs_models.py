"""MuJoCo plant against the corrected and the paper model: numbers and a figure.

Replays the dynamics scenario of :func:`pipesim.study.validation.dynamics_comparison` (T_m
steps, alpha 0.3 -> 0.6 rad, 2 s) on Tables 1 and 3, zero gravity and vertical climbing, against
both analytic models; prints the relative RMS differences and writes
``docs/figures/mujoco_vs_models.png``. The paper-model numbers are reported, not asserted.

Run: ``python scripts/mujoco_vs_models.py [--out FILE.png]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipesim.study import validation as mv  # noqa: E402
from pipesim.params import load_params  # noqa: E402

CASES = [("table1", "horizontal", False), ("table1", "vertical", True),
         ("table3", "horizontal", False), ("table3", "vertical", True)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/figures/mujoco_vs_models.png")
    args = ap.parse_args()
    fig, axes = plt.subplots(len(CASES), 3, figsize=(13, 2.6 * len(CASES)), sharex=True)
    print(f"{'case':28s} {'model':9s} {'phi':>8s} {'phi_dot':>8s} {'alpha':>8s} {'z':>8s}  (relative RMS vs MuJoCo)")
    for row, (name, pipe, grav) in enumerate(CASES):
        p = load_params(name)
        label = f"{name} {pipe}{'' if grav else ' (no g)'}"
        for against, style in (("corrected", "-"), ("paper", ":")):
            try:
                r = mv.dynamics_comparison(p, pipe, gravity=grav, against=against)
            except Exception as exc:  # the paper model may fail (singular alpha): report it
                print(f"{label:28s} {against:9s} failed: {exc}")
                continue
            print(f"{label:28s} {against:9s} {r['phi_rrms']:8.4f} {r['phi_dot_rrms']:8.4f} "
                  f"{r['alpha_rrms']:8.4f} {r['z_rrms']:8.4f}")
            s = r["series"]
            if against == "corrected":
                axes[row, 0].plot(s["t"], s["x_mujoco"][:, 1], "k-", lw=2.5, alpha=0.4, label="MuJoCo")
                axes[row, 1].plot(s["t"], s["x_mujoco"][:, 2], "k-", lw=2.5, alpha=0.4)
                axes[row, 2].plot(s["t"], s["z_mujoco"], "k-", lw=2.5, alpha=0.4)
            axes[row, 0].plot(s["t"], s["x_model"][:, 1], style, label=against)
            axes[row, 1].plot(s["t"], s["x_model"][:, 2], style)
            axes[row, 2].plot(s["t"], s["z_model"], style)
        axes[row, 0].set_ylabel(label + "\nphi_dot [rad/s]", fontsize=8)
        axes[row, 1].set_ylabel("alpha [rad]")
        axes[row, 2].set_ylabel("z [m]")
    axes[0, 0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"figure: {out}")


if __name__ == "__main__":
    main()
