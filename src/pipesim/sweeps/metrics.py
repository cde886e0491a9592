"""What a sweep keeps of each member's run: one row of numbers (:func:`member_metrics`) and its
outcome class (:func:`outcome`).

Columns (SI units, radians): ``status``, ``failure_time`` [s], ``failure_cause``, ``t_reached``
[s], ``phi_err_rms``, ``phi_err_max``, ``alpha_err_rms``, ``alpha_err_max``, ``phi_err_final``,
``alpha_err_final`` [rad] (over the rows the run computed), ``phi_overshoot``, ``alpha_overshoot``
[rad] (the largest error of the sign opposite to the first non-negligible one: 0 if the error
never changes sign, see :func:`overshoot_of`), ``T_m_max``, ``T_s_max`` [N m]
(peak ``|T|``), ``work`` [J] (the motors' ``sum |T_m phi_dot| + |T_s alpha_dot|`` times the
control interval, with the input held over each interval: braking costs too), and on plants that
record wheel contacts (MuJoCo) ``normal_force_min`` [N] and ``slip_max`` [m/s] over the six
wheels (NaN elsewhere). No wall-clock number: two sweeps of one spec give the same table.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["METRIC_COLUMNS", "member_metrics", "outcome", "overshoot_of", "OUTCOMES"]

METRIC_COLUMNS = ("status", "outcome", "failure_time", "failure_cause", "t_reached", "phi_err_rms", "phi_err_max",
                  "alpha_err_rms", "alpha_err_max", "phi_err_final", "alpha_err_final", "phi_overshoot", "alpha_overshoot",
                  "T_m_max", "T_s_max", "work", "normal_force_min", "slip_max")
#: Outcome classes of a member (domain-of-attraction maps colour by them).
OUTCOMES = ("attracted", "not attracted", "diverged", "lost wall", "slip", "singular limit", "failed", "interrupted")

_CAUSES = {"non-finite state (divergence)": "diverged", "diverged": "diverged",
           "non-finite controller output": "diverged", "lost_wall": "lost wall", "slip": "slip",
           "alpha reached the singular limit": "singular limit"}


def outcome(status: str, cause: str, phi_err_final: float, alpha_err_final: float, tol_phi: float,
            tol_alpha: float) -> str:
    """``attracted`` (reached the horizon within the tolerances [rad]), ``not attracted``
    (reached it outside them), or the failure's class (``diverged``, ``lost wall``, ``slip``,
    ``singular limit``, other causes ``failed``), or ``interrupted``."""
    if status == "interrupted":
        return "interrupted"
    if status != "ok":
        return _CAUSES.get(cause, "failed")
    ok = abs(phi_err_final) <= tol_phi and abs(alpha_err_final) <= tol_alpha
    return "attracted" if ok else "not attracted"


def overshoot_of(e: np.ndarray) -> float:
    """Largest excursion of an error series ``e`` [rad] beyond zero in the direction opposite to
    its first non-negligible value (above 1e-3 of its peak): 0 if it never changes sign, NaN if
    no value is finite."""
    e = e[np.isfinite(e)]
    if not e.size:
        return math.nan
    tol = 1e-3 * max(float(np.max(np.abs(e))), 1e-300)
    nz = np.nonzero(np.abs(e) > tol)[0]
    if not nz.size:
        return 0.0
    return float(max(0.0, np.max(-math.copysign(1.0, e[nz[0]]) * e)))


def _stats(v: np.ndarray) -> tuple[float, float, float]:
    fin = v[np.isfinite(v)]
    if not len(fin):
        return math.nan, math.nan, math.nan
    return float(np.sqrt(np.mean(fin ** 2))), float(np.max(np.abs(fin))), float(fin[-1])


def member_metrics(result, control_dt: float, tol_phi: float, tol_alpha: float) -> dict[str, Any]:
    """One summary row (:data:`METRIC_COLUMNS`) of a :class:`~pipesim.results.Result`."""
    e = result.errors() if len(result.t) else np.zeros((0, 2))
    prms, pmax, pfin = _stats(e[:, 0])
    arms, amax, afin = _stats(e[:, 1])
    u, x = result.u, result.x
    with np.errstate(invalid="ignore"):
        power = np.abs(u[:, 0] * x[:, 1]) + np.abs(u[:, 1] * x[:, 3])
    # the last row's input is not applied over an interval of the run
    work = float(np.sum(power[:-1][np.isfinite(power[:-1])]) * control_dt) if len(power) > 1 else 0.0
    ch = result.channels
    fn = [np.asarray(ch[k]) for k in ch if k.startswith("normal_force_")]
    sl = [np.asarray(ch[k]) for k in ch if k.startswith("slip_speed_")]
    cause = result.failure_cause if result.status != "ok" else ""
    row = {
        "status": result.status, "failure_time": math.nan if result.failure_time is None else float(result.failure_time),
        "failure_cause": cause, "t_reached": float(result.t[-1]) if len(result.t) else math.nan,
        "phi_err_rms": prms, "phi_err_max": pmax, "alpha_err_rms": arms, "alpha_err_max": amax,
        "phi_err_final": pfin, "alpha_err_final": afin,
        "phi_overshoot": overshoot_of(e[:, 0]), "alpha_overshoot": overshoot_of(e[:, 1]),
        "T_m_max": float(np.nanmax(np.abs(u[:, 0]))) if np.isfinite(u[:, 0]).any() else math.nan,
        "T_s_max": float(np.nanmax(np.abs(u[:, 1]))) if np.isfinite(u[:, 1]).any() else math.nan,
        "work": work,
        "normal_force_min": float(min(np.nanmin(f) for f in fn)) if fn and len(result.t) else math.nan,
        "slip_max": float(max(np.nanmax(np.abs(s)) for s in sl)) if sl and len(result.t) else math.nan,
    }
    row["outcome"] = outcome(result.status, cause, pfin, afin, tol_phi, tol_alpha)
    return {k: row[k] for k in METRIC_COLUMNS}
