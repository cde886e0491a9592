"""The claims table: each quantitative statement of the paper (and of the physics notes) checked on recorded runs.

Claims are data. Each :class:`Claim` says what the paper states (text, where, its value), what
each column of the table shows (:class:`Show`: a tag, the runs it reads, what it prints of
them), which runs the verdict reads (``judged``: groups of runs) and the criterion on them. One
evaluator, :func:`evaluate_claim`, maps a claim and a :class:`Study` (the recorded results of a
reproduction) to a :class:`ClaimRow`; it alone decides what a missing run, a failed run and a
partial horizon mean:

* a value cell of a missing run says "not run"; a failed run's values are computed over what it
  recorded and marked "(failed at t = ... s: cause)"; a comparison of whole runs
  (``Show.whole``) with a failed member says "not comparable" and names it;
* the verdict reads the groups of ``judged`` that are usable, i.e. every run present and, per
  ``judge_on``, ``"finished"`` (ran to its end), ``"recorded"`` (at least two samples; a failure
  is part of what the criterion judges) or ``"present"``; with ``use = "all"`` every group must
  be usable, with ``"any"`` at least one; otherwise the claim is "not checkable" and the row
  says which run was missing or failed, when and why; groups left out are listed in the row;
* a criterion that reads a time window (``window``) longer than a judged run's recorded horizon
  is flagged "partial horizon" in the row (the verdict is still the criterion's).

Nothing here runs a simulation: every number comes from the study's results, the scenario runs
and the validation steps (:mod:`pipesim.study.steps`) that ``reproduce`` executed and saved, and
(the horizon claim) from the closed-form references. Run references are ``"scenario/run id"``;
``"scenario/sweep:ID"`` is a sweep's summary (one row per member: its offsets, outcome, errors).

Columns. "paper model": the analytic plant on Eqs. 14-16 as printed with controllers on the
same equations (the paper's own MATLAB world); "corrected model": the analytic plant on the
corrected equations with controllers on them; "MuJoCo plant": MuJoCo with controllers on the
corrected model (the paper-model controllers on MuJoCo are reported where they matter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from pipesim.study import analysis
from pipesim.study.formatting import percent
from pipesim.study.sensitivity import Sensitivity, dependence, dependence_text

__all__ = ["ClaimRow", "Claim", "Show", "Study", "Sweep", "evaluate_claims", "evaluate_claim", "CLAIMS",
           "open_question_rows", "COLUMNS", "REPRODUCED", "NOT_REPRODUCED", "NOT_CHECKABLE"]

COLUMNS = ("paper model", "corrected model", "MuJoCo plant")
REPRODUCED, NOT_REPRODUCED, NOT_CHECKABLE = "reproduced", "not reproduced", "not checkable"
NOT_RECOVERABLE = "not recoverable from the text"


# ---- the study and what a claim reads --------------------------------------------------------------

@dataclass(frozen=True)
class Sweep:
    """The recorded summary of one sweep: its spec (:class:`pipesim.sweeps.SweepSpec`), the rows of
    its ``summary.csv`` (dicts of strings, one per finished member) and whether every member finished."""

    spec: Any
    rows: Sequence[Mapping[str, str]]
    complete: bool = True


@dataclass
class Study:
    """Results of a reproduction: ``results[scenario][run id]``, the scenarios, sweep outcomes.

    ``results`` holds the scenario runs and the validation steps' results alike;
    ``sweeps[scenario][sweep id]`` is a :class:`Sweep`.
    """

    results: Mapping[str, Mapping[str, object]]
    scenarios: Mapping[str, object]
    sweeps: Mapping[str, Mapping[str, list]] = field(default_factory=dict)
    quick: bool = False

    def get(self, scen: str, run_id: str):
        return self.results.get(scen, {}).get(run_id)

    def lookup(self, ref: str):
        """The Result of ``"scenario/run id"``, the :class:`Sweep` of ``"scenario/sweep:ID"``, or None."""
        scen, _, rid = ref.partition("/")
        if not rid.startswith("sweep:"):
            return self.get(scen, rid)
        sw = self.sweeps.get(scen, {}).get(rid.removeprefix("sweep:"))
        return sw if sw is not None and sw.rows else None


def _is_run(obj) -> bool:
    return hasattr(obj, "ok")


def _name(ref: str) -> str:
    return ref.partition("/")[2].removeprefix("sweep:")


def _horizon(res) -> float:
    return float(res.t[-1]) if res is not None and len(res.t) else float("nan")


def _failure(res) -> str:
    return f"failed at t = {res.failure_time:.3g} s: {res.failure_cause}"


def _status(res) -> str:
    """'' for a finished run, ' (failed at t = ... s: cause)' otherwise (for texts inside sweeps)."""
    return "" if res is None or res.ok else f" ({_failure(res)})"


def _f(v: float, unit: str = "", digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    s = f"{v:.{digits}g}"
    return f"{s} {unit}".strip()


# ---- claims as data --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Show:
    """One part of a value cell: ``"tag: text"`` of the runs ``runs`` (``text(*results) -> str``).

    ``whole``: the text compares whole runs (ratios, means, work), so a failed member makes the
    part "not comparable" instead of a value over part of a run.
    """

    tag: str
    runs: tuple[str, ...]
    text: Callable[..., str]
    whole: bool = False


@dataclass(frozen=True)
class Claim:
    """One row of the claims table as data (see module docstring for how it is evaluated).

    ``columns``: per column of :data:`COLUMNS`, the parts it shows (joined by "; "), or a fixed
    text. ``criterion(groups, study) -> (passed or None, why)`` sees the usable groups of
    ``judged`` (tuples of Results / Sweeps in the order of ``judged``); None: not checkable.
    ``unavailable``: why the claim cannot be judged when the runs it needs are not usable.
    ``window`` [s]: the span of each judged run the criterion reads (None: the whole run).
    ``sensitivity``: the criterion on one member per controller of the committed one-at-a-time
    sweeps of the values the paper does not give (:mod:`pipesim.study.sensitivity`): the row's
    ``depends`` says where over their plausible ranges the verdict flips.
    """

    key: str
    claim: str
    source: str
    paper_value: str
    columns: tuple[tuple[Show, ...] | str, tuple[Show, ...] | str, tuple[Show, ...] | str]
    judged: tuple[tuple[str, ...], ...]
    criterion: Callable[[list[tuple], Study], tuple[bool | None, str]]
    unavailable: str = ""
    use: str = "all"
    judge_on: str = "finished"
    window: float | None = None
    sensitivity: Sensitivity | None = None

    def __post_init__(self):
        if self.use not in ("all", "any"):
            raise ValueError(f"claim {self.key}: use must be 'all' or 'any', got {self.use!r}")
        if self.judge_on not in ("finished", "recorded", "present"):
            raise ValueError(f"claim {self.key}: judge_on must be finished, recorded or present, got {self.judge_on!r}")
        if len(self.columns) != len(COLUMNS):
            raise ValueError(f"claim {self.key}: {len(COLUMNS)} columns expected, got {len(self.columns)}")


@dataclass(frozen=True)
class ClaimRow:
    """One row of the claims table."""

    key: str
    claim: str
    source: str
    paper_value: str
    values: tuple[str, str, str]
    verdict: str
    why: str
    depends: str = ""


# ---- the one evaluator -----------------------------------------------------------------------------

def _part(show: Show, study: Study) -> str:
    prefix = f"{show.tag}: " if show.tag else ""
    objs = [study.lookup(r) for r in show.runs]
    missing = [r for r, o in zip(show.runs, objs) if o is None]
    if missing:
        return prefix + ("not run" if len(show.runs) == 1 else "not run (" + ", ".join(map(_name, missing)) + ")")
    failed = [(r, o) for r, o in zip(show.runs, objs) if _is_run(o) and not o.ok]
    if show.whole and failed:
        return prefix + "not comparable: " + "; ".join(f"{_name(r)} {_failure(o)}" for r, o in failed)
    try:
        txt = show.text(*objs)
    except (KeyError, IndexError, ValueError, ZeroDivisionError):
        txt = "n/a"
    if failed:
        txt += (f" ({_failure(failed[0][1])})" if len(show.runs) == 1
                else " (" + "; ".join(f"{_name(r)} {_failure(o)}" for r, o in failed) + ")")
    return prefix + txt


def _column(col, study: Study) -> str:
    if isinstance(col, str):
        return col
    return "; ".join(_part(s, study) for s in col)


#: Failure causes that say where the machine, not the simulation, stopped a run: such a run is
#: never judged (the wall-time safety net, Ctrl-C).
MACHINE_STOPS = ("wall-time limit", "interrupted (Ctrl-C / SIGINT)")


def _machine_stop(res) -> bool:
    return res is not None and _is_run(res) and not res.ok and res.failure_cause in MACHINE_STOPS


def _unusable(ref: str, obj, judge_on: str) -> str:
    """Why ``obj`` cannot be judged ('' if it can)."""
    if obj is None:
        return f"{_name(ref)} not run"
    if isinstance(obj, Sweep):
        if not obj.complete:
            return f"{_name(ref)}: {len(obj.rows)} of {len(obj.spec.members)} members finished"
        stopped = sum(1 for r in obj.rows if r.get("failure_cause") in MACHINE_STOPS)
        return (f"{_name(ref)}: {stopped} member(s) stopped by the wall-time limit (a verdict never depends on "
                "the machine)") if stopped else ""
    if not _is_run(obj):
        return ""
    if _machine_stop(obj):
        return f"{_name(ref)} {_failure(obj)} (a verdict never depends on the machine)"
    if judge_on == "finished" and not obj.ok:
        return f"{_name(ref)} {_failure(obj)}"
    if judge_on == "recorded" and len(obj.t) < 2:
        return f"{_name(ref)} recorded no interval" + _status(obj)
    return ""


def _depends(claim: Claim) -> str:
    """What the verdict depends on, from the committed one-at-a-time sweeps ('' for a claim without)."""
    if claim.sensitivity is None:
        return ""
    return f"{claim.sensitivity.scenario}, {claim.sensitivity.label}: {dependence_text(dependence(claim.sensitivity))}"


def evaluate_claim(claim: Claim, study: Study) -> ClaimRow:
    """The row of ``claim`` on ``study`` (see module docstring)."""
    row = _evaluate(claim, study)
    if claim.sensitivity is not None:
        from dataclasses import replace

        row = replace(row, depends=_depends(claim))
    return row


def _evaluate(claim: Claim, study: Study) -> ClaimRow:
    values = tuple(_column(c, study) for c in claim.columns)
    usable, left_out = [], []
    for group in claim.judged:
        objs = tuple(study.lookup(r) for r in group)
        problems = [p for p in (_unusable(r, o, claim.judge_on) for r, o in zip(group, objs)) if p]
        if problems:
            left_out.extend(problems)
        else:
            usable.append(objs)
    if claim.judged and (not usable or (claim.use == "all" and left_out)):
        why = f"{claim.unavailable} ({'; '.join(left_out)})." if left_out else f"{claim.unavailable}."
        return ClaimRow(claim.key, claim.claim, claim.source, claim.paper_value, values, NOT_CHECKABLE, why)
    passed, why = claim.criterion(usable, study)
    verdict = NOT_CHECKABLE if passed is None else REPRODUCED if passed else NOT_REPRODUCED
    if left_out:
        why += f" Left out: {'; '.join(left_out)}."
    if claim.window is not None:
        short = [f"{_name(r)} reached t = {_horizon(o):.3g} s" for group in claim.judged for r in group
                 if _is_run(o := study.lookup(r)) and _horizon(o) < claim.window - 1e-9]
        if short:
            why += f" Partial horizon (the criterion reads {claim.window:g} s): {'; '.join(short)}."
    return ClaimRow(claim.key, claim.claim, claim.source, claim.paper_value, values, verdict, why)


def evaluate_claims(study: Study, claims: Sequence[Claim] | None = None) -> list[ClaimRow]:
    """Every row of the claims table, in order; a claim whose evaluation raises is reported as not checkable."""
    rows: list[ClaimRow] = []
    for c in CLAIMS if claims is None else claims:
        try:
            rows.append(evaluate_claim(c, study))
        except Exception as exc:  # noqa: BLE001 - a broken claim must not lose the others
            rows.append(ClaimRow(c.key, c.claim, c.source, c.paper_value, ("error",) * 3, NOT_CHECKABLE,
                                 f"evaluating the claim raised {type(exc).__name__}: {exc}"))
    return rows


# ---- metrics of recorded runs ----------------------------------------------------------------------

M, A, F = "matlab_study", "adams_study", "fluid_vs_empty"


def _m(rid: str) -> str:
    return f"{M}/{rid}"


def _a(rid: str) -> str:
    return f"{A}/{rid}"


def _fl(rid: str) -> str:
    return f"{F}/{rid}"


def _contact_radius(res) -> float:
    """Radius [m] at which the run's wheels touch the wall, from its manifest.

    The seated robot's ``pipe_radius`` the plant recorded (``plant.seated``), else ``R = b + r``
    of the recorded parameter set (a pipe of the robot's own radius).
    """
    seated = (res.manifest.get("plant") or {}).get("seated") or {}
    if "pipe_radius" in seated:
        return float(seated["pipe_radius"])
    from pipesim.params import RobotParams

    return RobotParams(**res.manifest["parameters"]).pipe_radius


def _err_rms(r) -> float:
    st = analysis.error_stats(r)
    return max(st["phi_rms"], st["alpha_rms"])


def _err_max(r) -> float:
    st = analysis.error_stats(r)
    return max(st["phi_max"], st["alpha_max"])


def _alpha_rel_err(r) -> float:
    """Largest ``|e_alpha|`` in % of the largest ``|alpha_d|``."""
    e = np.abs(r.errors()[:, 1])
    a = np.nanmax(np.abs(r.ref[:, 3]))
    return 100.0 * float(np.nanmax(e)) / a if a > 0 else float("nan")


def _screw_slip(r) -> float:
    return analysis.screw_slip(r, _contact_radius(r))


def _rising_fraction(r) -> float:
    """Share of the samples with ``z'' >= 0`` (to 1e-9 m/s between samples)."""
    zd = np.asarray(r.channels["z_dot"])
    return float(np.mean(np.diff(zd) >= -1e-9))


def _rates_r2(r) -> float:
    return min(analysis.linear_fit_r2(r.t, r.x[:, 1]), analysis.linear_fit_r2(r.t, r.x[:, 3]))


_energy = analysis.mechanical_work


def _tm_mean(r) -> float:
    return float(np.nanmean(r.u[:, 0]))


def _ratio(smc, fl, k: str) -> float:
    a = analysis.error_stats(smc)[f"{k}_rms"]
    b = analysis.error_stats(fl)[f"{k}_rms"]
    return a / b if b > 0 else float("nan")


def _deviation(r, src, t_to: float | None = None) -> dict[str, float]:
    """Relative RMS deviation of ``r`` from ``src`` in phi, alpha and z over ``t <= t_to`` (common samples)."""
    n = len(r.t) if t_to is None else int(np.searchsorted(r.t, t_to + 1e-12))
    n = min(n, len(src.t))
    out = {}
    for nm, fn in (("phi", lambda x: x.x[:, 0]), ("alpha", lambda x: x.x[:, 2]), ("z", lambda x: x.channels["z"])):
        out[nm] = analysis.relative_rms(np.asarray(fn(r))[:n], np.asarray(fn(src))[:n])
    return out


def _input_jump(r) -> float:
    """Largest change of an input between successive samples, relative to its range."""
    u = r.u
    rng = np.ptp(u, axis=0)
    return float(np.max(np.abs(np.diff(u, axis=0)) / np.where(rng > 0, rng, 1.0)))


_FAILED = ("diverged", "lost wall", "slip", "singular limit", "failed")


def _num(v: str) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _converging(row: Mapping[str, str], tol: tuple[float, float]) -> bool:
    """A member that finished and, on each axis, ends below ``max(tolerance, 0.9 |e(0)|)``
    (``e(0)``: its initial offset): attracted, or on its way when the horizon ends."""
    if row["status"] != "ok":
        return False
    for ax, t in zip(("phi", "alpha"), tol):
        e0 = abs(_num(row.get(f"offset.{ax}", "0")) or 0.0)
        if not abs(_num(row[f"{ax}_err_final"])) <= max(t, 0.9 * e0):
            return False
    return True


def _variant_rows(sw: Sweep, variant: str) -> tuple[float, list[Mapping[str, str]]]:
    """``(longest horizon [s], rows of ``variant`` at it)``; a sweep without a variant axis is one variant."""
    rows = [r for r in sw.rows if r.get("variant", variant) == variant]
    if not rows:
        return math.nan, []
    t = max(_num(r.get("t_end", "nan")) for r in rows) if "t_end" in rows[0] else math.nan
    return t, [r for r in rows if not math.isfinite(t) or _num(r["t_end"]) == t]


def _axis_extent(rows, ax: str, ok) -> tuple[float, float]:
    """``(extent, grid edge)`` [rad] along ``ax`` through the origin (the other offset 0): the largest
    ``|offset|`` up to which every member satisfies ``ok`` on both sides (``inf``: the whole axis,
    0: not even the origin), and the largest ``|offset|`` of the grid."""
    other = "alpha" if ax == "phi" else "phi"
    line = sorted((_num(r[f"offset.{ax}"]), ok(r)) for r in rows if _num(r.get(f"offset.{other}", "0")) == 0.0)
    if not line:
        return math.nan, math.nan
    edge = max(abs(v) for v, _ in line)
    if all(g for _, g in line):
        return math.inf, edge
    if not any(g for v, g in line if v == 0.0):
        return 0.0, edge
    ext = math.inf
    for side in (1, -1):
        best = 0.0
        for v, g in sorted((abs(v), g) for v, g in line if v * side > 0):
            if not g:
                break
            best = v
        ext = min(ext, best)
    return ext, edge


def _doa(sw: Sweep, variant: str) -> dict | None:
    """Domain of attraction of ``variant`` at the sweep's longest horizon: the extents in phi and
    alpha of the converging members (:func:`_converging`) and of those attracted within the
    tolerances, the counts, and the horizon check (cells of the same outcome at half the horizon)."""
    if sw is None:
        return None
    t, rows = _variant_rows(sw, variant)
    if not rows:
        return None
    tol = (sw.spec.phi_tolerance, sw.spec.alpha_tolerance)
    conv = lambda r: _converging(r, tol)  # noqa: E731
    att = lambda r: r["outcome"] == "attracted"  # noqa: E731
    d = {"t_end": t, "cells": len(rows), "tol": tol,
         "attracted": sum(att(r) for r in rows), "converging": sum(conv(r) for r in rows),
         "failed": sum(r["outcome"] in _FAILED for r in rows),
         "causes": sorted({r.get("failure_cause") or r["outcome"] for r in rows if r["outcome"] in _FAILED})}
    for ax in ("phi", "alpha"):
        d[f"{ax}_conv"], d[f"{ax}_edge"] = _axis_extent(rows, ax, conv)
        d[f"{ax}_att"], _ = _axis_extent(rows, ax, att)
    half = {(r["offset.phi"], r["offset.alpha"]): r["outcome"] for r in sw.rows
            if r.get("variant", variant) == variant and "t_end" in r and _num(r["t_end"]) == t / 2}
    if half:
        d["horizon_same"] = sum(half.get((r["offset.phi"], r["offset.alpha"])) == r["outcome"] for r in rows)
    return d


def _ext(v: float, edge: float) -> str:
    return f">= {edge:g} (whole grid)" if math.isinf(v) else f"{v:.3g}"


def _doa_text(d) -> str:
    if d is None:
        return "not run"
    hz = (f"; same outcome at {d['t_end'] / 2:g} s in {d['horizon_same']}/{d['cells']} cells"
          if "horizon_same" in d else "")
    return (f"converging up to alpha {_ext(d['alpha_conv'], d['alpha_edge'])}, phi {_ext(d['phi_conv'], d['phi_edge'])} "
            f"rad; within tolerance at {d['t_end']:g} s up to alpha {_ext(d['alpha_att'], d['alpha_edge'])}, phi "
            f"{_ext(d['phi_att'], d['phi_edge'])} rad ({d['attracted']} attracted, {d['converging']} converging, "
            f"{d['failed']} failed of {d['cells']} cells{hz})" + (f"; failures: {', '.join(d['causes'])}" if d["causes"] else ""))


def _smallest_offset(sw: Sweep, variant: str, ax: str):
    """The member of ``variant`` (longest horizon) at the smallest positive offset on ``ax``, the
    other offset 0, or None."""
    if sw is None:
        return None
    _, rows = _variant_rows(sw, variant)
    other = "alpha" if ax == "phi" else "phi"
    line = [r for r in rows if _num(r.get(f"offset.{ax}", "0")) > 0 and _num(r.get(f"offset.{other}", "0")) == 0.0]
    return min(line, key=lambda r: _num(r[f"offset.{ax}"])) if line else None


# ---- the claims ------------------------------------------------------------------------------------

def _one(rid_fn, ids, text, tag="", whole=False) -> tuple[Show, ...]:
    return tuple(Show(tag, (rid_fn(i),), text, whole) for i in ids)


def _acc_text(r) -> str:
    return f"RMS {_f(_err_rms(r), 'rad', 2)}, max {_f(_err_max(r), 'rad', 2)}"


def _crit_smc_accuracy(groups, s):
    runs = [g[0] for g in groups]
    w, wm = max(_err_rms(r) for r in runs), max(_err_max(r) for r in runs)
    return w < 0.05, (f"over the finished corrected-model and MuJoCo SMC runs the worst RMS error (phi or alpha) is "
                      f"{w:.2g} rad and the worst max |e| {wm:.2g} rad; criterion: RMS of order 1e-2 or smaller "
                      "(< 0.05 rad).")


def _inputs_text(r) -> str:
    return f"max|T_m| {_f(analysis.peak_input(r, 0), 'N m')}; max|T_s| {_f(analysis.peak_input(r, 1), 'N m')}"


def _crit_smc_inputs(groups, s):
    runs = [g[0] for g in groups]
    peaks = [max(analysis.peak_input(r, 0), analysis.peak_input(r, 1)) for r in runs]
    return all(1.0 <= p <= 4.0 for p in peaks), (
        f"peak |input| of the finished SMC runs: {', '.join(f'{p:.3g}' for p in peaks)} N m over "
        f"{_horizon(runs[0]):.3g} s; criterion: within a factor 2 of 2 N m (the peak grows with the gravity "
        "torque R tan(alpha) M g as alpha_d rises).")


_LQR_START = 0.5  # s: "at the start" of the LQR runs (Figs. 9-10)


def _start_inputs_text(r) -> str:
    return (f"T_m {_f(analysis.peak_input(r, 0, t_to=_LQR_START), 'N m')}, "
            f"T_s {_f(analysis.peak_input(r, 1, t_to=_LQR_START), 'N m')}")


def _crit_lqr_inputs(groups, s):
    (r,), = groups
    tm, ts = analysis.peak_input(r, 0, t_to=_LQR_START), analysis.peak_input(r, 1, t_to=_LQR_START)
    good = 5 <= tm <= 20 and 7.5 <= ts <= 30
    return good and r.ok, (f"peaks over the first {_LQR_START} s with Table 2 gains on the paper model: T_m {tm:.3g}, "
                           f"T_s {ts:.3g} N m (criterion: within a factor 2 of 10 and 15 N m, and the run finishes); "
                           "our runs start on the reference, the paper's initial state is not stated.")


def _alpha_err_text(r) -> str:
    return f"{percent(_alpha_rel_err(r), 2)}, overshoot {_f(analysis.overshoot(r, 'alpha'), 'rad', 2)}"


def _crit_lqr_alpha_error(groups, s):
    (r,), = groups
    pct, ov = _alpha_rel_err(r), analysis.overshoot(r, "alpha")
    return r.ok and 5.0 <= pct <= 20.0 and ov > 0, (
        f"with Table 2 gains on the paper model the largest |e_alpha| is {percent(pct, 2)} of max |alpha_d| and the "
        f"overshoot {ov:.2g} rad (criterion: 5-20 % with an overshoot, and the run finishes); the LQR feedforward "
        "and the initial state of the paper's runs are not stated.")


def _track_text(r) -> str:
    return "tracks to the end" if r.ok else "stops"


def _crit_table2_lqr(groups, s):
    (r,), = groups
    others = [x for x in (s.get(M, "lqr_table2_corrected"), s.get(M, "lqr_table2_mujoco")) if x is not None]
    rest = ("did not run" if not others else "track" if all(x.ok for x in others) else "do not")
    return r.ok, (f"on the paper model the Table 2 gains {'track' if r.ok else 'fail'} (criterion: the paper-model "
                  f"run finishes); on the corrected model and MuJoCo they {rest} (the steering row K2 acts on an "
                  "inertia of Gamma I_wheel = 6e-8 kg m^2).")


def _doa_show(tag: str, sweep: str, variant: str) -> Show:
    return Show(tag, (_m(f"sweep:{sweep}"),), lambda sw: _doa_text(_doa(sw, variant)))


#: The DoA sweeps of the MATLAB study per column, and their variants (SMC, LQR Table 2, LQR computed).
_DOA_SWEEPS = (("doa_paper", "paper"), ("doa", "corrected"), ("doa_mujoco", "mujoco"))
_PAPER_LQR = ("not simulated (with continuous feedback the paper model's LQR runs take minutes of CPU each: "
              "6 s at the origin, the 3e6 right-hand-side budget spent before 1.75 s from a 10 rad offset)")


def _doa_column(sweep: str, model: str):
    if model == "paper":
        return (_doa_show("SMC", sweep, "smc_paper"), Show("LQR", (), lambda: _PAPER_LQR))
    return (_doa_show("SMC", sweep, f"smc_{model}"), _doa_show("LQR Table 2", sweep, f"lqr_table2_{model}"),
            _doa_show("LQR computed", sweep, f"lqr_computed_{model}"))


def _factor2(v: float, paper: float) -> bool:
    return math.isfinite(v) and paper / 2 <= v <= 2 * paper


def _crit_doa(groups, s):
    (sw,), = groups
    smc, lqr, t2 = (_doa(sw, f"{c}_corrected") for c in ("smc", "lqr_computed", "lqr_table2"))
    if smc is None or lqr is None:
        return None, "the corrected model's SMC or computed-LQR grid is missing."
    smc_ok = smc["converging"] == smc["cells"]
    lqr_ok = _factor2(lqr["alpha_conv"], 1.0) and _factor2(lqr["phi_conv"], 15.0)
    t2_txt = "" if t2 is None else (f"; with the Table 2 gains LQR converges up to alpha "
                                    f"{_ext(t2['alpha_conv'], t2['alpha_edge'])}, phi {_ext(t2['phi_conv'], t2['phi_edge'])} rad")
    return smc_ok and lqr_ok, (
        f"on the corrected model (grid of {smc['cells']} initial offsets up to {smc['phi_edge']:g} rad in phi and "
        f"{smc['alpha_edge']:g} rad in alpha, {smc['t_end']:g} s), SMC converges from {smc['converging']} of "
        f"{smc['cells']} cells ({smc['attracted']} within tolerance: the reference reaches the singular margin at "
        f"3.74 s, so SMC's finite-rate reaching from a large phi offset cannot finish); LQR with computed gains "
        f"converges up to alpha {_ext(lqr['alpha_conv'], lqr['alpha_edge'])}, phi {_ext(lqr['phi_conv'], lqr['phi_edge'])} "
        f"rad{t2_txt} (converging: the run finishes and |e| ends below max(tolerance, 0.9 |e(0)|) on both axes); "
        "criterion: SMC converges from every cell, LQR (computed gains, the LQR "
        "that stabilises this model) within a factor 2 of 1 rad (alpha) and 15 rad (phi); the paper model's LQR "
        "cannot be simulated at this cost.")


def _overshoot_part(sw: Sweep, variant: str) -> str:
    parts = []
    for ax in ("phi", "alpha"):
        r = _smallest_offset(sw, variant, ax)
        if r is None:
            continue
        off = _num(r[f"offset.{ax}"])
        if r["outcome"] != "attracted":
            cause = r.get("failure_cause")
            why = r["outcome"] + (f": {cause}" if cause and cause != r["outcome"] else "")
            parts.append(f"{ax} from {off:g} rad: not settled ({why})")
        else:
            parts.append(f"{ax} overshoot {_f(_num(r[f'{ax}_overshoot']), 'rad')} from {off:g} rad")
    return "; ".join(parts) or "no offset member"


def _overshoot_show(tag: str, sweep: str, variant: str) -> Show:
    return Show(tag, (_m(f"sweep:{sweep}"),), lambda sw: _overshoot_part(sw, variant))


def _overshoots(sw: Sweep, variant: str) -> list[float]:
    """Overshoots [rad] of the settled smallest-offset members of ``variant`` (phi and alpha axes)."""
    out = []
    for ax in ("phi", "alpha"):
        r = _smallest_offset(sw, variant, ax)
        if r is not None and r["outcome"] == "attracted":
            out.append(_num(r[f"{ax}_overshoot"]))
    return out


def _crit_overdamped(groups, s):
    smc, lqr = [], []
    for sweep, model in _DOA_SWEEPS[1:]:
        sw = s.lookup(_m(f"sweep:{sweep}"))
        if sw is not None:
            smc += _overshoots(sw, f"smc_{model}")
            lqr += _overshoots(sw, f"lqr_computed_{model}")
    if not smc or not lqr:
        return None, "no SMC or LQR member settled from the smallest offsets."
    smc_od = all(v < 1e-3 for v in smc)
    lqr_ud = all(v >= 1e-3 for v in lqr)
    return smc_od and lqr_ud, (f"SMC {'never overshoots' if smc_od else 'overshoots'} (largest {max(smc):.2g} rad) and "
                               f"LQR with computed gains {'overshoots' if lqr_ud else 'does not always overshoot'} "
                               f"(smallest {min(lqr):.2g} rad), criterion 1e-3 rad, from the smallest phi and alpha "
                               "offsets of the corrected-model and MuJoCo grids that settle within the horizon.")


def _wheel_text(r) -> str:
    return f"{_f(float(analysis.wheel_path_error(r, _contact_radius(r))[-1]), 'm')} at t = {_horizon(r):.3g} s"


def _wheel_col(suffix: str) -> tuple[Show, ...]:
    return tuple(Show(tag, (_m(f"{rid}_{suffix}"),), _wheel_text)
                 for tag, rid in (("LQR Table 2", "lqr_table2"), ("LQR computed", "lqr_computed"), ("SMC", "smc")))


def _crit_wheel_path(groups, s):
    return None, ("Eq. 51's alpha_d = 0.1 t^2 reaches pi/2 at t = 3.96 s, so no run reaches 10 s; the values are the "
                  "wheel's distance from the reference wheel at the end of our horizon.")


def _eq50_crossing():
    from pipesim.references import make_reference

    return make_reference("eq50").first_crossing(10.0, margin=math.pi / 2 - 1e-12)


def _crit_horizon(groups, s):
    from pipesim.references import make_reference

    tc = _eq50_crossing()
    a61 = float(make_reference("eq61").alpha(4.0))
    return not (tc is not None and tc < 10), (
        f"the reference Eq. 51 is singular (alpha_d = pi/2) at t = {_f(tc)} s, before 10 s; Eq. 61 of the ADAMS study "
        f"stays clear (alpha_d(4 s) = {a61:.3g} rad).")


def _horizon_text() -> str:
    tc = _eq50_crossing()
    return f"alpha_d = pi/2 at t = {tc:.4g} s" if tc is not None else "n/a"


_FLUID_PAIRS = (("smc_flow_paper", "smc_empty_paper"), ("smc_flow_corrected", "smc_empty_corrected"),
                ("smc_flow_mujoco", "smc_empty_mujoco"))


def _fluid_err_text(ra, rb) -> str:
    return (f"max|e_phi| flow {_f(analysis.error_stats(ra)['phi_max'], 'rad')}, "
            f"empty {_f(analysis.error_stats(rb)['phi_max'], 'rad')}")


def _fluid_tm_text(ra, rb) -> str:
    d = _tm_mean(ra) - _tm_mean(rb)
    return (f"mean T_m flow {_tm_mean(ra):.4g}, empty {_tm_mean(rb):.4g} N m "
            f"(+{d:.3g} N m, {percent(100 * d / abs(_tm_mean(rb)), 2)})")


def _crit_fluid_tracking(groups, s):
    diffs = [abs(analysis.error_stats(a)["phi_max"] - analysis.error_stats(b)["phi_max"]) for a, b in groups]
    return max(diffs) < 1e-2, (f"the largest change of max |e_phi| between flow and empty is {max(diffs):.2g} rad over "
                               "the finished pairs (criterion: < 1e-2 rad, the paper's accuracy).")


def _crit_fluid_input(groups, s):
    incs = [_tm_mean(a) - _tm_mean(b) for a, b in groups]
    why = (f"mean T_m rises by {', '.join(f'{i:.3g}' for i in incs)} N m with the flow at the paper's rho = 1 kg/m^3 "
           "(air-like; the drag is A C_D rho v^2 = 0.063 N at 3 m/s; criterion: higher in every finished pair); "
           "see the water runs for a liquid.")
    w = s.get(F, "smc_water_corrected")
    if w is not None and w.ok and s.get(F, "smc_empty_corrected") is not None:
        why += f" With water on the corrected model: mean T_m {_tm_mean(w):.3g} N m."
    return all(i > 0 for i in incs), why


def _ratio_text(sm, fl) -> str:
    return f"RMS ratio SMC/FL: phi {_ratio(sm, fl, 'phi'):.3g}, alpha {_ratio(sm, fl, 'alpha'):.3g}"


def _crit_adams_ratio(groups, s):
    (sm, fl), = groups
    rp = _ratio(sm, fl, "phi")
    sp, fp = s.get(A, "smc_paper"), s.get(A, "fl_paper")
    paper_ok = sp is not None and fp is not None and sp.ok and fp.ok
    return 0.05 <= rp <= 0.2, (f"on MuJoCo with Eq. 60 drag, SMC's RMS phi error is {rp:.2g} of FL's (criterion: "
                               f"0.05-0.2); the paper-model controllers "
                               f"{'also finish' if paper_ok else 'do not finish on MuJoCo'}.")


def _max_err_text(r) -> str:
    return _f(_err_max(r), "rad max|e|")


def _crit_fl_fails(groups, s):
    (fl,), = groups
    e = _err_max(fl)
    return (not fl.ok) or e > 0.1, (f"FL[corrected] on MuJoCo with drag {'stops' if not fl.ok else 'finishes'} with "
                                    f"max |e| {e:.2g} rad (criterion for 'fails': the run stops or max |e| > 0.1 rad).")


_REPLAY_WINDOW = 2.0  # s: the window of the open-loop replay comparison (the steered comparison's horizon)


def _replay_text(r, src) -> str:
    w = _deviation(r, src, _REPLAY_WINDOW)
    return (f"open-loop replay of SMC's MuJoCo inputs, first {_REPLAY_WINDOW:g} s, relative RMS from MuJoCo: "
            f"phi {percent(100 * w['phi'], 2)}, alpha {percent(100 * w['alpha'], 2)}, z {percent(100 * w['z'], 2)}")


def _steered_text(mj, model) -> str:
    d = _deviation(mj, model)
    return (f"{_horizon(model):g} s, relative RMS from MuJoCo: phi {percent(100 * d['phi'], 2)}, "
            f"alpha {percent(100 * d['alpha'], 2)}, z {percent(100 * d['z'], 2)}")


def _model_vs_adams_col(model: str) -> tuple[Show, ...]:
    return (Show("", (_a(f"replay_{model}"), _a("smc_corrected")), _replay_text),
            Show("steered comparison (same T_m profile, one steering law on both plants)",
                 (_a("steered_mujoco"), _a(f"steered_{model}")), _steered_text))


def _crit_model_vs_adams(groups, s):
    (mj, pm), (_, cm) = groups
    sp, sc = _deviation(mj, pm), _deviation(mj, cm)
    return sp["phi"] < 0.03 and sp["z"] < 0.03, (
        f"with the same T_m profile and one steering law on both plants, the paper model's phi and z deviate from "
        f"MuJoCo by {percent(100 * sp['phi'], 2)} and {percent(100 * sp['z'], 2)} (relative RMS over "
        f"{_horizon(pm):g} s), the corrected model's by {percent(100 * sc['phi'], 2)} and {percent(100 * sc['z'], 2)} "
        "(criterion: 3 % on the paper model). The open-loop replays diverge "
        "on both models because the steering equation is open-loop unstable.")


def _crit_kinematics(groups, s):
    (r,), = groups
    v = _screw_slip(r)
    return v < 0.03, (f"on MuJoCo (SMC, ADAMS study) the screw slip peaks at {v:.2g} of the peak axial speed "
                      "(criterion: 3 %); the analytic plants integrate Eq. 1 itself.")


def _crit_axial_velocity(groups, s):
    fr = min(_rising_fraction(g[0]) for g in groups)
    return fr > 0.95, (f"z' rises at {percent(100 * fr)} of the samples or more in every finished SMC run "
                       "(criterion: 95 %).")


def _crit_linear_rates(groups, s):
    v = min(_rates_r2(g[0]) for g in groups)
    return v > 0.99, f"the worst R^2 of a straight-line fit over the finished SMC runs is {v:.4f} (criterion: 0.99)."


def _inverse_text(r) -> str:
    dt = float(r.t[1] - r.t[0]) if len(r.t) > 1 else float("nan")
    return (f"max|T_m| {np.max(np.abs(r.u[:, 0])):.3g} N m, max|T_s| {np.max(np.abs(r.u[:, 1])):.3g} N m; "
            f"largest step between {1e3 * dt:.2g} ms samples {percent(100 * _input_jump(r), 2)} of the range")


def _crit_inverse_dynamics(groups, s):
    v = max(_input_jump(g[0]) for g in groups)
    return v < 0.02, (f"no step between samples exceeds {percent(100 * v, 2)} of the input's range "
                      "(criterion: 2 %); the paper model's T_s is dominated by Eq. 15's gravity and phi'^2 terms "
                      "(errata items 1-2).")


def _energy_text(r) -> str:
    return _f(_energy(r), "J")


_ENERGY_PAIRS = (("smc_paper", "lqr_computed_paper"), ("smc_corrected", "lqr_computed_corrected"),
                 ("smc_mujoco", "lqr_computed_mujoco"))


def _crit_energy(groups, s):
    more = all(_energy(a) > _energy(b) for a, b in groups)
    return more, ("mechanical work int |T_m phi'| + |T_s alpha'| dt of SMC is "
                  f"{'higher' if more else 'not higher in every pair'} than computed LQR's (criterion: higher in "
                  "every finished pair; both track the same reference, so the work differs only through the feedback).")



_OB = "obstacle_bypass"
_BYPASS_HALF = 0.5   # the recorded paths keep at least half the planned clearance (the planner's margin is for the plan)


def _ob(rid: str) -> str:
    return f"{_OB}/{rid}"


def _bp(r) -> dict:
    return dict(r.manifest.get("bypass", {}))


def _deposits_words(ids) -> str:
    """``[0, 2]`` -> ``"deposits 0, 2"``, ``[0]`` -> ``"deposit 0"``, ``[]`` -> ``"no deposit"``."""
    ids = sorted(ids)
    return f"deposit{'s' if len(ids) > 1 else ''} {', '.join(str(i) for i in ids)}" if ids else "no deposit"


def _bypass_text(r) -> str:
    b = _bp(r)
    hit = {o["deposit"] for o in b["overlaps"] if o["wheel"].startswith("rotor")}
    where = "deposits in the plant" if b["deposits_in_plant"] else "plant without deposits: geometric overlaps"
    n = b["contacts"]
    contacts = (f", {n} contact event{'s' if n > 1 else ''} (peak {_f(b['peak_contact_force'], 'N')})"
                if n else "")
    return (f"recorded rotor clearance {_f(1e3 * b['recorded_clearance_rotor'], 'mm')} (reference "
            f"{_f(1e3 * b['planned_clearance_rotor'], 'mm')}), rotor overlaps {_deposits_words(hit)}{contacts}, "
            f"time to goal {_f(b['time_to_goal'], 's')}, energy {_f(b['energy'], 'J')} ({where})")


def _crit_bypass(groups, s):
    (fixed, smc, fl), = groups
    bf, bs, bl = _bp(fixed), _bp(smc), _bp(fl)
    hits = sorted({o["deposit"] for o in bf["overlaps"] if o["wheel"].startswith("rotor")})
    hit = bool(hits) or bf["contacts"] > 0
    keeps = [b["recorded_clearance_rotor"] >= _BYPASS_HALF * b["planned_clearance_rotor"] > 0 for b in (bs, bl)]
    goal = smc.ok and fl.ok and all(math.isfinite(b["time_to_goal"]) for b in (bs, bl))
    fate = (f"stops at t = {fixed.failure_time:.3g} s ({fixed.failure_message})" if not fixed.ok else
            f"reaches the goal in {bf['time_to_goal']:.3g} s" if math.isfinite(bf["time_to_goal"]) else
            "does not reach the goal")
    where = ("with the deposits as collision geometry in the MuJoCo plant" if bf["deposits_in_plant"] else
             "measured as overlaps of the recorded wheel paths with the deposits' footprints (the plant ran without "
             "the deposits: it does not represent them)")
    hit_text = f"hit {_deposits_words(hits)}"
    reached = [f"{b['time_to_goal']:.3g} s" if math.isfinite(b["time_to_goal"]) else "not reached"
               for b in (bs, bl)]
    return hit and all(keeps) and goal, (
        f"the fixed pitch's rotor wheels {hit_text} ({bf['contacts']} contact(s) recorded, smallest clearance "
        f"{1e3 * bf['recorded_clearance_rotor']:.3g} mm); along the planned pitch the recorded rotor paths keep "
        f"{1e3 * bs['recorded_clearance_rotor']:.3g} mm (SMC) and {1e3 * bl['recorded_clearance_rotor']:.3g} mm (FL) "
        f"against {1e3 * bs['planned_clearance_rotor']:.3g} mm planned; the goal: {reached[0]} (SMC), "
        f"{reached[1]} (FL); the fixed-pitch robot {fate}; "
        f"criterion: the fixed pitch hits one or more deposits, both planned runs keep half the planned clearance "
        f"and reach the goal; {where}.")

# ---- the claims' criteria on the committed one-at-a-time sweeps (one row per controller) ----------

def _cell(m, variant: str, col: str) -> float:
    """A summary cell of a finished member (NaN if it did not finish)."""
    r = m[variant]
    return float(r[col]) if r["status"] == "ok" else math.nan


def _sens_ratio(m) -> float:
    return _cell(m, "smc", "phi_err_rms") / _cell(m, "fl", "phi_err_rms")


def _sens_fl_error(m) -> float:
    r = m["fl"]
    return math.inf if r["status"] != "ok" else max(float(r["phi_err_max"]), float(r["alpha_err_max"]))


def _sens_smc_accuracy(m) -> float:
    return max(_cell(m, "smc", "phi_err_rms"), _cell(m, "smc", "alpha_err_rms"))


_SENS_RATIO = Sensitivity(_sens_ratio, lambda v: 0.05 <= v <= 0.2, "RMS phi error SMC/FL [-]", (0.05, 0.2))
_SENS_FL = Sensitivity(_sens_fl_error, lambda v: v > 0.1, "FL max |e| [rad] (inf: the run stops)", (0.1, None))
_SENS_SMC = Sensitivity(_sens_smc_accuracy, lambda v: v < 0.05, "SMC's larger RMS error, phi or alpha [rad]",
                        (None, 0.05))

_SMC = ("smc_paper", "smc_corrected", "smc_mujoco")
_T2 = "K1 = [2.2618, 0.0180, -10.6091, 0.0063], K2 = [3.0803, 0.0184, 0.7177, 0.0887]"

#: Every claim of the table, in order.
CLAIMS: tuple[Claim, ...] = (
    Claim("smc_accuracy", "SMC tracks (and rejects the flow) with an accuracy of order 1e-2", "abstract; conclusions",
          "order 1e-2 (unit and measure not stated; rad assumed)",
          (_one(_m, ["smc_paper"], _acc_text), _one(_m, ["smc_corrected"], _acc_text),
           _one(_m, ["smc_mujoco"], _acc_text) + _one(_a, ["smc_corrected"], _acc_text,
                                                       tag="ADAMS study (Table 3, Eq. 60 drag)")),
          judged=((_m("smc_corrected"),), (_m("smc_mujoco"),), (_a("smc_corrected"),)), use="any",
          criterion=_crit_smc_accuracy, unavailable="the SMC runs on the corrected model and MuJoCo did not finish",
          sensitivity=_SENS_SMC),
    Claim("smc_inputs", "SMC needs inputs near 2 N m", "text on Figs. 9-10", "about 2 N m",
          tuple(_one(_m, [rid], _inputs_text) for rid in _SMC),
          judged=tuple((_m(rid),) for rid in _SMC), use="any", criterion=_crit_smc_inputs,
          unavailable="no SMC run of the MATLAB study finished"),
    Claim("lqr_inputs", "LQR needs about 10 N m (T_m) and 15 N m (T_s) at the start", "text on Figs. 9-10",
          "10 N m and 15 N m",
          tuple(_one(_m, [f"lqr_table2_{c}"], _start_inputs_text, tag="Table 2")
                + _one(_m, [f"lqr_computed_{c}"], _start_inputs_text, tag="computed")
                for c in ("paper", "corrected", "mujoco")),
          judged=((_m("lqr_table2_paper"),),), judge_on="recorded", criterion=_crit_lqr_inputs, window=_LQR_START,
          unavailable="the Table 2 LQR run on the paper model did not run"),
    Claim("lqr_alpha_error", "LQR: about 10 % error in alpha at its maximum, with overshoot", "text on Fig. 8",
          "about 10 %",
          tuple(_one(_m, [f"lqr_table2_{c}"], _alpha_err_text, tag="Table 2")
                + _one(_m, [f"lqr_computed_{c}"], _alpha_err_text, tag="computed")
                + (_one(_m, [f"lqr_noff_{c}"], _alpha_err_text, tag="no feedforward") if c != "mujoco" else ())
                for c in ("paper", "corrected", "mujoco")),
          judged=((_m("lqr_table2_paper"),),), judge_on="recorded", criterion=_crit_lqr_alpha_error,
          unavailable="the Table 2 LQR run on the paper model did not run"),
    Claim("table2_lqr", "the Table 2 LQR gains K1, K2 stabilise the tracking loop", "Table 2; Figs. 7-12", _T2,
          tuple(_one(_m, [f"lqr_table2_{c}"], _track_text) for c in ("paper", "corrected", "mujoco")),
          judged=((_m("lqr_table2_paper"),),), judge_on="present", criterion=_crit_table2_lqr,
          unavailable="the Table 2 LQR run did not run"),
    Claim("doa", "LQR's domain of attraction is about 1 rad in alpha and 15 rad in phi; SMC works over the whole "
          "workspace", "text on Figs. 13-14; conclusions", "1 rad (alpha), 15 rad (phi)",
          tuple(_doa_column(sw, model) for sw, model in _DOA_SWEEPS),
          judged=((_m("sweep:doa"),),), judge_on="present", criterion=_crit_doa,
          unavailable="the corrected model's domain-of-attraction grid did not run"),
    Claim("overdamped", "from an initial error SMC converges over-damped, LQR under-damped", "text on Figs. 7-8",
          NOT_RECOVERABLE + " (qualitative)",
          ((_overshoot_show("SMC", "doa_paper", "smc_paper"), Show("LQR", (), lambda: "not simulated")),
           (_overshoot_show("SMC", "doa", "smc_corrected"), _overshoot_show("LQR", "doa", "lqr_computed_corrected")),
           (_overshoot_show("SMC", "doa_mujoco", "smc_mujoco"),
            _overshoot_show("LQR", "doa_mujoco", "lqr_computed_mujoco"))),
          judged=((_m("sweep:doa"),),), judge_on="present", criterion=_crit_overdamped,
          unavailable="the corrected model's domain-of-attraction grid did not run"),
    Claim("wheel_path", "LQR's wheel path is about 0.5 m off after 10 s", "text on Fig. 15", "about 0.5 m at t = 10 s",
          (_wheel_col("paper"), _wheel_col("corrected"), _wheel_col("mujoco")),
          judged=(), criterion=_crit_wheel_path),
    Claim("horizon", "the MATLAB study's errors are discussed 'after 10 sec' (Eq. 51 reference)",
          "text on Fig. 15; physics notes", "10 s",
          ((Show("", (), _horizon_text),), "same reference", "same reference"),
          judged=(), criterion=_crit_horizon),
    Claim("fluid_tracking", "in flowing fluid SMC keeps the same tracking as in an empty pipe", "text on Fig. 16a",
          NOT_RECOVERABLE + " (the curves coincide)",
          tuple((Show("", (_fl(a), _fl(b)), _fluid_err_text),) for a, b in _FLUID_PAIRS),
          judged=tuple((_fl(a), _fl(b)) for a, b in _FLUID_PAIRS), use="any", criterion=_crit_fluid_tracking,
          unavailable="no flow/empty pair of runs finished"),
    Claim("fluid_input", "in flowing fluid SMC needs a larger T_m", "text on Fig. 16b", NOT_RECOVERABLE + " (larger)",
          tuple((Show("", (_fl(a), _fl(b)), _fluid_tm_text, whole=True),) for a, b in _FLUID_PAIRS),
          judged=tuple((_fl(a), _fl(b)) for a, b in _FLUID_PAIRS), use="any", criterion=_crit_fluid_input,
          unavailable="no flow/empty pair of runs finished"),
    Claim("adams_ratio", "on the ADAMS plant with Eq. 60 drag SMC's error is about one tenth of FL's (accuracy up to "
          "90 % better)", "text on Figs. 19-20; conclusions", "about 0.1",
          ((Show("", (_a("smc_analytic_paper"), _a("fl_analytic_paper")), _ratio_text, whole=True),),
           (Show("", (_a("smc_analytic_corrected"), _a("fl_analytic_corrected")), _ratio_text, whole=True),),
           (Show("", (_a("smc_corrected"), _a("fl_corrected")), _ratio_text, whole=True),
            Show("with paper internal models", (_a("smc_paper"), _a("fl_paper")), _ratio_text, whole=True))),
          judged=((_a("smc_corrected"), _a("fl_corrected")),), criterion=_crit_adams_ratio,
          unavailable="the MuJoCo SMC or FL run with corrected internal models did not finish",
          sensitivity=_SENS_RATIO),
    Claim("fl_fails", "FL fails in the presence of the drag, SMC handles it", "control design section",
          "fails (no number)",
          (_one(_a, ["fl_analytic_paper"], _max_err_text), _one(_a, ["fl_analytic_corrected"], _max_err_text),
           _one(_a, ["fl_corrected"], _max_err_text) + _one(_a, ["fl_paper"], _max_err_text,
                                                           tag="paper internal model")),
          judged=((_a("fl_corrected"),),), judge_on="present", criterion=_crit_fl_fails,
          unavailable="the MuJoCo FL run did not run", sensitivity=_SENS_FL),
    Claim("model_vs_adams", "the model (Eqs. 14-16) is verified against ADAMS [32]", "text after Fig. 6",
          NOT_RECOVERABLE + " (verified, no number)",
          (_model_vs_adams_col("paper"), _model_vs_adams_col("corrected"),
           (Show("", (_a("smc_corrected"),), lambda r: "the plant itself"),)),
          judged=((_a("steered_mujoco"), _a("steered_paper")), (_a("steered_mujoco"), _a("steered_corrected"))),
          criterion=_crit_model_vs_adams, unavailable="the steered comparison did not finish on both models"),
    Claim("kinematics", "z' = R tan(alpha) phi' (Eq. 1)", "Eqs. 1-5", "exact (kinematic)",
          ("holds by construction", "holds by construction",
           _one(_a, ["smc_corrected"], lambda r: f"{_f(_screw_slip(r))} (max |z' - R tan(alpha) phi'| / max |z'|)")),
          judged=((_a("smc_corrected"),),), judge_on="recorded", criterion=_crit_kinematics,
          unavailable="the MuJoCo SMC run of the ADAMS study is missing"),
    Claim("axial_velocity", "the robot's axial velocity increases as alpha increases", "text on Fig. 4",
          NOT_RECOVERABLE + " (increasing)",
          tuple(_one(_m, [rid], lambda r: f"{_f(_rising_fraction(r))} of samples with z'' >= 0") for rid in _SMC),
          judged=tuple((_m(rid),) for rid in _SMC), use="any", criterion=_crit_axial_velocity,
          unavailable="no SMC run finished"),
    Claim("linear_rates", "the velocity states rise linearly", "text on Fig. 5", NOT_RECOVERABLE + " (linear)",
          tuple(_one(_m, [rid], lambda r: f"R^2 of a line through phi', alpha': {_f(_rates_r2(r), digits=5)}")
                for rid in _SMC),
          judged=tuple((_m(rid),) for rid in _SMC), use="any", criterion=_crit_linear_rates,
          unavailable="no SMC run finished"),
    Claim("inverse_dynamics", "the inverse-dynamics inputs along Eqs. 50-51 (no disturbance) are smooth",
          "text on Fig. 6", NOT_RECOVERABLE + " (smooth)",
          (_one(_m, ["inverse_dynamics_paper"], _inverse_text), _one(_m, ["inverse_dynamics_corrected"], _inverse_text),
           "not applicable (analytic)"),
          judged=((_m("inverse_dynamics_paper"),), (_m("inverse_dynamics_corrected"),)),
          criterion=_crit_inverse_dynamics, unavailable="the inverse-dynamics step of the MATLAB study did not run"),
    Claim("energy", "SMC's better tracking comes from a higher consumption of energy", "conclusions",
          NOT_RECOVERABLE + " (higher)",
          tuple(_one(_m, [a], _energy_text, tag="SMC") + _one(_m, [b], _energy_text, tag="LQR computed")
                for a, b in _ENERGY_PAIRS),
          judged=tuple((_m(a), _m(b)) for a, b in _ENERGY_PAIRS), use="any", criterion=_crit_energy,
          unavailable="no SMC/LQR pair finished"),
    Claim("obstacle_bypass", "the steerable robot can bypass obstacles that a fixed-pitch robot hits",
          "abstract; conclusions", "qualitative ('the robot is able to bypass the obstacles')",
          ("not simulated (the paper's equations have no wall deposits)",
           "not simulated (the analytic plant does not represent deposits)",
           (Show("fixed pitch, SMC", (_ob("bypass_fixed_smc"),), _bypass_text),
            Show("planned, SMC", (_ob("bypass_planned_smc"),), _bypass_text),
            Show("planned, FL", (_ob("bypass_planned_fl"),), _bypass_text))),
          judged=((_ob("bypass_fixed_smc"), _ob("bypass_planned_smc"), _ob("bypass_planned_fl")),),
          criterion=_crit_bypass, judge_on="recorded",
          unavailable="the obstacle_bypass study's runs did not run"),
)


def open_question_rows(study: Study) -> list[tuple[str, str, str, str]]:
    """FL on MuJoCo: RMS errors with and without drag for each internal model, and the share of the drag.

    Rows ``(internal model, RMS phi with drag, without drag, drag's share)``; the share is
    ``(rms_drag - rms_nodrag) / rms_drag`` (negative if the drag reduces the error).
    """
    out = []
    for model in ("corrected", "paper"):
        d, n = study.get(A, f"fl_{model}"), study.get(A, f"fl_{model}_nodrag")
        if d is None or n is None:
            out.append((model, "not run", "not run", "n/a"))
            continue
        rd, rn = analysis.error_stats(d)["phi_rms"], analysis.error_stats(n)["phi_rms"]
        share = (rd - rn) / rd if rd > 0 else float("nan")
        out.append((model, _f(rd, "rad") + _status(d), _f(rn, "rad") + _status(n),
                    percent(100 * share) if d.ok and n.ok else "n/a (a run stopped)"))
    return out
