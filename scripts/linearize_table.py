"""The MuJoCo plant's reduced linearisation against the analytic corrected model's, and the LQR
designed on each, at several operating points (vertical pipe unless stated, gravity on).

Prints a Markdown table (docs/stability.md, section "Linearisation"): per point the agreement of
the dynamic rows of ``A_r`` (largest entry difference over the row's largest entry), of ``B_r``
(over each input's own effect), of the eigenvalues, the entries ``d phi'' / d phi'`` and ``d phi'' / d alpha`` of
both, the LQR gains' difference (Bryson weights, per row) and the seconds per point.

Run: ``PYTHONPATH=src python scripts/linearize_table.py``.
"""

from __future__ import annotations

from pipesim.params import load_params
from pipesim.stability.linearize import compare, design_lqr_pair, linearize, model_at

POINTS = (("table3", 1.0, 0.2, "vertical"), ("table3", 2.0, 0.3, "vertical"), ("table3", 5.0, 0.3, "vertical"),
          ("table3", 10.0, 0.3, "vertical"), ("table3", 5.0, 0.8, "vertical"), ("table3", 10.0, 0.8, "vertical"),
          ("table3", 20.0, 0.8, "vertical"), ("table3", 1.0, 0.2, "horizontal"), ("table3", 10.0, 0.3, "horizontal"),
          ("table1", 1.0, 0.2, "vertical"), ("table1", 5.0, 0.3, "vertical"))


def main() -> None:
    print("| params | pipe | speed [rad/s] | alpha | A_r rows | B_r columns | eigenvalues | "
          "d phi''/d phi': MuJoCo / model | d phi''/d alpha: MuJoCo / model | open-loop pair (MuJoCo) | LQR gains differ (T_m, T_s rows) | s per point |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, speed, alpha, pipe in POINTS:
        p = load_params(name)
        lin = linearize(p, speed, alpha, pipe=pipe)
        an = model_at(p, lin)
        c = compare(lin, an)
        pair = design_lqr_pair(p, lin)
        ev = c["eig_mujoco"][0]
        print(f"| {name} | {pipe} | {speed:g} | {alpha:g} | {100 * c['A_r_max']:.2f} % | {100 * c['B_r_max']:.2f} % | "
              f"{100 * c['eig_max']:.2f} % | {lin.A_r[1, 1]:.4g} / {an.A_r[1, 1]:.4g} | {lin.A_r[1, 2]:.5g} / {an.A_r[1, 2]:.5g} | "
              f"{ev.real:+.4g} ± {abs(ev.imag):.4g}j | {100 * pair.difference[0]:.3f} %, "
              f"{100 * pair.difference[1]:.3f} % | {lin.seconds:.2f} |")


if __name__ == "__main__":
    main()
