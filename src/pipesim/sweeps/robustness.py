"""Robustness and sensitivity from a sweep's ``summary.csv``: no simulation, only the table.

A Monte Carlo sweep (random axes, e.g. ``montecarlo_adams``):

* :func:`success_stats`: per controller (``variant``), the share of members that succeed (outcome
  ``attracted``: the run reaches its horizon without a failure and ends within the spec's
  tolerances) with its 95 % Wilson and Clopper-Pearson intervals, the failure causes, and
  quantiles of the errors and inputs;
* :func:`rank_sensitivity`: which inputs drive each output (RMS errors, peak inputs, failure), by
  Spearman's rank correlation and the partial rank correlation coefficient (PRCC: the
  correlation of the ranks of one input and the output once the ranks of the other inputs are
  regressed out), with the R^2 of the rank-linear model. On a plain Monte Carlo sample of
  independent inputs these are the global measures that need no design of their own; they
  measure monotone effects, and the rank R^2 says how much of the output's rank variance a
  monotone, additive model explains (what it leaves is interaction or non-monotone effect);
* :func:`draw_montecarlo`: ``robustness_distributions.png`` (success rates with intervals, ECDFs of
  errors and inputs), ``robustness_sensitivity.png`` (PRCC bars), ``robustness_scatter.png`` (the
  top input against the error, coloured by outcome) and the tables ``robustness_stats.csv`` and
  ``robustness_sensitivity.csv``.

A one-at-a-time sweep (one grid axis ``set.NAME`` beside ``variant``, e.g.
``sensitivity_axle_friction``): :func:`one_at_a_time` gives ``{value: {variant: row}}`` and
:func:`verdict_flips` where a verdict computed on each value changes.

The input columns of a summary are those between ``member`` and ``status`` (the spec's axes, in
file order), so a committed ``summary.csv`` is enough.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from pipesim.errors import ConfigError

__all__ = ["Table", "read_table", "wilson_interval", "clopper_pearson_interval", "success_stats", "rank_sensitivity",
           "prcc", "draw_montecarlo", "one_at_a_time", "verdict_flips", "is_montecarlo", "is_one_at_a_time",
           "SUCCESS", "OUTPUTS", "Flip"]

#: The outcome that counts as a success.
SUCCESS = "attracted"
#: Outputs whose distributions and drivers are reported: column -> (label, unit).
OUTPUTS = {"phi_err_rms": ("RMS phi error", "rad"), "alpha_err_rms": ("RMS alpha error", "rad"),
           "T_m_max": ("peak |T_m|", "N m"), "T_s_max": ("peak |T_s|", "N m"), "work": ("mechanical work", "J")}
_QUANTILES = (0.05, 0.5, 0.95)
_COLOURS = {"attracted": "#2ca02c", "not attracted": "#bcbd22", "diverged": "#d62728", "lost wall": "#9467bd",
            "slip": "#ff7f0e", "singular limit": "#1f77b4", "failed": "#7f7f7f"}


# ---- the table -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Table:
    """A sweep summary: its rows (dicts of strings), input columns, and the variants in order."""

    rows: tuple[dict[str, str], ...]
    inputs: tuple[str, ...]
    source: str

    @property
    def variants(self) -> tuple[str, ...]:
        if "variant" not in self.inputs:
            return ("all",)
        seen: dict[str, None] = {}
        for r in self.rows:
            seen.setdefault(r["variant"], None)
        return tuple(seen)

    @property
    def parameters(self) -> tuple[str, ...]:
        """The varied inputs other than ``variant``."""
        return tuple(c for c in self.inputs if c != "variant")

    def of(self, variant: str) -> list[dict[str, str]]:
        return [r for r in self.rows if variant == "all" or r.get("variant") == variant]

    def column(self, name: str, variant: str = "all") -> np.ndarray:
        """A numeric column (NaN where empty or not a number) of one variant's rows."""
        return np.array([_num(r.get(name, "")) for r in self.of(variant)], dtype=float)


