"""The MuJoCo plant's coarse operating envelope (docs/envelope.md): Table 3, rotor speed x alpha x
pipe, 5 s holds with gravity on.

    PYTHONPATH=src python scripts/envelope.py            # docs/envelope.csv, docs/figures/envelope.png (~12 s CPU)
    PYTHONPATH=src python scripts/envelope.py --figure   # the figure again from the CSV
"""

from __future__ import annotations

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipesim.params import load_params  # noqa: E402
from pipesim.study.envelope import envelope_point  # noqa: E402

DOCS = Path(__file__).resolve().parent.parent / "docs"
SPEEDS = (2.0, 5.0, 10.0, 20.0, 40.0)
ALPHAS = (0.3, 0.8)
PIPES = ("horizontal", "vertical")
T_END = 5.0
FIELDS = ("params", "pipe", "omega", "alpha", "on_wall", "failure_time", "cause", "growth_measured",
          "growth_creep", "growth_rolling", "z_rrms", "phi_dot_rrms", "cpu", "message")


def main() -> None:
    p = load_params("table3")
    rows = []
    for pipe in PIPES:
        for alpha in ALPHAS:
            for omega in SPEEDS:
                r = envelope_point(p, omega, alpha, pipe, t_end=T_END)
                rows.append(r)
                print(pipe, alpha, omega, r["cause"] or "on the wall", f"{r['failure_time']:.3f}",
                      f"{r['growth_measured']:.3g} / {r['growth_creep']:.3g}", f"{r['cpu']:.2f} s", flush=True)
    with open(DOCS / "envelope.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in FIELDS})
    figure(rows, DOCS / "figures" / "envelope.png")


def read_rows(path: Path) -> list[dict]:
    """The rows of ``docs/envelope.csv`` as :func:`main` made them (to redraw the figure)."""
    out = []
    with open(path) as f:
        for r in csv.DictReader(f):
            row = dict(r)
            for k in ("omega", "alpha", "failure_time", "growth_measured", "growth_creep", "growth_rolling"):
                row[k] = float(r[k])
            row["on_wall"] = r["on_wall"] == "True"
            out.append(row)
    return out


def figure(rows, path: Path) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    marks = {"unstable": "o", "slip": "s", "lost_wall": "x", "diverged": "D", "": "*"}
    for j, pipe in enumerate(PIPES):
        top, bot = axes[0, j], axes[1, j]
        for alpha, color in zip(ALPHAS, ("C0", "C1")):
            sel = [r for r in rows if r["pipe"] == pipe and r["alpha"] == alpha]
            w = np.array([r["omega"] for r in sel])
            tw = np.array([T_END if r["on_wall"] else r["failure_time"] for r in sel])
            top.plot(w, tw, "-", color=color, label=f"alpha {alpha}")
            for r, ti in zip(sel, tw):
                top.plot(r["omega"], ti, marks[r["cause"]], color=color, ms=8, mfc="none")
            bot.plot(w, [r["growth_creep"] for r in sel], "-", color=color, label=f"alpha {alpha}: predicted (creep model)")
            bot.plot(w, [r["growth_rolling"] for r in sel], ":", color=color, label=f"alpha {alpha}: rolling model")
            gm = [r["growth_measured"] for r in sel]
            bot.plot(w, gm, "o", color=color, mfc="none", label=f"alpha {alpha}: measured in the run")
        top.axhline(T_END, color="0.6", lw=0.8, ls="--")
        top.set_title(f"Table 3, {pipe} pipe, gravity on")
        top.set_ylabel("time on the wall [s] (5 = the whole hold)")
        top.set_xscale("log")
        top.set_ylim(0, T_END * 1.1)
        bot.set_ylabel("whirl growth rate [1/s]")
        bot.set_xlabel("rotor speed [rad/s]")
        bot.set_yscale("log")
        for ax in (top, bot):
            ax.set_xticks(SPEEDS, [f"{w:g}" for w in SPEEDS])
            ax.minorticks_off()
        top.legend(loc="upper right" if pipe == "horizontal" else "lower left", fontsize=8, title="o unstable, s slip, x lost_wall, * on wall",
                   title_fontsize=7)
        bot.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    import sys

    if sys.argv[1:] == ["--figure"]:   # redraw from the CSV
        figure(read_rows(DOCS / "envelope.csv"), DOCS / "figures" / "envelope.png")
    else:
        main()
