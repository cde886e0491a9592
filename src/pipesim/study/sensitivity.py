"""What the verdicts depend on: the claims' criteria on one-at-a-time sweeps of values the paper
does not give, and the committed Monte Carlo robustness study. No simulation here: only tables.

The one-at-a-time sweeps ``sensitivity_NAME`` (``pipesim sweeps``) vary one chosen value of
``data/params/table3.toml`` over its plausible range, every other value as chosen, for SMC, FL and
computed LQR on the ADAMS study's MuJoCo run. Their summaries are committed as
``data/sensitivity/sensitivity_NAME.csv`` (``scripts/robustness_study.py`` writes them); the
Monte Carlo summary as ``data/robustness/montecarlo_adams.csv``.

A claim that can be judged on one member per controller carries a :class:`Sensitivity`: a metric
of the members of one swept value (``{variant: summary row}``) and its pass test, the claim's own
criterion. :func:`dependence` evaluates it over every committed sweep: the verdict at each value,
where it flips, and a sentence for the claims table; :func:`draw_claim_sensitivity` draws one
figure per claim (one panel per parameter).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from pipesim.sweeps.robustness import Flip, Table, one_at_a_time, read_table, verdict_flips

__all__ = ["Sensitivity", "Dependence", "SENSITIVITY_SWEEPS", "sensitivity_tables", "dependence",
           "dependence_text", "draw_claim_sensitivity", "montecarlo_table", "lqr_vs_smc", "PARAMETER_LABELS"]

#: The chosen values swept one at a time (parameter name -> label with unit).
PARAMETER_LABELS = {
    "axle_friction": "axle friction mu [-]",
    "wall_friction": "wall friction [-]",
    "spring_stiffness": "spring stiffness k [N/m]",
    "steer_inertia": "I_wheel [kg m^2]",
    "rotor_damping": "K_f [N m s]",
    "normal_force": "F_N [N]",
}
SENSITIVITY_SWEEPS = tuple(f"sensitivity_{p}" for p in PARAMETER_LABELS)
_DATA = "data"


@dataclass(frozen=True)
class Sensitivity:
    """A claim's criterion on the members of one swept value.

    ``metric(members) -> float`` (``members``: ``{variant: summary row}``; NaN if not decidable);
    ``passes(metric) -> bool``; ``label``: the metric with its unit; ``band``: the metric's
    passing interval for the figure (``(low, high)``, ``None`` for an open side); ``log``: a log
    metric axis.
    """

    metric: Callable[[Mapping[str, Mapping[str, str]]], float]
    passes: Callable[[float], bool]
    label: str
    band: tuple[float | None, float | None]
    log: bool = True
    scenario: str = "adams_study"


@dataclass(frozen=True)
class Dependence:
    """A claim's verdicts over one swept parameter."""

    parameter: str
    chosen: float
    values: tuple[float, ...]
    metrics: tuple[float, ...]
    verdicts: tuple[bool | None, ...]
    flips: tuple[Flip, ...] = field(default_factory=tuple)


def _num(s: Any) -> float:
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


@lru_cache(maxsize=8)
def _committed_tables(folder: str | None) -> dict[str, Table]:
    out = {}
    if folder is None:
        base = resources.files("pipesim") / _DATA / "sensitivity"
        files = {p.name: Path(str(p)) for p in base.iterdir() if p.name.endswith(".csv")} if base.is_dir() else {}
    else:
        root = Path(folder)
        files = {}
        for name in SENSITIVITY_SWEEPS:
            for cand in (root / f"{name}.csv", root / name / "summary.csv"):
                if cand.is_file():
                    files[f"{name}.csv"] = cand
                    break
    for fname, path in sorted(files.items()):
        name = fname.removesuffix(".csv")
        if name in SENSITIVITY_SWEEPS:
            out[name.removeprefix("sensitivity_")] = read_table(path)
    return out


def sensitivity_tables(folder: str | os.PathLike | None = None) -> dict[str, Table]:
    """``{parameter: Table}`` of the one-at-a-time sweeps: the committed ones (``folder`` None), or
    those in ``folder`` (``sensitivity_NAME.csv`` or sweep folders ``sensitivity_NAME/``)."""
    return dict(_committed_tables(None if folder is None else str(Path(folder).resolve())))


