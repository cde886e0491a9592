"""The claims table: each quantitative statement of the paper (and of the physics notes) checked on our runs.

:func:`evaluate_claims` maps a :class:`Study` (the results of the scenarios just run) to a list
of :class:`ClaimRow`: the claim in short, where the paper makes it, the paper's value (or "not
recoverable from the text"), our values on the paper model, the corrected model and the MuJoCo
plant, and a verdict with one sentence of why. Every number comes from the study's results;
a claim whose runs are missing or failed says so and is "not checkable".

Columns. "paper model": the analytic plant on Eqs. 14-16 as printed with controllers on the
same equations (the paper's own MATLAB world); "corrected model": the analytic plant on the
corrected equations with controllers on them; "MuJoCo plant": MuJoCo with controllers on the
corrected model (the paper-model controllers on MuJoCo are reported where they matter).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from pipesim.study import analysis

__all__ = ["ClaimRow", "Study", "evaluate_claims", "CLAIMS", "open_question_rows", "COLUMNS"]

COLUMNS = ("paper model", "corrected model", "MuJoCo plant")
REPRODUCED, NOT_REPRODUCED, NOT_CHECKABLE = "reproduced", "not reproduced", "not checkable"
NOT_RECOVERABLE = "not recoverable from the text"


@dataclass
class Study:
    """Results of a reproduction: ``results[scenario][run id]``, the scenarios, sweep outcomes."""

    results: Mapping[str, Mapping[str, object]]
    scenarios: Mapping[str, object]
    sweeps: Mapping[str, Mapping[str, list]] = field(default_factory=dict)  # scen -> sweep id -> [(base, off, Result)]
    quick: bool = False

    def get(self, scen: str, run_id: str):
        return self.results.get(scen, {}).get(run_id)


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


def _f(v: float, unit: str = "", digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    s = f"{v:.{digits}g}"
    return f"{s} {unit}".strip()


def _status(res) -> str:
    if res is None:
        return "not run"
    if res.ok:
        return ""
    return f" (failed at t = {res.failure_time:.3g} s: {res.failure_cause})"


def _cell(res, fn: Callable, unit="", digits=3) -> str:
    if res is None:
        return "not run"
    try:
        v = fn(res)
    except (KeyError, IndexError, ValueError):
        return "n/a"
    return _f(v, unit, digits) + _status(res)


def _ok(*rs) -> bool:
    return all(r is not None and r.ok for r in rs)


def _horizon(res) -> float:
    return float(res.t[-1]) if res is not None and len(res.t) else float("nan")


# ---- the claims --------------------------------------------------------------------------------

def _c_smc_accuracy(s: Study) -> ClaimRow:
    m = "matlab_study"
    runs = [s.get(m, "smc_paper"), s.get(m, "smc_corrected"), s.get(m, "smc_mujoco")]
    adams = s.get("adams_study", "smc_corrected")

    def rms(r):
        st = analysis.error_stats(r)
        return max(st["phi_rms"], st["alpha_rms"])

    def mx(r):
        st = analysis.error_stats(r)
        return max(st["phi_max"], st["alpha_max"])

    def cell(r):
        return "not run" if r is None else f"RMS {_f(rms(r), 'rad', 2)}, max {_f(mx(r), 'rad', 2)}" + _status(r)

    vals = [cell(r) for r in runs]
    vals[2] += f"; ADAMS study (Table 3, Eq. 60 drag): {cell(adams)}"
    claim, src, pv = ("SMC tracks (and rejects the flow) with an accuracy of order 1e-2", "abstract; conclusions",
                      "order 1e-2 (unit and measure not stated; rad assumed)")
    checked = [r for r in runs[1:] + [adams] if r is not None and r.ok]
    if not checked:
        return ClaimRow("smc_accuracy", claim, src, pv, tuple(vals), NOT_CHECKABLE,
                        "the SMC runs on the corrected model and MuJoCo did not finish.")
    w, wm = max(rms(r) for r in checked), max(mx(r) for r in checked)
    verdict = REPRODUCED if w < 0.05 else NOT_REPRODUCED
    why = (f"over the finished corrected-model and MuJoCo SMC runs the worst RMS error (phi or alpha) is {w:.2g} rad "
           f"and the worst max |e| {wm:.2g} rad; criterion: RMS of order 1e-2 or smaller (< 0.05 rad).")
    return ClaimRow("smc_accuracy", claim, src, pv, tuple(vals), verdict, why)


def _c_smc_inputs(s: Study) -> ClaimRow:
    m = "matlab_study"
    runs = [s.get(m, "smc_paper"), s.get(m, "smc_corrected"), s.get(m, "smc_mujoco")]
    vals = tuple("not run" if r is None else
                 f"max|T_m| {_f(analysis.peak_input(r, 0), 'N m')}; max|T_s| {_f(analysis.peak_input(r, 1), 'N m')}"
                 + _status(r) for r in runs)
    ok = [r for r in runs if r is not None and r.ok]
    if not ok:
        return ClaimRow("smc_inputs", "SMC needs inputs near 2 N m", "text on Figs. 9-10", "about 2 N m",
                        vals, NOT_CHECKABLE, "no SMC run of the MATLAB study finished.")
    peaks = [max(analysis.peak_input(r, 0), analysis.peak_input(r, 1)) for r in ok]
    inside = [1.0 <= p <= 4.0 for p in peaks]
    verdict = REPRODUCED if all(inside) else NOT_REPRODUCED
    why = (f"peak |input| of the finished SMC runs: {', '.join(f'{p:.3g}' for p in peaks)} N m over "
           f"{_horizon(ok[0]):.3g} s; criterion: within a factor 2 of 2 N m (the peak grows with the gravity "
           "torque R tan(alpha) M g as alpha_d rises).")
    return ClaimRow("smc_inputs", "SMC needs inputs near 2 N m", "text on Figs. 9-10", "about 2 N m",
                    vals, verdict, why)


def _c_lqr_inputs(s: Study) -> ClaimRow:
    m = "matlab_study"
    t_start = 0.5
    cols = (("lqr_table2_paper", "lqr_computed_paper"), ("lqr_table2_corrected", "lqr_computed_corrected"),
            ("lqr_table2_mujoco", "lqr_computed_mujoco"))
    vals = []
    for ids in cols:
        parts = []
        for rid in ids:
            r = s.get(m, rid)
            tag = "Table 2" if "table2" in rid else "computed"
            parts.append(f"{tag}: not run" if r is None else
                         f"{tag}: T_m {_f(analysis.peak_input(r, 0, t_to=t_start), 'N m')}, "
                         f"T_s {_f(analysis.peak_input(r, 1, t_to=t_start), 'N m')}" + _status(r))
        vals.append("; ".join(parts))
    r = s.get(m, "lqr_table2_paper")
    if r is None or len(r.t) < 2:
        verdict, why = NOT_CHECKABLE, "the Table 2 LQR run on the paper model did not run."
    else:
        tm, ts = analysis.peak_input(r, 0, t_to=t_start), analysis.peak_input(r, 1, t_to=t_start)
        good = 5 <= tm <= 20 and 7.5 <= ts <= 30
        verdict = REPRODUCED if good and r.ok else NOT_REPRODUCED
        why = (f"peaks over the first {t_start} s with Table 2 gains on the paper model: T_m {tm:.3g}, T_s {ts:.3g} N m "
               "(criterion: within a factor 2 of 10 and 15 N m); our runs start on the reference, the paper's initial "
               "state is not stated.")
    return ClaimRow("lqr_inputs", "LQR needs about 10 N m (T_m) and 15 N m (T_s) at the start",
                    "text on Figs. 9-10", "10 N m and 15 N m", tuple(vals), verdict, why)


def _alpha_rel_err(r) -> float:
    e = np.abs(r.errors()[:, 1])
    a = np.nanmax(np.abs(r.ref[:, 3]))
    return 100.0 * float(np.nanmax(e)) / a if a > 0 else float("nan")


def _c_lqr_alpha_error(s: Study) -> ClaimRow:
    m = "matlab_study"
    cols = (("lqr_table2_paper", "lqr_computed_paper", "lqr_noff_paper"),
            ("lqr_table2_corrected", "lqr_computed_corrected", "lqr_noff_corrected"),
            ("lqr_table2_mujoco", "lqr_computed_mujoco"))
    names = {"table2": "Table 2", "computed": "computed", "noff": "no feedforward"}
    vals = []
    for ids in cols:
        parts = []
        for rid in ids:
            r = s.get(m, rid)
            tag = names[rid.split("_")[1]]
            parts.append(f"{tag}: not run" if r is None else
                         f"{tag}: {_f(_alpha_rel_err(r), '%', 2)}, overshoot "
                         f"{_f(analysis.overshoot(r, 'alpha'), 'rad', 2)}" + _status(r))
        vals.append("; ".join(parts))
    r = s.get(m, "lqr_table2_paper")
    if r is None or len(r.t) < 2:
        verdict, why = NOT_CHECKABLE, "the Table 2 LQR run on the paper model did not run."
    else:
        pct = _alpha_rel_err(r)
        ov = analysis.overshoot(r, "alpha")
        good = r.ok and 5.0 <= pct <= 20.0 and ov > 0
        verdict = REPRODUCED if good else NOT_REPRODUCED
        why = (f"with Table 2 gains on the paper model the largest |e_alpha| is {pct:.2g} % of max |alpha_d| "
               f"and the overshoot {ov:.2g} rad (criterion: 5-20 % with an overshoot); the LQR feedforward and "
               "the initial state of the paper's runs are not stated.")
    return ClaimRow("lqr_alpha_error", "LQR: about 10 % error in alpha at its maximum, with overshoot",
                    "text on Fig. 8", "about 10 %", tuple(vals), verdict, why)


def _doa(s: Study, axis: str, base: str):
    """Largest offset [rad] up to which every smaller offset converged; None without the sweep."""
    sw = s.sweeps.get("matlab_study", {}).get(f"doa_{axis}")
    if not sw:
        return None
    sc = s.scenarios["matlab_study"]
    spec = next(x for x in sc.sweeps if x.id == f"doa_{axis}")
    k = 0 if axis == "phi" else 1
    pts = sorted((off, r) for b, off, r in sw if b == base)
    if not pts:
        return None
    best, why = 0.0, ""
    for off, r in pts:
        conv = False
        if r is not None and r.ok and len(r.t):
            e = np.abs(r.errors()[:, k])
            conv = bool(e[-1] < max(spec.tolerance, 0.9 * e[0]) and np.max(e) <= 1.5 * e[0] + spec.tolerance)
        if not conv:
            if r is None:
                why = f"{off:g} rad: no result"
            elif not r.ok:
                why = f"{off:g} rad: {r.failure_cause}"
            else:
                e = np.abs(r.errors()[:, k])
                why = (f"{off:g} rad: |e| grew to {np.max(e):.2g} rad" if np.max(e) > 1.5 * e[0] + spec.tolerance
                       else f"{off:g} rad: |e| = {e[-1]:.2g} rad at the end")
            break
        best = off
    return best, pts[-1][0], why


def _doa_text(d) -> str:
    if d is None:
        return "not run"
    best, top, why = d
    return (f">= {top:g} rad (attracted at every offset tried)" if best == top else f"{best:g} rad (next, {why})")


def _c_doa(s: Study) -> ClaimRow:
    cols = (("smc_paper", "lqr_table2_paper", "lqr_computed_paper"),
            ("smc_corrected", "lqr_table2_corrected", "lqr_computed_corrected"),
            ("smc_mujoco", None, "lqr_computed_mujoco"))
    vals = []
    for smc, lt2, lc in cols:
        parts = []
        for nm, b in (("SMC", smc), ("LQR Table 2", lt2), ("LQR computed", lc)):
            if b is None:
                continue
            parts.append(f"{nm}: alpha {_doa_text(_doa(s, 'alpha', b))}, phi {_doa_text(_doa(s, 'phi', b))}")
        vals.append("; ".join(parts))
    sc = s.scenarios.get("matlab_study")
    if sc is None or not sc.sweeps or not s.sweeps.get("matlab_study"):
        return ClaimRow("doa", "LQR's domain of attraction is about 1 rad in alpha and 15 rad in phi; SMC works over "
                        "the whole workspace", "text on Figs. 13-14; conclusions", "1 rad (alpha), 15 rad (phi)",
                        tuple(vals), NOT_CHECKABLE, "the domain-of-attraction sweeps did not run.")
    la, lp = _doa(s, "alpha", "lqr_table2_paper"), _doa(s, "phi", "lqr_table2_paper")
    sa, sp = _doa(s, "alpha", "smc_paper"), _doa(s, "phi", "smc_paper")
    spec = next(x for x in sc.sweeps if x.id == "doa_alpha")
    if None in (la, lp, sa, sp):
        verdict, why = NOT_CHECKABLE, "a sweep of the paper model is missing."
    else:
        lqr_ok = 0.5 <= la[0] <= 1.5 and 7.5 <= lp[0] <= 30
        smc_ok = sa[0] == sa[1] and sp[0] == sp[1]
        verdict = REPRODUCED if lqr_ok and smc_ok else NOT_REPRODUCED
        why = (f"on the paper model, LQR with the Table 2 gains is attracted up to "
               f"{_doa_text(la)} in alpha and {_doa_text(lp)} in phi, SMC up to {_doa_text(sa)} and {_doa_text(sp)} "
               f"(attracted: the {spec.t_end:g} s run finishes, |e| ends below max({spec.tolerance:g} rad, 0.9 |e(0)|) and never "
               "exceeds 1.5 |e(0)|; criterion: LQR within a factor 2 of 1 and 15 rad, SMC attracted at every offset).")
    return ClaimRow("doa", "LQR's domain of attraction is about 1 rad in alpha and 15 rad in phi; SMC works over the "
                    "whole workspace", "text on Figs. 13-14; conclusions", "1 rad (alpha), 15 rad (phi)",
                    tuple(vals), verdict, why)


def _c_wheel_path(s: Study) -> ClaimRow:
    m = "matlab_study"
    sc = s.scenarios.get(m)
    R = None
    if sc is not None:
        from pipesim.study.scenarios import build_params

        R = build_params(sc.runs[0]).pipe_radius
    cols = (("lqr_table2_paper", "lqr_computed_paper", "smc_paper"),
            ("lqr_table2_corrected", "lqr_computed_corrected", "smc_corrected"),
            ("lqr_table2_mujoco", "lqr_computed_mujoco", "smc_mujoco"))
    vals = []
    for ids in cols:
        parts = []
        for rid in ids:
            r = s.get(m, rid)
            tag = {"lqr_table2": "LQR Table 2", "lqr_computed": "LQR computed", "smc": "SMC"}[rid.rsplit("_", 1)[0]]
            parts.append(f"{tag}: {_cell(r, lambda r: float(analysis.wheel_path_error(r, R)[-1]), 'm')} "
                         f"at t = {_horizon(r):.3g} s" if r is not None else f"{tag}: not run")
        vals.append("; ".join(parts))
    return ClaimRow("wheel_path", "LQR's wheel path is about 0.5 m off after 10 s", "text on Fig. 15",
                    "about 0.5 m at t = 10 s", tuple(vals), NOT_CHECKABLE,
                    "Eq. 51's alpha_d = 0.1 t^2 reaches pi/2 at t = 3.96 s, so no run reaches 10 s; the values "
                    "are the wheel's distance from the reference wheel at the end of our horizon.")


def _c_horizon(s: Study) -> ClaimRow:
    from pipesim.references import make_reference

    tc = make_reference("eq50").first_crossing(10.0, margin=math.pi / 2 - 1e-12)
    a61 = float(make_reference("eq61").alpha(4.0))
    v = f"alpha_d = pi/2 at t = {tc:.4g} s" if tc is not None else "n/a"
    return ClaimRow("horizon", "the MATLAB study's errors are discussed 'after 10 sec' (Eq. 51 reference)",
                    "text on Fig. 15; physics notes", "10 s", (v, "same reference", "same reference"),
                    NOT_REPRODUCED if tc is not None and tc < 10 else REPRODUCED,
                    f"the reference Eq. 51 is singular (alpha_d = pi/2) at t = {tc:.3g} s, before 10 s; Eq. 61 of the "
                    f"ADAMS study stays clear (alpha_d(4 s) = {a61:.3g} rad).")


def _c_fluid(s: Study) -> list[ClaimRow]:
    f = "fluid_vs_empty"
    pairs = (("smc_flow_paper", "smc_empty_paper"), ("smc_flow_corrected", "smc_empty_corrected"),
             ("smc_flow_mujoco", "smc_empty_mujoco"))

    def err_cell(a, b):
        ra, rb = s.get(f, a), s.get(f, b)
        return (f"max|e_phi| flow {_cell(ra, lambda r: analysis.error_stats(r)['phi_max'], 'rad')}, "
                f"empty {_cell(rb, lambda r: analysis.error_stats(r)['phi_max'], 'rad')}")

    def tm_mean(r):
        return float(np.nanmean(r.u[:, 0]))

    def tm_cell(a, b):
        ra, rb = s.get(f, a), s.get(f, b)
        if not _ok(ra, rb):
            return f"flow {_cell(ra, tm_mean, 'N m')}, empty {_cell(rb, tm_mean, 'N m')}"
        d = tm_mean(ra) - tm_mean(rb)
        return f"mean T_m flow {tm_mean(ra):.4g}, empty {tm_mean(rb):.4g} N m (+{d:.3g} N m, {100 * d / abs(tm_mean(rb)):.2g} %)"

    errs = tuple(err_cell(a, b) for a, b in pairs)
    tms = tuple(tm_cell(a, b) for a, b in pairs)
    done = [(s.get(f, a), s.get(f, b)) for a, b in pairs if _ok(s.get(f, a), s.get(f, b))]
    if not done:
        v1 = v2 = NOT_CHECKABLE
        w1 = w2 = "no flow/empty pair of runs finished."
    else:
        diffs = [abs(analysis.error_stats(a)["phi_max"] - analysis.error_stats(b)["phi_max"]) for a, b in done]
        v1 = REPRODUCED if max(diffs) < 1e-2 else NOT_REPRODUCED
        w1 = (f"the largest change of max |e_phi| between flow and empty is {max(diffs):.2g} rad over the finished "
              "pairs (criterion: < 1e-2 rad, the paper's accuracy).")
        incs = [tm_mean(a) - tm_mean(b) for a, b in done]
        v2 = REPRODUCED if all(i > 0 for i in incs) else NOT_REPRODUCED
        w2 = (f"mean T_m rises by {', '.join(f'{i:.3g}' for i in incs)} N m with the flow at the paper's rho = 1 kg/m^3 "
              "(air-like; the drag is A C_D rho v^2 = 0.063 N at 3 m/s); see the water runs for a liquid.")
        w = s.get(f, "smc_water_corrected")
        if w is not None and w.ok and s.get(f, "smc_empty_corrected") is not None:
            w2 += f" With water on the corrected model: mean T_m {tm_mean(w):.3g} N m."
    return [
        ClaimRow("fluid_tracking", "in flowing fluid SMC keeps the same tracking as in an empty pipe",
                 "text on Fig. 16a", NOT_RECOVERABLE + " (the curves coincide)", errs, v1, w1),
        ClaimRow("fluid_input", "in flowing fluid SMC needs a larger T_m", "text on Fig. 16b",
                 NOT_RECOVERABLE + " (larger)", tms, v2, w2),
    ]


def _ratio(smc, fl, k):
    a = analysis.error_stats(smc)[f"{k}_rms"]
    b = analysis.error_stats(fl)[f"{k}_rms"]
    return a / b if b > 0 else float("nan")


def _c_adams_ratio(s: Study) -> ClaimRow:
    a = "adams_study"
    cols = (("smc_analytic_paper", "fl_analytic_paper"), ("smc_analytic_corrected", "fl_analytic_corrected"),
            ("smc_corrected", "fl_corrected"))

    def cell(smc_id, fl_id):
        sm, fl = s.get(a, smc_id), s.get(a, fl_id)
        if sm is None or fl is None:
            return "not run"
        if not _ok(sm, fl):
            return f"not comparable: SMC{_status(sm) or ' ok'}, FL{_status(fl) or ' ok'}"
        return f"RMS ratio SMC/FL: phi {_ratio(sm, fl, 'phi'):.3g}, alpha {_ratio(sm, fl, 'alpha'):.3g}"

    vals = [cell(*c) for c in cols]
    sp, fp = s.get(a, "smc_paper"), s.get(a, "fl_paper")
    vals[2] += "; with paper internal models: " + cell("smc_paper", "fl_paper")
    sm, fl = s.get(a, "smc_corrected"), s.get(a, "fl_corrected")
    if not _ok(sm, fl):
        verdict, why = NOT_CHECKABLE, "the MuJoCo SMC or FL run with corrected internal models did not finish."
    else:
        rp = _ratio(sm, fl, "phi")
        verdict = REPRODUCED if 0.05 <= rp <= 0.2 else NOT_REPRODUCED
        why = (f"on MuJoCo with Eq. 60 drag, SMC's RMS phi error is {rp:.2g} of FL's (criterion: 0.05-0.2); "
               f"the paper-model controllers {'also finish' if _ok(sp, fp) else 'do not finish on MuJoCo'}.")
    return ClaimRow("adams_ratio", "on the ADAMS plant with Eq. 60 drag SMC's error is about one tenth of FL's "
                    "(accuracy up to 90 % better)", "text on Figs. 19-20; conclusions", "about 0.1",
                    tuple(vals), verdict, why)


def _c_fl_fails(s: Study) -> ClaimRow:
    a = "adams_study"

    def cell(rid):
        r = s.get(a, rid)
        return _cell(r, lambda r: max(analysis.error_stats(r)["phi_max"], analysis.error_stats(r)["alpha_max"]),
                     "rad max|e|")

    vals = (cell("fl_analytic_paper"), cell("fl_analytic_corrected"),
            cell("fl_corrected") + "; paper internal model: " + cell("fl_paper"))
    fl = s.get(a, "fl_corrected")
    if fl is None:
        return ClaimRow("fl_fails", "FL fails in the presence of the drag, SMC handles it", "control design section",
                        "fails", vals, NOT_CHECKABLE, "the MuJoCo FL run did not run.")
    e = max(analysis.error_stats(fl)["phi_max"], analysis.error_stats(fl)["alpha_max"])
    failed = (not fl.ok) or e > 0.1
    return ClaimRow("fl_fails", "FL fails in the presence of the drag, SMC handles it", "control design section",
                    "fails (no number)", vals, REPRODUCED if failed else NOT_REPRODUCED,
                    f"FL[corrected] on MuJoCo with drag {'stops' if not fl.ok else 'finishes'} with max |e| {e:.2g} rad "
                    "(criterion for 'fails': the run stops or max |e| > 0.1 rad).")


def _replay_dev(r, src, t_to: float | None = None) -> dict[str, float]:
    n = len(r.t) if t_to is None else int(np.searchsorted(r.t, t_to + 1e-12))
    n = min(n, len(src.t))
    out = {}
    for nm, fn in (("phi", lambda x: x.x[:, 0]), ("alpha", lambda x: x.x[:, 2]), ("z", lambda x: x.channels["z"])):
        out[nm] = analysis.relative_rms(np.asarray(fn(r))[:n], np.asarray(fn(src))[:n])
    return out


_REPLAY_WINDOW = 2.0  # s: the window of issue 3's open-loop comparison


def _steered_comparison(s: Study, a: str) -> dict[str, dict | str]:
    """Issue 3's dynamics test on the study's parameters: the same T_m profile on MuJoCo and on each
    analytic model, alpha driven by one steering law on both plants (the steering equation is
    open-loop unstable, so an open-loop replay measures that instability, not the model)."""
    from pipesim.study.scenarios import build_params

    sc = s.scenarios.get(a)
    if sc is None:
        return {}
    return _steered_runs(build_params(sc.run("smc_corrected")), 0.5 if s.quick else _REPLAY_WINDOW)


@functools.lru_cache(maxsize=4)
def _steered_runs(params, t_end: float) -> dict[str, dict | str]:
    """The two comparisons of :func:`_steered_comparison` (deterministic, so cached per parameter set)."""
    from pipesim.errors import PipesimError
    from pipesim.study.validation import dynamics_comparison

    out: dict[str, dict | str] = {}
    for model in ("paper", "corrected"):
        try:
            r = dynamics_comparison(params, "vertical", t_end=t_end, against=model)
            out[model] = {k: r[k] for k in ("phi_rrms", "alpha_rrms", "z_rrms")}
        except PipesimError as exc:  # a run that fails is a result, reported as such
            out[model] = f"stopped: {' '.join(str(exc).split())}"
    out["t_end"] = t_end
    return out


def _c_model_vs_adams(s: Study) -> ClaimRow:
    a = "adams_study"
    src = s.get(a, "smc_corrected")
    steered = _steered_comparison(s, a)

    def steered_cell(model):
        r = steered.get(model)
        if r is None:
            return ""
        if isinstance(r, str):
            return f"; steered comparison {r}"
        return (f"; steered comparison (issue 3's test, {steered['t_end']:g} s): phi {r['phi_rrms']:.2g}, "
                f"alpha {r['alpha_rrms']:.2g}, z {r['z_rrms']:.2g}")

    def cell(rid, model):
        r = s.get(a, rid)
        if r is None or src is None:
            return "not run" + steered_cell(model)
        w = _replay_dev(r, src, _REPLAY_WINDOW)
        return (f"open-loop replay of SMC's MuJoCo inputs, first {_REPLAY_WINDOW:g} s: phi {w['phi']:.2g}, alpha "
                f"{w['alpha']:.2g}, z {w['z']:.2g}" + _status(r) + steered_cell(model))

    vals = (cell("replay_paper", "paper"), cell("replay_corrected", "corrected"), "the plant itself" + _status(src))
    sp, sc_ = steered.get("paper"), steered.get("corrected")
    if not isinstance(sp, dict) or not isinstance(sc_, dict):
        return ClaimRow("model_vs_adams", "the model (Eqs. 14-16) is verified against ADAMS [32]",
                        "text after Fig. 6", NOT_RECOVERABLE, vals, NOT_CHECKABLE,
                        "the steered comparison did not finish on both models.")
    good = sp["phi_rrms"] < 0.03 and sp["z_rrms"] < 0.03
    return ClaimRow("model_vs_adams", "the model (Eqs. 14-16) is verified against ADAMS [32]", "text after Fig. 6",
                    NOT_RECOVERABLE + " (verified, no number)", vals, REPRODUCED if good else NOT_REPRODUCED,
                    f"with the same T_m profile and one steering law on both plants, the paper model's phi and z "
                    f"deviate from MuJoCo by {sp['phi_rrms']:.2g} and {sp['z_rrms']:.2g} (relative RMS over "
                    f"{steered['t_end']:g} s), the corrected model's by {sc_['phi_rrms']:.2g} and "
                    f"{sc_['z_rrms']:.2g} (criterion: 3 %, as in issue 3's test). The open-loop replays diverge "
                    "on both models because the steering equation is open-loop unstable.")


def _c_kinematics(s: Study) -> ClaimRow:
    a = "adams_study"
    r = s.get(a, "smc_corrected")
    sc = s.scenarios.get(a)

    def slip(r):
        from pipesim.study.scenarios import build_params

        R = build_params(sc.run("smc_corrected")).pipe_radius
        zd = np.asarray(r.channels["z_dot"])
        sl = zd - R * np.tan(r.x[:, 2]) * r.x[:, 1]
        return float(np.max(np.abs(sl)) / max(float(np.max(np.abs(zd))), 1e-12))

    vals = ("holds by construction", "holds by construction",
            _cell(r, slip) + " (max |z' - R tan(alpha) phi'| / max |z'|)" if r is not None else "not run")
    if r is None or sc is None or len(r.t) < 2:
        return ClaimRow("kinematics", "z' = R tan(alpha) phi' (Eq. 1)", "Eqs. 1-5", "exact (kinematic)", vals,
                        NOT_CHECKABLE, "the MuJoCo SMC run of the ADAMS study is missing.")
    v = slip(r)
    return ClaimRow("kinematics", "z' = R tan(alpha) phi' (Eq. 1)", "Eqs. 1-5", "exact (kinematic)", vals,
                    REPRODUCED if v < 0.03 else NOT_REPRODUCED,
                    f"on MuJoCo (SMC, ADAMS study) the screw slip peaks at {v:.2g} of the peak axial speed "
                    "(criterion: 3 %); the analytic plants integrate Eq. 1 itself.")


def _c_axial_velocity(s: Study) -> ClaimRow:
    m = "matlab_study"
    runs = [s.get(m, "smc_paper"), s.get(m, "smc_corrected"), s.get(m, "smc_mujoco")]

    def frac(r):
        zd = np.asarray(r.channels["z_dot"])
        return float(np.mean(np.diff(zd) >= -1e-9))

    vals = tuple(_cell(r, frac) + " of samples with z'' >= 0" if r is not None else "not run" for r in runs)
    ok = [r for r in runs if r is not None and r.ok]
    if not ok:
        return ClaimRow("axial_velocity", "the robot's axial velocity increases as alpha increases", "text on Fig. 4",
                        NOT_RECOVERABLE, vals, NOT_CHECKABLE, "no SMC run finished.")
    fr = min(frac(r) for r in ok)
    return ClaimRow("axial_velocity", "the robot's axial velocity increases as alpha increases", "text on Fig. 4",
                    NOT_RECOVERABLE + " (increasing)", vals, REPRODUCED if fr > 0.95 else NOT_REPRODUCED,
                    f"z' rises at {100 * fr:.3g} % of the samples or more in every finished SMC run (criterion: 95 %).")


def _c_linear_rates(s: Study) -> ClaimRow:
    m = "matlab_study"
    runs = [s.get(m, "smc_paper"), s.get(m, "smc_corrected"), s.get(m, "smc_mujoco")]

    def r2(r):
        return min(analysis.linear_fit_r2(r.t, r.x[:, 1]), analysis.linear_fit_r2(r.t, r.x[:, 3]))

    vals = tuple(("R^2 of a line through phi', alpha': " + _cell(r, r2, digits=5)) if r is not None else "not run"
                 for r in runs)
    ok = [r for r in runs if r is not None and r.ok]
    if not ok:
        return ClaimRow("linear_rates", "the velocity states rise linearly", "text on Fig. 5", NOT_RECOVERABLE,
                        vals, NOT_CHECKABLE, "no SMC run finished.")
    v = min(r2(r) for r in ok)
    return ClaimRow("linear_rates", "the velocity states rise linearly", "text on Fig. 5",
                    NOT_RECOVERABLE + " (linear)", vals, REPRODUCED if v > 0.99 else NOT_REPRODUCED,
                    f"the worst R^2 of a straight-line fit over the finished SMC runs is {v:.4f} (criterion: 0.99).")


def _c_inverse_dynamics(s: Study) -> ClaimRow:
    sc = s.scenarios.get("matlab_study")
    if sc is None:
        return ClaimRow("inverse_dynamics", "the inverse-dynamics inputs are smooth", "text on Fig. 6",
                        NOT_RECOVERABLE, ("not run",) * 3, NOT_CHECKABLE, "the MATLAB study was not loaded.")
    from pipesim.references import make_reference
    from pipesim.study.scenarios import build_params

    spec = sc.runs[0]
    p = build_params(spec)
    t = np.linspace(0.0, spec.t_end, 701)
    ref = make_reference(spec.reference)
    out, jumps = [], []
    for name in ("paper", "corrected"):
        u = analysis.inverse_dynamics_inputs(p, name, ref, t, pipe=spec.pipe, gravity=spec.gravity)
        rng = np.ptp(u, axis=0)
        jump = float(np.max(np.abs(np.diff(u, axis=0)) / np.where(rng > 0, rng, 1.0)))
        jumps.append(jump)
        out.append(f"max|T_m| {np.max(np.abs(u[:, 0])):.3g} N m, max|T_s| {np.max(np.abs(u[:, 1])):.3g} N m; "
                   f"largest step between 5 ms samples {100 * jump:.2g} % of the range")
    v = max(jumps)
    return ClaimRow("inverse_dynamics", "the inverse-dynamics inputs along Eqs. 50-51 (no disturbance) are smooth",
                    "text on Fig. 6", NOT_RECOVERABLE + " (smooth)", (out[0], out[1], "not applicable (analytic)"),
                    REPRODUCED if v < 0.02 else NOT_REPRODUCED,
                    f"no step between samples exceeds {100 * v:.2g} % of the input's range (criterion: 2 %); the paper "
                    "model's T_s is dominated by Eq. 15's gravity and phi'^2 terms (errata items 1-2).")


def _c_table2_lqr(s: Study) -> ClaimRow:
    m = "matlab_study"
    runs = [s.get(m, "lqr_table2_paper"), s.get(m, "lqr_table2_corrected"), s.get(m, "lqr_table2_mujoco")]

    def txt(r):
        if r is None:
            return "not run"
        return ("tracks to the end" if r.ok else f"stops at t = {r.failure_time:.3g} s ({r.failure_cause})")

    vals = tuple(txt(r) for r in runs)
    r = runs[0]
    if r is None:
        return ClaimRow("table2_lqr", "the Table 2 LQR gains K1, K2 stabilise the tracking loop", "Table 2; Figs. 7-12",
                        "K1 = [2.2618, 0.0180, -10.6091, 0.0063], K2 = [3.0803, 0.0184, 0.7177, 0.0887]", vals,
                        NOT_CHECKABLE, "the Table 2 LQR run did not run.")
    others = [x for x in runs[1:] if x is not None]
    return ClaimRow("table2_lqr", "the Table 2 LQR gains K1, K2 stabilise the tracking loop", "Table 2; Figs. 7-12",
                    "K1 = [2.2618, 0.0180, -10.6091, 0.0063], K2 = [3.0803, 0.0184, 0.7177, 0.0887]", vals,
                    REPRODUCED if r.ok else NOT_REPRODUCED,
                    f"on the paper model the Table 2 gains {'track' if r.ok else 'fail'}; on the corrected model and "
                    f"MuJoCo they {'track' if all(x.ok for x in others) else 'do not'} (the steering row K2 acts on "
                    "an inertia of Gamma I_wheel = 6e-8 kg m^2).")


def _energy(r) -> float:
    p = np.abs(r.u[:, 0] * r.x[:, 1]) + np.abs(r.u[:, 1] * r.x[:, 3])
    return float(np.trapezoid(p, r.t)) if hasattr(np, "trapezoid") else float(np.trapz(p, r.t))


def _c_energy(s: Study) -> ClaimRow:
    m = "matlab_study"
    cols = (("smc_paper", "lqr_computed_paper"), ("smc_corrected", "lqr_computed_corrected"),
            ("smc_mujoco", "lqr_computed_mujoco"))
    vals = tuple(f"SMC {_cell(s.get(m, a), _energy, 'J')}, LQR computed {_cell(s.get(m, b), _energy, 'J')}"
                 for a, b in cols)
    done = [(s.get(m, a), s.get(m, b)) for a, b in cols if _ok(s.get(m, a), s.get(m, b))]
    if not done:
        return ClaimRow("energy", "SMC's better tracking comes from a higher consumption of energy", "conclusions",
                        NOT_RECOVERABLE, vals, NOT_CHECKABLE, "no SMC/LQR pair finished.")
    more = [_energy(a) > _energy(b) for a, b in done]
    return ClaimRow("energy", "SMC's better tracking comes from a higher consumption of energy", "conclusions",
                    NOT_RECOVERABLE + " (higher)", vals, REPRODUCED if all(more) else NOT_REPRODUCED,
                    "mechanical work int |T_m phi'| + |T_s alpha'| dt of SMC is "
                    f"{'higher' if all(more) else 'not higher in every pair'} than computed LQR's "
                    "(both track the same reference, so the work differs only through the feedback).")


def _c_smc_overdamped(s: Study) -> ClaimRow:
    sw = s.sweeps.get("matlab_study", {}).get("doa_phi")
    cols = (("smc_paper", "lqr_table2_paper"), ("smc_corrected", "lqr_computed_corrected"),
            ("smc_mujoco", "lqr_computed_mujoco"))
    if not sw:
        return ClaimRow("overdamped", "from an initial error SMC converges over-damped, LQR under-damped",
                        "text on Figs. 7-8", NOT_RECOVERABLE, ("not run",) * 3, NOT_CHECKABLE,
                        "the phi sweep did not run.")
    first = {}
    for b, off, r in sw:
        if b not in first or off < first[b][0]:
            first[b] = (off, r)

    def ov(b):
        if b not in first:
            return "not run"
        off, r = first[b]
        return f"overshoot {_f(analysis.overshoot(r, 'phi'), 'rad')} from a {off:g} rad offset" + _status(r)

    vals = tuple(f"SMC {ov(a)}; LQR {ov(c)}" for a, c in cols)
    smc = [first[a][1] for a, _ in cols if a in first and first[a][1].ok]
    lqr = [first[c][1] for _, c in cols if c in first and first[c][1].ok]
    if not smc or not lqr:
        return ClaimRow("overdamped", "from an initial error SMC converges over-damped, LQR under-damped",
                        "text on Figs. 7-8", NOT_RECOVERABLE, vals, NOT_CHECKABLE, "the sweep runs did not finish.")
    smc_od = all(analysis.overshoot(r, "phi") < 1e-3 for r in smc)
    lqr_ud = all(analysis.overshoot(r, "phi") >= 1e-3 for r in lqr)
    return ClaimRow("overdamped", "from an initial error SMC converges over-damped, LQR under-damped",
                    "text on Figs. 7-8", NOT_RECOVERABLE + " (qualitative)", vals,
                    REPRODUCED if smc_od and lqr_ud else NOT_REPRODUCED,
                    f"SMC {'never overshoots' if smc_od else 'overshoots'} and LQR "
                    f"{'overshoots' if lqr_ud else 'does not always overshoot'} (criterion: 1e-3 rad) from the smallest phi offset.")


CLAIMS: tuple[Callable[[Study], ClaimRow | list[ClaimRow]], ...] = (
    _c_smc_accuracy, _c_smc_inputs, _c_lqr_inputs, _c_lqr_alpha_error, _c_table2_lqr, _c_doa, _c_smc_overdamped,
    _c_wheel_path, _c_horizon, _c_fluid, _c_adams_ratio, _c_fl_fails, _c_model_vs_adams, _c_kinematics,
    _c_axial_velocity, _c_linear_rates, _c_inverse_dynamics, _c_energy,
)


def evaluate_claims(study: Study) -> list[ClaimRow]:
    """Every row of the claims table, in order; a claim whose evaluation raises is reported as not checkable."""
    rows: list[ClaimRow] = []
    for fn in CLAIMS:
        try:
            out = fn(study)
        except Exception as exc:  # noqa: BLE001 - a broken claim must not lose the others
            out = ClaimRow(fn.__name__.removeprefix("_c_"), fn.__doc__ or fn.__name__, "", "", ("error",) * 3,
                           NOT_CHECKABLE, f"evaluating the claim raised {type(exc).__name__}: {exc}")
        rows.extend(out if isinstance(out, list) else [out])
    return rows


def open_question_rows(study: Study) -> list[tuple[str, str, str, str]]:
    """FL on MuJoCo: RMS errors with and without drag for each internal model, and the share of the drag.

    Rows ``(internal model, RMS phi with drag, without drag, drag's share)``; the share is
    ``(rms_drag - rms_nodrag) / rms_drag`` (negative if the drag reduces the error).
    """
    a = "adams_study"
    out = []
    for model in ("corrected", "paper"):
        d, n = study.get(a, f"fl_{model}"), study.get(a, f"fl_{model}_nodrag")
        if d is None or n is None:
            out.append((model, "not run", "not run", "n/a"))
            continue
        rd, rn = analysis.error_stats(d)["phi_rms"], analysis.error_stats(n)["phi_rms"]
        share = (rd - rn) / rd if rd > 0 else float("nan")
        out.append((model, _f(rd, "rad") + _status(d), _f(rn, "rad") + _status(n),
                    f"{100 * share:.3g} %" if _ok(d, n) else "n/a (a run stopped)"))
    return out
