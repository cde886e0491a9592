"""Domains of attraction (Figs. 13-14) on the full grids of the shipped specs (docs/doa.md).

Runs (or resumes) ``doa_matlab`` (analytic corrected model, 33 x 33), ``doa_paper`` (SMC on the
paper model, 9 x 9) and ``doa_mujoco`` (MuJoCo plant, 15 x 15), each cell at 1.75 s and 3.5 s,
then writes the heat maps, the measured extents beside the paper's, the horizon check and one
compact CSV of cells per spec into ``docs/``::

    PYTHONPATH=src nice -n 10 python scripts/doa_grids.py --runs runs/doa   # resumable; ~20 min CPU
    PYTHONPATH=src python scripts/doa_grids.py --runs runs/doa --docs-only  # the docs from the summaries

The same grids one by one: ``pipesim sweep doa_matlab --out runs/doa/doa_matlab --resume``.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

from pipesim.study.claims import Sweep, _doa
from pipesim.study.scenarios import scenario_run_keys
from pipesim.sweeps import load_sweep, read_summary, run_sweep
from pipesim.sweeps.doa import doa_maps, map_label, plot_maps

SPECS = ("doa_matlab", "doa_paper", "doa_mujoco")
DOCS = Path(__file__).resolve().parents[1] / "docs"
#: The paper's extents [rad] (text on Figs. 13-14): (alpha, phi); inf: the whole workspace.
PAPER = {"smc": (math.inf, math.inf), "lqr": (1.0, 15.0)}
CELL_COLUMNS = ("variant", "t_end", "offset.phi", "offset.alpha", "outcome", "failure_cause", "phi_err_final",
                "alpha_err_final", "phi_overshoot", "alpha_overshoot")


def _g(v: str) -> str:
    try:
        return f"{float(v):.4g}"
    except ValueError:
        return v


def _ext(v: float, edge: float) -> str:
    return f">= {edge:g} (whole grid)" if math.isinf(v) else f"{v:.3g}"


def _paper(variant: str) -> str:
    a, p = PAPER["smc" if variant.startswith("smc") else "lqr"]
    return "whole workspace" if math.isinf(a) else f"{a:g} / {p:g}"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", default="runs/doa", help="folder of the sweeps' outputs (one sub-folder per spec)")
    ap.add_argument("--docs-only", action="store_true", help="do not run; write the docs from the summaries")
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args(argv)
    runs = Path(args.runs)
    (DOCS / "figures").mkdir(parents=True, exist_ok=True)
    (DOCS / "doa").mkdir(parents=True, exist_ok=True)
    extents, horizon = [], []
    for name in SPECS:
        spec = load_sweep(name, scenario_run=scenario_run_keys)
        out = runs / name
        if not args.docs_only:
            run_sweep(spec, out, workers=args.workers, resume=True, progress=True)
        rows = read_summary(out / "summary.csv")
        sw = Sweep(spec, rows, complete=len(rows) == len(spec.members))
        maps = doa_maps(spec, rows)
        plot_maps([(map_label(m), m) for m in maps.values()], f"{spec.title}: outcome by initial offset",
                  DOCS / "figures" / f"{name}.png", cols=2)
        variants = [v for a in spec.axes if a.key == "variant" for v in a.values]
        for v in variants:
            d = _doa(sw, v)
            if d is None:
                continue
            extents.append({"sweep": name, "variant": v, "t_end": d["t_end"], "cells": d["cells"],
                            "attracted": d["attracted"], "converging": d["converging"], "failed": d["failed"],
                            "alpha_attracted": d["alpha_att"], "phi_attracted": d["phi_att"],
                            "alpha_converging": d["alpha_conv"], "phi_converging": d["phi_conv"],
                            "alpha_edge": d["alpha_edge"], "phi_edge": d["phi_edge"],
                            "failures": "; ".join(d["causes"]), "paper_alpha_phi": _paper(v)})
            if "horizon_same" in d:
                horizon.append({"sweep": name, "variant": v, "t_end": d["t_end"] / 2, "t_end_doubled": d["t_end"],
                                "same_outcome": d["horizon_same"], "cells": d["cells"]})
        with open(DOCS / "doa" / f"{name}_cells.csv", "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(CELL_COLUMNS)
            for r in rows:
                w.writerow([_g(r.get(c, "")) if c not in ("variant", "outcome", "failure_cause") else r.get(c, "")
                            for c in CELL_COLUMNS])
        print(f"{name}: {len(rows)}/{len(spec.members)} members -> docs/figures/{name}.png")
    for fname, tab in (("doa_extent.csv", extents), ("doa_horizon.csv", horizon)):
        if not tab:
            continue
        with open(DOCS / "doa" / fname, "w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=list(tab[0]), lineterminator="\n")
            w.writeheader()
            w.writerows(tab)
    print("\n| grid | controller | horizon | alpha: within tolerance / converging [rad] | "
          "phi: within tolerance / converging [rad] | cells attracted / converging / failed | paper alpha / phi [rad] |")
    print("|---|---|---|---|---|---|---|")
    for e in extents:
        print(f"| {e['sweep']} | {e['variant']} | {e['t_end']:g} s | {_ext(e['alpha_attracted'], e['alpha_edge'])} / "
              f"{_ext(e['alpha_converging'], e['alpha_edge'])} | {_ext(e['phi_attracted'], e['phi_edge'])} / "
              f"{_ext(e['phi_converging'], e['phi_edge'])} | {e['attracted']} / {e['converging']} / {e['failed']} of "
              f"{e['cells']} | {e['paper_alpha_phi']} |")
    print("\n| grid | controller | cells with the same outcome at 1.75 s and 3.5 s |\n|---|---|---|")
    for h in horizon:
        print(f"| {h['sweep']} | {h['variant']} | {h['same_outcome']} of {h['cells']} |")


if __name__ == "__main__":
    main()
