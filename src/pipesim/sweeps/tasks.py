"""Units of work of a sweep, the same on every executor: :func:`make_tasks` groups the members,
:func:`run_task` (run inside a worker) returns one record per member.

Analytic-plant members that differ only in their initial state (a domain-of-attraction grid) are
integrated together by :func:`pipesim.simulate.simulate_batch`, ``batch_size`` at a time; every
other member is a task of its own. The grouping depends on the spec alone (members in spec order,
cut into fixed batches), never on the executor or the worker count, so the numbers are the same
however the sweep is run or resumed.

A task may carry the limits a single run of a study gets (``step_budget``, ``wall_limit``,
:func:`pipesim.runs.execute`): a member that exceeds one stops as failed with the same cause
(``step budget``, ``wall-time limit``) and the rows it computed, alone; a member beyond the run-size
limit (:data:`pipesim.runs.execute.MAX_STEPS`) is refused alone (cause ``error: ...``).
"""

from __future__ import annotations

import json
import math
import traceback
from typing import Any, Sequence

import numpy as np

__all__ = ["make_tasks", "run_task", "batchable"]


def batchable(run) -> bool:
    """Whether ``run`` (a RunSpec) can be integrated in a vectorised batch."""
    integ = run.plant_options.get("integrator")
    if integ is None:
        integ = "rk4" if run.model == "corrected" else "LSODA"
    return (run.plant == "analytic" and run.hold == "zoh" and integ == "rk4" and run.controller != "none"
            and not run.inputs_from)


def _group_key(run) -> str:
    d = run.as_dict()
    for k in ("id", "label", "tags", "x0"):
        d.pop(k)
    return json.dumps(d, sort_keys=True, default=str)


def make_tasks(members: Sequence, batch_size: int, tolerances: tuple[float, float],
               series_dir: str | None = None, *, step_budget: int | None = None,
               wall_limit: float | None = None) -> list[dict[str, Any]]:
    """Tasks of ``members`` (spec order). A task: ``{"members": [(index, key, run dict)],
    "batch": bool, "tol": (phi, alpha) [rad], "series_dir": folder or None, "step_budget": int or
    None, "wall_limit": s or None}`` (the limits of each member's run)."""
    limits = {"step_budget": step_budget, "wall_limit": wall_limit}
    groups: dict[str, list] = {}
    singles = []
    for m in members:
        (groups.setdefault(_group_key(m.run), []) if batchable(m.run) else singles).append(m)
    tasks = []
    for ms in groups.values():
        for i in range(0, len(ms), batch_size):
            chunk = ms[i:i + batch_size]
            tasks.append({"members": [(m.index, m.key, m.run.as_dict()) for m in chunk], "batch": len(chunk) > 1,
                          "tol": tolerances, "series_dir": series_dir, **limits})
    tasks += [{"members": [(m.index, m.key, m.run.as_dict())], "batch": False, "tol": tolerances,
               "series_dir": series_dir, **limits} for m in singles]
    tasks.sort(key=lambda t: t["members"][0][0])
    return tasks


def _error_record(index: int, key: str, exc: BaseException) -> dict[str, Any]:
    from pipesim.sweeps.metrics import METRIC_COLUMNS

    row = {k: math.nan for k in METRIC_COLUMNS}
    cause = f"error: {type(exc).__name__}: {exc}".replace("\n", " ")
    row.update(status="failed", outcome="failed", failure_cause=cause, failure_time=math.nan)
    return {"index": index, "key": key, "metrics": row, "traceback": traceback.format_exc(limit=5)}


def _save_series(task, index: int, result) -> None:
    if task["series_dir"]:
        from pathlib import Path

        result.save(Path(task["series_dir"]) / f"m{index:06d}", overwrite=True)


def _run_single(task, index: int, key: str, run_d: dict) -> dict[str, Any]:
    from pipesim.runs import RunSpec, execute
    from pipesim.sweeps.metrics import member_metrics

    try:
        run = RunSpec.from_mapping(run_d)
        result = execute(run, step_budget=task.get("step_budget"), wall_limit=task.get("wall_limit"))
        _save_series(task, index, result)
        return {"index": index, "key": key,
                "metrics": member_metrics(result, run.control_dt, *task["tol"])}
    except KeyboardInterrupt:
        raise
    except Exception as exc:   # noqa: BLE001 - a member's error is its record, the sweep goes on
        return _error_record(index, key, exc)


def _run_batch(task) -> list[dict[str, Any]]:
    from pipesim.runs import RunSpec
    from pipesim.runs.execute import build_run
    from pipesim.simulate import _default_x0, simulate_batch
    from pipesim.sweeps.metrics import member_metrics

    runs = [RunSpec.from_mapping(d) for _, _, d in task["members"]]
    built = build_run(runs[0])
    kw = dict(built.simulate_kwargs)
    x0 = np.array([r.x0 if r.x0 is not None else _default_x0(built.reference, 0.0) for r in runs], dtype=float)
    b = simulate_batch(built.plant, built.controller, built.reference, t_end=kw["t_end"], x0=x0,
                       torque_limits=kw["torque_limits"], alpha_margin=kw["alpha_margin"],
                       step_budget=task.get("step_budget"), wall_limit=task.get("wall_limit"))
    out = []
    for i, (index, key, _) in enumerate(task["members"]):
        res = b.member(i, manifest={"run": runs[i].as_dict(), "run_key": key, "files": runs[i].files(),
                                    "batch": True, "step_budget": task.get("step_budget"),
                                    "wall_limit_s": task.get("wall_limit")})
        _save_series(task, index, res)
        out.append({"index": index, "key": key, "metrics": member_metrics(res, runs[i].control_dt, *task["tol"])})
    return out


def run_task(task: dict[str, Any]) -> list[dict[str, Any]]:
    """Run one task; ``[{"index", "key", "metrics"}, ...]``, one per member. A member that raises
    is recorded as failed (cause ``error: ...``); a batch that cannot be built runs its members
    one by one."""
    if task["batch"]:
        try:
            return _run_batch(task)
        except KeyboardInterrupt:
            raise
        except Exception:   # noqa: BLE001 - fall back to single runs, each records its own error
            pass
    return [_run_single(task, *m) for m in task["members"]]