def _num(s: str) -> float:
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def read_table(path: str | os.PathLike) -> Table:
    """The summary of a sweep folder (``DIR/summary.csv``) or a summary CSV file."""
    import io

    from pipesim.inputfiles import read_text
    from pipesim.sweeps.metrics import METRIC_COLUMNS, OUTCOMES

    if not isinstance(path, (str, os.PathLike)) or str(path) == "":
        raise ConfigError(f"read_table(path=...) must be a sweep folder or a summary CSV, got {path!r} "
                          f"({type(path).__name__})")
    p = Path(path)
    f = p / "summary.csv" if p.is_dir() else p
    if not f.exists():
        raise ConfigError(f"DIR must be a sweep folder (with summary.csv) or a summary CSV, got {str(path)!r} "
                          "(no such file)")
    expected = "a sweep summary CSV (the summary.csv of pipesim sweep)"
    text = read_text(f, what="sweep summary", expected=expected)
    shown = repr(str(f))
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        cols = [c.strip() for c in next(reader, [])]
        if "member" not in cols or "status" not in cols or "outcome" not in cols:
            raise ConfigError(f"{shown} is not a sweep summary: expected columns member, ..., status, outcome; "
                              f"found {', '.join(cols[:6]) or 'none'}")
        numeric = [c for c in METRIC_COLUMNS if c in cols and c not in ("status", "outcome", "failure_cause")]
        rows = []
        for cells in reader:
            line = reader.line_num
            if not cells or all(not c.strip() for c in cells):
                continue
            if len(cells) != len(cols):
                raise ConfigError(f"sweep summary {shown}, line {line}: {len(cells)} cells, the header has "
                                  f"{len(cols)}; expected {expected}")
            row = dict(zip(cols, cells))
            for c in numeric:
                if row[c].strip() and not _is_number(row[c]):
                    raise ConfigError(f"sweep summary {shown}, line {line}: column {c} is {row[c]!r}, "
                                      "expected a number")
            if row["outcome"] not in OUTCOMES:
                raise ConfigError(f"sweep summary {shown}, line {line}: column outcome is {row['outcome']!r}, "
                                  f"expected one of {', '.join(OUTCOMES)}")
            rows.append(row)
    except csv.Error as exc:
        raise ConfigError(f"sweep summary {shown}, line {reader.line_num}: {exc}; expected {expected}") from None
    return Table(rows=tuple(rows), inputs=tuple(cols[1:cols.index("status")]), source=str(f))


def _check_table(t, func: str) -> None:
    if not isinstance(t, Table):
        raise ConfigError(f"{func}(t=...) must be a Table (read_table(DIR) reads one), got {t!r} "
                          f"({type(t).__name__})")


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _is_numeric(t: Table, c: str) -> bool:
    return bool(t.rows) and all(math.isfinite(_num(r[c])) for r in t.rows)