def montecarlo_table(path: str | os.PathLike | None = None) -> Table | None:
    """The Monte Carlo summary: ``path`` (a sweep folder or CSV), else the committed one (None if absent)."""
    if path is not None:
        return read_table(path)
    f = resources.files("pipesim") / _DATA / "robustness" / "montecarlo_adams.csv"
    return read_table(Path(str(f))) if f.is_file() else None


@lru_cache(maxsize=4)
def _chosen(param_set: str) -> dict[str, float]:
    from dataclasses import asdict

    from pipesim.params import load_params

    return {k: v for k, v in asdict(load_params(param_set)).items() if isinstance(v, (int, float))}


def dependence(sens: Sensitivity, tables: Mapping[str, Table] | None = None) -> list[Dependence]:
    """The verdicts of ``sens`` over each one-at-a-time sweep (the committed ones by default)."""
    tables = sensitivity_tables() if tables is None else tables
    out = []
    for p, t in tables.items():
        col, vals, by = one_at_a_time(t)
        metrics, vs = [], []
        for v in vals:
            try:
                m = float(sens.metric(by[v]))
            except (KeyError, ValueError, ZeroDivisionError):
                m = math.nan
            metrics.append(m)
            vs.append(None if not math.isfinite(m) and m != math.inf else bool(sens.passes(m)))
        flips = verdict_flips(vals, vs)
        chosen = _chosen("table3").get(col.removeprefix("set."), math.nan)
        out.append(Dependence(p, chosen, tuple(vals), tuple(metrics), tuple(vs), tuple(flips)))
    return out


def _fmt(v: float) -> str:
    return f"{v:.3g}"


def _word(v: bool | None, yes: str, no: str) -> str:
    return "n/a" if v is None else yes if v else no


def dependence_text(deps: Sequence[Dependence], yes: str = "reproduced", no: str = "not reproduced") -> str:
    """One clause per parameter, e.g. ``axle_friction (chosen 0.2): reproduced at 0.02-0.05, not
    reproduced at 0.08-0.4; flips between 0.05 and 0.08``; parameters without a flip are named
    together at the end, with the verdict they keep."""
    if not deps:
        return "no sensitivity sweep committed"
    parts, steady = [], {}
    for d in deps:
        if not d.flips:
            v = d.verdicts[0] if d.verdicts else None
            steady.setdefault(v, []).append(f"{d.parameter} {_fmt(d.values[0])}-{_fmt(d.values[-1])}")
            continue
        runs = []
        start = 0
        for i in range(1, len(d.values) + 1):
            if i == len(d.values) or d.verdicts[i] != d.verdicts[start]:
                a, b = d.values[start], d.values[i - 1]
                rng = _fmt(a) if a == b else f"{_fmt(a)}-{_fmt(b)}"
                runs.append(f"{_word(d.verdicts[start], yes, no)} at {rng}")
                start = i
        where = ", ".join(f"between {_fmt(f.low)} and {_fmt(f.high)}" for f in d.flips)
        parts.append(f"{d.parameter} (chosen {_fmt(d.chosen)}): {', '.join(runs)}; flips {where}")
    for v, names in steady.items():
        parts.append(f"{_word(v, yes, no)} over all of {', '.join(names)} (no flip)")
    return "; ".join(parts)


def _row_ok(r: Mapping[str, str]) -> bool:
    return r.get("status") == "ok"


def lqr_vs_smc(tables: Mapping[str, Table] | None = None) -> list[tuple[str, float, float, float, float]]:
    """``(parameter, value, SMC RMS phi, LQR RMS phi, FL RMS phi)`` [rad] of every swept value."""
    tables = sensitivity_tables() if tables is None else tables
    out = []
    for p, t in tables.items():
        _, vals, by = one_at_a_time(t)
        for v in vals:
            m = by[v]
            g = lambda k: _num(m[k]["phi_err_rms"]) if k in m and _row_ok(m[k]) else math.nan  # noqa: E731
            out.append((p, v, g("smc"), g("lqr_computed"), g("fl")))
    return out


