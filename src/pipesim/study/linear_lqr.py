"""The LQR designed on the MuJoCo plant's linearisation against the one designed on the analytic
model, closed loop on the MuJoCo plant under the ADAMS study's conditions.

:func:`closed_loop` runs each gain as ``controller = "lqr"`` (inverse-dynamics feedforward of
the corrected model, the gain as a 2x4 matrix) on the run ``smc_corrected`` of the
``adams_study`` scenario with only the controller changed: MuJoCo plant, Eq. 61 reference over
4 s, vertical pipe, Eq. 60 drag at 4 m/s (not compensated), zero-order hold at 1 ms, the
reference's initial state. It returns each run's summary (RMS and max errors of ``phi`` and
``alpha`` [rad], peak ``|T_m|``, ``|T_s|`` [N m]) and status.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from pipesim.runs import RunSpec, execute
from pipesim.study.scenarios import load_scenario

__all__ = ["closed_loop", "adams_lqr_spec"]


def adams_lqr_spec(name: str, K: np.ndarray, *, params: str = "table3", overrides: Mapping[str, Any] | None = None,
                   t_end: float | None = None) -> RunSpec:
    """The ADAMS study's MuJoCo run with the LQR of gain ``K`` (2, 4) as its controller."""
    base = load_scenario("adams_study").run("smc_corrected")
    keys: dict[str, Any] = dict(id=f"lqr_{name}", label=f"LQR ({name} design), MuJoCo, drag", controller="lqr",
                                controller_model="corrected",
                                controller_options={"gains": np.asarray(K, dtype=float).tolist()}, params=params,
                                set=dict(overrides or {}))
    if t_end is not None:
        keys["t_end"] = float(t_end)
    return base.replace(**keys)


def closed_loop(gains: Mapping[str, np.ndarray], *, params: str = "table3",
                overrides: Mapping[str, Any] | None = None, t_end: float | None = None) -> dict[str, dict]:
    """``{name: {"summary": Result.summary(), "status": ..., "seconds": wall time}}`` of each
    gain's closed loop on MuJoCo (module docstring)."""
    import time

    out = {}
    for name, K in gains.items():
        spec = adams_lqr_spec(name, K, params=params, overrides=overrides, t_end=t_end)
        t0 = time.perf_counter()
        res = execute(spec)
        out[name] = {"summary": res.summary(), "status": res.status, "ok": res.ok,
                     "seconds": time.perf_counter() - t0, "t_end": spec.t_end,
                     "message": res.failure_message}
    return out