def is_montecarlo(t: Table) -> bool:
    """Without the spec, whether a summary looks like a Monte Carlo sample: at least two numeric
    parameters, each with more distinct values per variant than half its rows (a grid repeats them)."""
    _check_table(t, "is_montecarlo")
    params = [c for c in t.parameters if _is_numeric(t, c)]
    if len(params) < 2:
        return False
    n = len(t.of(t.variants[0]))
    return n >= 3 and all(len({r[c] for r in t.of(t.variants[0])}) > n // 2 for c in params)


def is_one_at_a_time(t: Table) -> bool:
    """One numeric parameter besides ``variant`` (a grid: the spec says which; see ``pipesim robustness``)."""
    _check_table(t, "is_one_at_a_time")
    return len(t.parameters) == 1 and _is_numeric(t, t.parameters[0])


# ---- success rates -----------------------------------------------------------------------------------

def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n`` (default 95 %)."""
    if n <= 0:
        raise ConfigError(f"n must be >= 1 trials, got {n!r}")
    if not 0 <= k <= n:
        raise ConfigError(f"k must be between 0 and n = {n}, got {k!r}")
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo, hi = max(0.0, centre - half), min(1.0, centre + half)
    return (0.0 if k == 0 else lo), (1.0 if k == n else hi)


def clopper_pearson_interval(k: int, n: int, conf: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a proportion ``k / n``."""
    from scipy.stats import beta

    if n <= 0 or not 0 <= k <= n:
        raise ConfigError(f"k, n must satisfy 0 <= k <= n and n >= 1, got k = {k!r}, n = {n!r}")
    a = 1 - conf
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def success_stats(t: Table) -> list[dict[str, Any]]:
    """One dict per variant: ``n``, ``successes``, ``rate``, ``wilson_lo/hi``, ``cp_lo/hi``,
    ``outcomes`` (counts), and ``OUTPUT_qXX`` quantiles over the members that reached their horizon."""
    _check_table(t, "success_stats")
    out = []
    for v in t.variants:
        rows = t.of(v)
        n = len(rows)
        if not n:
            continue
        k = sum(r["outcome"] == SUCCESS for r in rows)
        wl, wh = wilson_interval(k, n)
        cl, ch = clopper_pearson_interval(k, n)
        counts: dict[str, int] = {}
        for r in rows:
            counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
        d: dict[str, Any] = {"variant": v, "n": n, "successes": k, "rate": k / n, "wilson_lo": wl, "wilson_hi": wh,
                             "cp_lo": cl, "cp_hi": ch, "outcomes": counts}
        ok = np.array([r["status"] == "ok" for r in rows])
        for c in OUTPUTS:
            x = t.column(c, v)[ok]
            x = x[np.isfinite(x)]
            for q in _QUANTILES:
                d[f"{c}_q{int(round(100 * q)):02d}"] = float(np.quantile(x, q)) if len(x) else math.nan
            d[f"{c}_max"] = float(np.max(x)) if len(x) else math.nan
        out.append(d)
    return out


# ---- rank sensitivity --------------------------------------------------------------------------------

def _ranks(x: np.ndarray) -> np.ndarray:
    from scipy.stats import rankdata

    return rankdata(x)


def prcc(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """Partial rank correlation of each column of ``X`` (n, k) with ``y`` (n,), the R^2 of the
    linear model of rank(y) on the ranks of all columns, and that model's standardised
    coefficients (SRRC: with independent inputs SRRC_j^2 is input j's share of the rank variance,
    and the shares add up to R^2). NaN for a constant ``y``."""
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    n, k = X.shape
    if n < k + 3 or np.ptp(y) == 0:
        return np.full(k, math.nan), math.nan, np.full(k, math.nan)
    R = np.column_stack([_ranks(X[:, j]) for j in range(k)])
    ry = _ranks(y)
    ones = np.ones((n, 1))
    A = np.hstack([ones, R])
    coef, *_ = np.linalg.lstsq(A, ry, rcond=None)
    res_full = ry - A @ coef
    r2 = 1.0 - float(res_full @ res_full) / float(((ry - ry.mean()) ** 2).sum())
    srrc = coef[1:] * R.std(axis=0) / ry.std()
    out = np.empty(k)
    for j in range(k):
        B = np.hstack([ones, np.delete(R, j, axis=1)])
        ex = R[:, j] - B @ np.linalg.lstsq(B, R[:, j], rcond=None)[0]
        ey = ry - B @ np.linalg.lstsq(B, ry, rcond=None)[0]
        den = math.sqrt(float(ex @ ex) * float(ey @ ey))
        out[j] = float(ex @ ey) / den if den > 0 else math.nan
    return out, r2, srrc


def _p_value(r: float, n: int, k: int) -> float:
    """Two-sided p-value of a (partial) correlation ``r`` from ``n`` samples with ``k`` controls."""
    from scipy.stats import t as student

    dof = n - 2 - k
    if not math.isfinite(r) or dof <= 0:
        return math.nan
    if abs(r) >= 1:
        return 0.0
    tt = r * math.sqrt(dof / (1 - r * r))
    return float(2 * student.sf(abs(tt), dof))


def rank_sensitivity(t: Table, outputs: Sequence[str] = (*OUTPUTS, "failure")) -> list[dict[str, Any]]:
    """Rows ``{variant, output, parameter, spearman, srrc, prcc, p_prcc, rank_r2, n}``.

    The importance of an input is |SRRC| (|Spearman| is nearly the same with independent inputs);
    PRCC measures how tightly the output follows the input once the others are accounted for, and
    tends to 1 for any input of a well-fitted model, however small its share.

    An error or input output is read over the members that reached their horizon (a failed run's
    errors cover part of it); ``failure`` (1 if the member did not succeed) over all members.
    Outputs that do not vary (no failure at all) give NaN."""
    _check_table(t, "rank_sensitivity")
    from scipy.stats import spearmanr

    params = [c for c in t.parameters if _is_numeric(t, c)]
    out = []
    for v in t.variants:
        rows = t.of(v)
        X_all = np.array([[_num(r[c]) for c in params] for r in rows], dtype=float)
        ok = np.array([r["status"] == "ok" for r in rows])
        for o in outputs:
            if o == "failure":
                y = np.array([r["outcome"] != SUCCESS for r in rows], dtype=float)
                X = X_all
            else:
                y = t.column(o, v)
                keep = ok & np.isfinite(y)
                X, y = X_all[keep], y[keep]
            nan = np.full(len(params), math.nan)
            pr, r2, sr = prcc(X, y) if len(y) else (nan, math.nan, nan)
            for j, c in enumerate(params):
                if len(y) > 2 and np.ptp(y) > 0 and np.ptp(X[:, j]) > 0:
                    sp = float(spearmanr(X[:, j], y).statistic)
                else:
                    sp = math.nan
                out.append({"variant": v, "output": o, "parameter": c, "spearman": sp, "srrc": float(sr[j]),
                            "prcc": float(pr[j]),
                            "p_prcc": _p_value(float(pr[j]), len(y), len(params) - 1), "rank_r2": r2, "n": len(y)})
    return out


def _short(c: str) -> str:
    return c.removeprefix("set.")


#: Units of the inputs the shipped specs vary (others: "-" if unknown).
_UNITS = {"mass": "kg", "normal_force": "N", "friction": "-", "rotor_damping": "N m s", "steer_damping": "N m s",
          "drag_coefficient": "-", "flow_speed": "m/s", "spring_stiffness": "N/m", "inertia": "kg m^2",
          "offset.phi": "rad", "offset.alpha": "rad", "t_end": "s"}


def _unit(c: str) -> str:
    return next((u for k, u in _UNITS.items() if k in c), "-")


# ---- figures ----------------------------------------------------------------------------------------

def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (";".join(f"{a}={b}" for a, b in v.items()) if isinstance(v, dict)
                            else f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def _ecdf(ax, x: np.ndarray, label: str) -> None:
    x = np.sort(x[np.isfinite(x)])
    if len(x):
        ax.step(x, np.arange(1, len(x) + 1) / len(x), where="post", label=label)


def draw_montecarlo(t: Table, out_dir: str | os.PathLike, *, title: str = "") -> dict[str, Path]:
    """The Monte Carlo figures and tables (module docstring) into ``out_dir``; their paths by name."""
    _check_table(t, "draw_montecarlo")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch
    from matplotlib.ticker import NullFormatter

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stats = success_stats(t)
    sens = rank_sensitivity(t)
    paths = {"stats": out / "robustness_stats.csv", "sensitivity": out / "robustness_sensitivity.csv"}
    _write_csv(paths["stats"], stats)
    _write_csv(paths["sensitivity"], sens)
    title = title or Path(t.source).parent.name
    n = stats[0]["n"] if stats else 0

    # 1. success rates and the distributions of errors and inputs
    fig, axs = plt.subplots(2, 3, figsize=(13, 7.5))
    ax = axs[0, 0]
    xs = np.arange(len(stats))
    rate = np.array([s["rate"] for s in stats])
    err = np.clip([[s["rate"] - s["wilson_lo"] for s in stats], [s["wilson_hi"] - s["rate"] for s in stats]], 0, None)
    ax.bar(xs, 100 * rate, color="#9ecae1", yerr=100 * err, capsize=6, label="success, 95 % Wilson interval")
    for x, s in zip(xs, stats):
        ax.text(x, 100 * s["wilson_lo"] - 3, f"{s['successes']}/{s['n']}\n[{100 * s['wilson_lo']:.1f}, "
                f"{100 * s['wilson_hi']:.1f}] %", ha="center", va="top", fontsize=7)
    ax.set_xticks(xs, [s["variant"] for s in stats])
    lo = min([100 * s["wilson_lo"] for s in stats] + [100])
    ax.set_ylim(max(0, lo - 25), 101)
    ax.set_ylabel("members that succeed [%]")
    ax.set_title("success rate (attracted at the horizon)", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    for ax, c in zip([axs[0, 1], axs[0, 2], axs[1, 0], axs[1, 1], axs[1, 2]], OUTPUTS):
        lab, unit = OUTPUTS[c]
        shown = []
        for s in stats:
            rows = t.of(s["variant"])
            ok = np.array([r["status"] == "ok" for r in rows])
            x = t.column(c, s["variant"])[ok]
            shown.append(x)
            _ecdf(ax, x, f"{s['variant']} (median {np.nanmedian(x):.3g} {unit})" if len(x) else s["variant"])
        fin = np.concatenate(shown) if shown else np.zeros(0)
        fin = fin[np.isfinite(fin) & (fin > 0)]
        if len(fin) and fin.max() > 20 * fin.min():
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
        else:
            ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))
        ax.set_xlabel(f"{lab} [{unit}]")
        ax.set_ylabel("fraction of members <= x")
        ax.set_title(f"ECDF of {lab}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="lower right")
    paths["distributions"] = _save(fig, out / "robustness_distributions.png", (0, 0, 1, 0.96),
                                   f"{title}: {n} draws per controller, paired (the same draws for each); ECDFs "
                                   "over the members that reached the horizon")

    # 2. SRRC bars (tornado): one panel per output, bars per parameter and controller
    panels = [o for o in (*OUTPUTS, "failure") if o != "work"
              and any(math.isfinite(r["srrc"]) for r in sens if r["output"] == o)]
    params = [c for c in t.parameters if _is_numeric(t, c)]
    fig, axs = plt.subplots(1, max(1, len(panels)), figsize=(3.4 * max(1, len(panels)) + 1, 0.45 * len(params) + 2.4),
                            squeeze=False, sharey=True)
    if not panels:
        axs[0, 0].text(0.5, 0.5, f"{n} members per controller: too few for rank sensitivity\n"
                       f"(at least {len(params) + 3} needed), or no output varies", ha="center", va="center",
                       fontsize=9, transform=axs[0, 0].transAxes)
    strength = {c: max((abs(r["srrc"]) for r in sens if r["parameter"] == c and math.isfinite(r["srrc"])),
                       default=0) for c in params}
    order = sorted(params, key=lambda c: strength[c])
    h = 0.8 / max(1, len(stats))
    for ax, o in zip(axs[0], panels):
        for i, s in enumerate(stats):
            vals = [next((r["srrc"] for r in sens if r["variant"] == s["variant"] and r["output"] == o
                          and r["parameter"] == c), math.nan) for c in order]
            r2 = next((r["rank_r2"] for r in sens if r["variant"] == s["variant"] and r["output"] == o), math.nan)
            ax.barh(np.arange(len(order)) + (i - (len(stats) - 1) / 2) * h, vals, height=h,
                    label=f"{s['variant']} (rank R^2 {r2:.2f})")
        crit = 1.96 / math.sqrt(max(n - len(params), 1))
        ax.axvspan(-crit, crit, color="#ddd", zorder=0, label="|SRRC| < 1.96/sqrt(n)")
        ax.axvline(0, color="k", lw=0.6)
        ax.set_xlim(-1, 1)
        ax.set_xlabel("standardised rank regression coefficient [-]")
        lab = "failure (not attracted)" if o == "failure" else OUTPUTS[o][0]
        ax.set_title(lab, fontsize=9)
        ax.legend(fontsize=6, loc="lower left")
        ax.grid(alpha=0.3, axis="x")
    axs[0, 0].set_yticks(np.arange(len(order)), [_short(c) for c in order])
    paths["sensitivity_png"] = _save(fig, out / "robustness_sensitivity.png", (0, 0, 1, 0.94),
                                     f"{title}: what drives each output (SRRC; SRRC^2 = share of the output's "
                                     "rank variance)")

    # 3. each controller's strongest driver of the phi error against the error, coloured by outcome
    fig, axs = plt.subplots(1, len(stats), figsize=(4.3 * len(stats), 3.9), squeeze=False, sharey=True)
    present: set[str] = set()
    for ax, s in zip(axs[0], stats):
        mine = [r for r in sens if r["variant"] == s["variant"] and r["output"] == "phi_err_rms"
                and math.isfinite(r["srrc"])]
        top = max(mine, key=lambda r: abs(r["srrc"]))["parameter"] if mine else params[0]
        sr = next((r["srrc"] for r in mine if r["parameter"] == top), math.nan)
        rows = t.of(s["variant"])
        x, y = t.column(top, s["variant"]), t.column("phi_err_rms", s["variant"])
        col = [_COLOURS.get(r["outcome"], "#7f7f7f") for r in rows]
        present |= {r["outcome"] for r in rows}
        ax.scatter(x, y, c=col, s=8)
        ax.set_yscale("log")
        ax.set_xlabel(f"{_short(top)} [{_unit(top)}]")
        ax.set_title(f"{s['variant']}: strongest driver {_short(top)} (SRRC {sr:+.2f})", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axs[0, 0].set_ylabel("RMS phi error [rad]")
    fig.legend(handles=[Patch(color=_COLOURS.get(o, "#7f7f7f"), label=o) for o in sorted(present)],
               loc="lower center", ncol=len(present), fontsize=8)
    paths["scatter"] = _save(fig, out / "robustness_scatter.png", (0, 0.07, 1, 0.93),
                             f"{title}: RMS phi error against each controller's strongest driver, by outcome "
                             "(a failed run: RMS until it stopped)")
    return paths


def _save(fig, path: Path, rect: tuple[float, float, float, float], title: str) -> Path:
    """Title, lay out (``rect``: the area left to the axes), write at 100 dpi and close ``fig``; returns ``path``."""
    import matplotlib.pyplot as plt

    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=rect)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# ---- one-at-a-time sweeps --------------------------------------------------------------------------

def one_at_a_time(t: Table) -> tuple[str, list[float], dict[float, dict[str, dict[str, str]]]]:
    """``(parameter column, sorted values, {value: {variant: row}})`` of a one-at-a-time sweep."""
    _check_table(t, "one_at_a_time")
    if not is_one_at_a_time(t):
        raise ConfigError(f"{t.source!r}: a one-at-a-time sweep has one numeric axis besides 'variant', "
                          f"found axes {', '.join(t.inputs) or 'none'}")
    p = t.parameters[0]
    by: dict[float, dict[str, dict[str, str]]] = {}
    for r in t.rows:
        by.setdefault(float(r[p]), {})[r.get("variant", "all")] = r
    vals = sorted(by)
    return p, vals, {v: by[v] for v in vals}


@dataclass(frozen=True)
class Flip:
    """A verdict change between two adjacent swept values ``low`` and ``high``."""

    low: float
    high: float
    below: bool | None
    above: bool | None


def verdict_flips(values: Sequence[float], verdicts: Sequence[bool | None]) -> list[Flip]:
    """Where ``verdicts`` (one per sorted value; None: not decidable there) changes."""
    out = []
    pts = [(v, d) for v, d in zip(values, verdicts)]
    for (a, da), (b, db) in zip(pts, pts[1:]):
        if da != db:
            out.append(Flip(a, b, da, db))
    return out


def verdicts_over(t: Table, verdict: Callable[[Mapping[str, Mapping[str, str]]], bool | None]):
    """``(parameter, values, [verdict per value], [Flip])`` of a one-at-a-time sweep."""
    _check_table(t, "verdicts_over")
    p, vals, by = one_at_a_time(t)
    vs = []
    for v in vals:
        try:
            vs.append(verdict(by[v]))
        except (KeyError, ValueError, ZeroDivisionError):
            vs.append(None)
    return p, vals, vs, verdict_flips(vals, vs)
