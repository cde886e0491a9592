"""Domains of attraction from a sweep over ``offset.phi`` x ``offset.alpha`` (Figs. 13-14).

:func:`doa_extents` measures, for each map (one per value of the other axes, e.g. variant and
``t_end``), the largest offset from which every member is attracted along each axis through the
origin (contiguous from 0: ``alpha`` at ``phi`` offset 0, ``phi`` at ``alpha`` offset 0), beside
the paper's extents (LQR about 1 rad in alpha and 15 rad in phi; SMC the whole workspace).
:func:`draw_doa` writes ``doa.png`` (heat maps coloured by outcome, one per map, the extents in
each title) and ``doa_extent.csv``. A ``t_end`` axis with a horizon and its double shows whether
the verdicts depend on the horizon: :func:`horizon_agreement` counts the cells whose outcome is the
same at both.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from pipesim.sweeps.metrics import OUTCOMES

__all__ = ["is_doa", "doa_maps", "doa_extents", "horizon_agreement", "draw_doa", "plot_maps", "map_label",
           "PAPER_EXTENTS"]

#: The paper's domains of attraction [rad] (Figs. 13-14): LQR ~1 rad in alpha, 15 rad in phi;
#: SMC the whole workspace (inf).
PAPER_EXTENTS = {"lqr": (15.0, 1.0), "smc": (math.inf, math.inf)}
_COLOURS = {"attracted": "#2ca02c", "not attracted": "#bcbd22", "diverged": "#d62728", "lost wall": "#9467bd",
            "slip": "#ff7f0e", "singular limit": "#1f77b4", "failed": "#7f7f7f", "interrupted": "#ffffff"}


def is_doa(spec) -> bool:
    """Whether ``spec`` has grid axes ``offset.phi`` and ``offset.alpha``."""
    keys = {a.key for a in spec.axes if not a.random}
    return {"offset.phi", "offset.alpha"} <= keys


def doa_maps(spec, rows: list[dict[str, str]]) -> dict[tuple, dict[str, Any]]:
    """``{other axes' values: {"phi": (n,), "alpha": (m,), "outcome": (m, n) object array}}``."""
    others = [a.key for a in spec.axes if a.key not in ("offset.phi", "offset.alpha")]
    phis = sorted({float(v) for a in spec.axes if a.key == "offset.phi" for v in a.values})
    alphas = sorted({float(v) for a in spec.axes if a.key == "offset.alpha" for v in a.values})
    maps: dict[tuple, dict[str, Any]] = {}
    for r in rows:
        k = tuple(r[o] for o in others)
        m = maps.setdefault(k, {"phi": np.array(phis), "alpha": np.array(alphas), "others": dict(zip(others, k)),
                                "outcome": np.full((len(alphas), len(phis)), "", dtype=object)})
        m["outcome"][alphas.index(float(r["offset.alpha"])), phis.index(float(r["offset.phi"]))] = r["outcome"]
    return maps


def _extent(values: np.ndarray, ok: np.ndarray) -> float:
    """Largest |v| with every grid value between 0 and +-|v| attracted (0 if the origin is not;
    ``inf`` if the whole axis is)."""
    if ok.all():
        return math.inf
    i0 = int(np.argmin(np.abs(values)))
    if not ok[i0]:
        return 0.0
    ext = 0.0
    for side in (1, -1):
        j, best = i0, 0.0
        while 0 <= j + side < len(values) and ok[j + side]:
            j += side
            best = abs(values[j])
        ext = best if side == 1 else min(ext, best)
    return ext


def doa_extents(m: dict[str, Any]) -> tuple[float, float]:
    """``(phi extent, alpha extent)`` [rad] of one map (see the module docstring)."""
    ok = m["outcome"] == "attracted"
    ia = int(np.argmin(np.abs(m["alpha"])))
    ip = int(np.argmin(np.abs(m["phi"])))
    return _extent(m["phi"], ok[ia, :]), _extent(m["alpha"], ok[:, ip])


def horizon_agreement(maps: dict[tuple, dict[str, Any]]) -> list[tuple[str, float, float, int, int]]:
    """For maps differing only in ``t_end`` (a horizon T and 2 T): ``(label, T, 2T, cells with
    the same outcome, cells)``."""
    out = []
    by = {}
    for m in maps.values():
        o = dict(m["others"])
        if "t_end" not in o:
            return []
        t = float(o.pop("t_end"))
        by.setdefault(tuple(sorted(o.items())), {})[t] = m
    for k, ms in by.items():
        ts = sorted(ms)
        for t in ts:
            if 2 * t in ms:
                same = int(np.sum(ms[t]["outcome"] == ms[2 * t]["outcome"]))
                out.append((", ".join(v for _, v in k), t, 2 * t, same, ms[t]["outcome"].size))
    return out


def _paper(label: str) -> str:
    for k, (p, a) in PAPER_EXTENTS.items():
        if k in label:
            f = lambda v: "whole" if math.isinf(v) else f"{v:g}"  # noqa: E731
            return f"paper: phi {f(p)}, alpha {f(a)} rad"
    return ""


def plot_maps(maps: list[tuple[str, dict[str, Any]]], title: str, path: str | Path, cols: int = 3,
              pdf: bool = False) -> Path:
    """Heat maps ``[(label, map)]`` (maps of :func:`doa_maps`) coloured by outcome, one panel each,
    the measured extents (:func:`doa_extents`) and the paper's in each title, one legend; PNG at
    ``path`` (and a PDF beside it with ``pdf``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    n = len(maps)
    cols = min(cols, n)
    nrows = math.ceil(n / cols)
    fig, axs = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.6 * nrows + 0.6), squeeze=False)
    cmap = ListedColormap([_COLOURS[o] for o in OUTCOMES])
    fmt = lambda v: "all" if math.isinf(v) else f"{v:.3g}"  # noqa: E731
    for ax, (label, m) in zip(axs.flat, maps):
        code = np.vectorize(lambda o: OUTCOMES.index(o) if o in OUTCOMES else np.nan, otypes=[float])(m["outcome"])
        ax.pcolormesh(m["phi"], m["alpha"], code, cmap=cmap, vmin=-0.5, vmax=len(OUTCOMES) - 0.5, shading="nearest")
        pe, ae = doa_extents(m)
        ax.set_title(f"{label}\nmeasured: phi {fmt(pe)}, alpha {fmt(ae)} rad\n{_paper(label)}", fontsize=8)
        ax.set_xlabel("initial phi offset [rad]")
        ax.set_ylabel("initial alpha offset [rad]")
    for ax in list(axs.flat)[n:]:
        ax.axis("off")
    present = sorted({o for _, m in maps for o in m["outcome"].ravel() if o}, key=OUTCOMES.index)
    fig.legend(handles=[Patch(color=_COLOURS[o], label=o) for o in present], loc="lower center", ncol=len(present),
               fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.6 / (3.6 * nrows + 0.6), 1, 0.97))
    path = Path(path)
    fig.savefig(path, dpi=110)
    if pdf:
        fig.savefig(path.with_suffix(".pdf"))
    plt.close(fig)
    return path


def map_label(m: dict[str, Any]) -> str:
    """``"smc_corrected, t_end 3.5 s"``: a map's other axes."""
    return ", ".join(f"{v}" if k == "variant" else f"{k} {v} s" if k == "t_end" else f"{k} {v}"
                     for k, v in m["others"].items())


def draw_doa(spec, summary: str | Path, out_dir: str | Path) -> Path:
    """``doa.png`` and ``doa_extent.csv`` into ``out_dir`` from the sweep's ``summary.csv`` (and
    ``doa_horizon.csv`` with a ``t_end`` axis of a horizon and its double)."""
    from pipesim.sweeps.engine import read_summary

    out_dir = Path(out_dir)
    maps = doa_maps(spec, read_summary(summary))
    ext_rows = []
    for m in maps.values():
        pe, ae = doa_extents(m)
        ext_rows.append({**m["others"], "phi_extent": pe, "alpha_extent": ae, "paper": _paper(map_label(m))})
    path = plot_maps([(map_label(m), m) for m in maps.values()], f"{spec.title}: outcome by initial offset",
                     out_dir / "doa.png")
    with open(out_dir / "doa_extent.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(ext_rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(ext_rows)
    agree = horizon_agreement(maps)
    if agree:
        with open(out_dir / "doa_horizon.csv", "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["map", "t_end", "t_end_doubled", "same_outcome", "cells"])
            w.writerows(agree)
    return path