def draw_claim_sensitivity(key: str, title: str, sens: Sensitivity, out_dir: str | os.PathLike,
                           tables: Mapping[str, Table] | None = None) -> Path:
    """``sensitivity_KEY.png``: the claim's metric against each swept parameter, the passing band
    shaded, the chosen value marked, points coloured by verdict."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    deps = dependence(sens, tables)
    n = len(deps)
    cols = min(3, max(n, 1))
    rows = max(1, math.ceil(n / cols))
    fig, axs = plt.subplots(rows, cols, figsize=(4.3 * cols, 3.4 * rows + 0.6), squeeze=False)
    for ax, d in zip(axs.flat, deps):
        x, y = np.array(d.values), np.array(d.metrics, dtype=float)
        ax.plot(x, y, "-", color="#888", lw=1)
        for ok, c, lab in ((True, "#2ca02c", "reproduced"), (False, "#d62728", "not reproduced")):
            sel = np.array([v is ok for v in d.verdicts])
            fin_sel = sel & np.isfinite(y)
            if fin_sel.any():
                ax.plot(x[fin_sel], y[fin_sel], "o", color=c, label=lab)
            off = sel & ~np.isfinite(y)          # e.g. FL stopped: the claim holds, no finite metric
            if off.any():
                ax.plot(x[off], [0.97] * int(off.sum()), "^", color=c, transform=ax.get_xaxis_transform(),
                        label=f"{lab} (run stopped)")
        nd = np.array([v is None for v in d.verdicts])
        if nd.any():
            ax.plot(x[nd], [0.03] * int(nd.sum()), "x", color="#555", transform=ax.get_xaxis_transform(),
                    label="not decidable (a run stopped)")
        lo, hi = sens.band
        ax.axhspan(lo if lo is not None else (1e-12 if sens.log else -1e12), hi if hi is not None else 1e12,
                   color="#2ca02c", alpha=0.12, label="claim's criterion")
        if math.isfinite(d.chosen):
            ax.axvline(d.chosen, color="k", ls="--", lw=1, label=f"chosen {d.chosen:g}")
        if x.min() > 0 and x.max() > 8 * x.min():
            ax.set_xscale("log")
        fin = y[np.isfinite(y)]
        if sens.log and len(fin) and fin.min() > 0:
            ax.set_yscale("log")
            ax.set_ylim(min(fin.min(), lo or fin.min()) / 2, max(fin.max(), hi or fin.max()) * 2)
        elif len(fin):
            pad = 0.1 * (np.ptp(fin) or abs(fin.max()) or 1)
            ax.set_ylim(min(fin.min(), lo if lo is not None else fin.min()) - pad,
                        max(fin.max(), hi if hi is not None else fin.max()) + pad)
        ax.set_xlabel(PARAMETER_LABELS.get(d.parameter, d.parameter))
        ax.set_ylabel(sens.label)
        flip = ", ".join(f"{f.low:.3g} and {f.high:.3g}" for f in d.flips)
        ax.set_title(f"{d.parameter}: " + (f"flips between {flip}" if flip else "no flip"), fontsize=9)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    for ax in list(axs.flat)[n:]:
        ax.axis("off")
    import textwrap

    fig.suptitle("\n".join(textwrap.wrap(f"What the verdict of '{title}' depends on (ADAMS study on MuJoCo, one "
                                          "chosen value swept at a time, the others as chosen)", 130)), fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"sensitivity_{key}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def draw_lqr_vs_smc(out_dir: str | os.PathLike, tables: Mapping[str, Table] | None = None) -> Path:
    """``sensitivity_controllers.png``: RMS phi error of SMC, FL and computed LQR against each swept parameter."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    rows = lqr_vs_smc(tables)
    params = list(dict.fromkeys(r[0] for r in rows))
    cols = min(3, max(len(params), 1))
    nr = max(1, math.ceil(len(params) / cols))
    fig, axs = plt.subplots(nr, cols, figsize=(4.3 * cols, 3.4 * nr + 0.6), squeeze=False)
    chosen = _chosen("table3")
    for ax, p in zip(axs.flat, params):
        pts = [r for r in rows if r[0] == p]
        x = np.array([r[1] for r in pts])
        for j, (lab, c) in enumerate((("SMC", "C0"), ("LQR computed", "C2"), ("FL", "C1"))):
            ax.plot(x, [r[2 + j] for r in pts], "o-", color=c, label=lab, ms=4)
        if p in chosen:
            ax.axvline(chosen[p], color="k", ls="--", lw=1, label=f"chosen {chosen[p]:g}")
        if x.min() > 0 and x.max() > 8 * x.min():
            ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(PARAMETER_LABELS.get(p, p))
        ax.set_ylabel("RMS phi error [rad]")
        ax.set_title(p, fontsize=9)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    for ax in list(axs.flat)[len(params):]:
        ax.axis("off")
    fig.suptitle("ADAMS study on MuJoCo: RMS phi error of each controller against each chosen value "
                 "(a missing point: the run did not finish)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "sensitivity_controllers.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
