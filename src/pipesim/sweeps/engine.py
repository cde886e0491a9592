"""Running a sweep into a folder that survives interruptions: :func:`run_sweep`.

The folder ``DIR``::

    spec.toml        the spec as given
    sweep.json       what the folder holds: name, quick flag, the spec's digest, member count
    members/KEY.json one small file per finished member (KEY: the hash of its resolved RunSpec),
                     written to a temporary name and renamed, so each is whole or absent
    summary.csv      one row per finished member in member order, assembled from members/
    manifest.json    timings, executor, counts by outcome, versions, whether the sweep is complete
    series/mNNNNNN/  each member's run folder, with keep_series only

A kill at any moment leaves only whole member files; ``resume`` reads them, runs the members that
have none (or whose file was computed under another ``step_budget``, or was stopped by the
wall-time limit, which depends on the machine) and rewrites the summary. ``summary.csv`` holds no wall-clock column: two sweeps of one
spec give byte-identical tables whatever the executor, the worker count or the interruptions.
"""

from __future__ import annotations

import csv
import io
import json
import math
import numbers
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pipesim.errors import ConfigError
from pipesim.results.store import write_file_atomic
from pipesim.simulate import WALL_LIMIT_CAUSE
from pipesim.sweeps.executors import open_executor
from pipesim.sweeps.metrics import METRIC_COLUMNS, OUTCOMES
from pipesim.sweeps.spec import SweepSpec
from pipesim.sweeps.tasks import make_tasks, run_task

__all__ = ["run_sweep", "SweepOutcome", "read_summary", "summary_columns"]


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did: members in the spec, finished (now and before), failed, interrupted."""

    out: Path
    total: int
    done: int
    computed: int
    failed: int
    interrupted: bool
    wall_time: float
    counts: dict[str, int]

    @property
    def complete(self) -> bool:
        return self.done == self.total


def _identity(spec: SweepSpec) -> dict[str, Any]:
    return {"name": spec.name, "quick": spec.quick, "spec_digest": spec.digest(), "members": len(spec.members)}


def _prepare(spec: SweepSpec, out: Path, resume: bool) -> None:
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {str(out)!r} exists and is not a directory")
    for sub in ("members", "series"):       # the member records and run folders are never written through a link
        if (out / sub).is_symlink():
            raise ConfigError(f"--out {str(out)!r}: {sub}/ is a symbolic link; a sweep writes its {sub} only into "
                              f"a folder of its own")
    ident_file = out / "sweep.json"
    if out.is_dir() and any(out.iterdir()):
        if not resume:
            raise ConfigError(f"--out {str(out)!r} exists and is not empty; --resume finishes the sweep in it")
        try:
            ident = json.loads(ident_file.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            raise ConfigError(f"--resume: {str(out)!r} holds no sweep (no readable sweep.json)") from None
        mine = _identity(spec)
        if ident != mine:
            diff = ", ".join(k for k in mine if ident.get(k) != mine[k])
            raise ConfigError(f"--resume: {str(out)!r} holds another sweep ({diff} differ: "
                              f"{ident.get('name')!r}, quick={ident.get('quick')}); give the same spec and --quick")
    try:
        (out / "members").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {str(out)!r} cannot be created: {exc.strerror or exc}") from None
    if not ident_file.exists():
        write_file_atomic(out / "spec.toml", spec.text)
        write_file_atomic(ident_file, json.dumps(_identity(spec), indent=2) + "\n")


def _finished(out: Path, spec: SweepSpec, step_budget: int | None = None) -> dict[str, dict[str, Any]]:
    """``{key: record}`` of the member files present that count as finished under ``step_budget``: not
    interrupted, not stopped by the wall-time limit, computed under the same budget (a member stopped,
    or not, by one budget is not the member of another)."""
    keys = {m.key for m in spec.members}
    done = {}
    for p in (out / "members").glob("*.json"):
        if p.stem not in keys:
            continue
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue     # cannot happen with the rename, but a damaged file is simply recomputed
        if not isinstance(rec, dict) or not isinstance(rec.get("metrics"), dict) or p.is_symlink():
            continue     # not a member record this engine wrote (edited, planted): recomputed too
        mt = rec["metrics"]
        if (mt.get("status") in ("ok", "failed") and mt.get("failure_cause") != WALL_LIMIT_CAUSE
                and rec.get("step_budget") == step_budget):
            done[p.stem] = rec
    return done


def _jsonable_metrics(m: dict[str, Any]) -> dict[str, Any]:
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in m.items()}


def _cell(v: Any) -> str:
    if v is None:
        return "nan"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v, sort_keys=True)
    return str(v)


def summary_columns(spec: SweepSpec) -> list[str]:
    """Columns of ``summary.csv``: ``member``, the axes, the metrics, ``run_key``."""
    return ["member", *(a.column for a in spec.axes), *METRIC_COLUMNS, "run_key"]


def _write_summary(out: Path, spec: SweepSpec, done: dict[str, dict[str, Any]]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(summary_columns(spec))
    for m in spec.members:
        rec = done.get(m.key)
        if rec is None:
            continue
        mt = rec["metrics"]
        w.writerow([m.index, *(_cell(m.inputs[a.key]) for a in spec.axes), *(_cell(mt.get(k)) for k in METRIC_COLUMNS),
                    m.key])
    write_file_atomic(out / "summary.csv", buf.getvalue())


def read_summary(path: str | os.PathLike) -> list[dict[str, str]]:
    """Rows of a ``summary.csv`` as dicts of strings."""
    if not isinstance(path, (str, os.PathLike)) or str(path) == "":
        raise ConfigError(f"read_summary(path=...) must be the path of a summary.csv, got {path!r} "
                          f"({type(path).__name__})")
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def run_sweep(spec: SweepSpec, out: str | os.PathLike, *, workers: int | None = None, scheduler: str | None = None,
              resume: bool = False, keep_series: bool = False, progress: bool = False,
              step_budget: int | None = None, wall_limit: float | None = None) -> SweepOutcome:
    """Run the members of ``spec`` that ``out`` does not hold yet; write the summary and manifest.

    ``workers``: processes (default the cores); ``scheduler``: ``None`` (local process pool),
    ``"local"`` (Dask LocalCluster) or ``"tcp://HOST:PORT"``; ``resume``: continue the sweep in
    ``out`` (refused if ``out`` holds another spec); ``progress``: a tqdm bar on stderr. Ctrl-C
    stops the workers, keeps every finished member, writes the summary of those and returns
    with ``interrupted`` set. ``step_budget`` and ``wall_limit`` [s]: the limits of each member's run
    (:func:`pipesim.runs.execute`; default none): a member beyond one stops as failed with cause
    ``step budget`` or ``wall-time limit`` and the others go on, as does a member beyond the
    run-size limit (:data:`pipesim.runs.execute.MAX_STEPS`, cause ``error: ...``).
    """
    from pipesim.checks import check_bool

    if not isinstance(spec, SweepSpec):
        raise ConfigError(f"run_sweep(spec=...) must be a SweepSpec (load_sweep({spec!r}) reads one), got "
                          f"{spec!r} ({type(spec).__name__})")
    if not isinstance(out, (str, os.PathLike)) or str(out) == "":
        raise ConfigError(f"run_sweep(out=...) must be the path of a folder, got {out!r} ({type(out).__name__})")
    for nm, v in (("resume", resume), ("keep_series", keep_series), ("progress", progress)):
        check_bool(v, f"run_sweep({nm}=...)")
    out = Path(out)
    if step_budget is not None and (isinstance(step_budget, bool) or not isinstance(step_budget, numbers.Integral)
                                    or step_budget < 1):
        raise ConfigError(f"run_sweep(step_budget=...) must be an integer >= 1 or None, got {step_budget!r}")
    if wall_limit is not None and (isinstance(wall_limit, bool) or not isinstance(wall_limit, (int, float))
                                   or not (math.isfinite(wall_limit) and wall_limit >= 0)):
        raise ConfigError(f"run_sweep(wall_limit=...) must be a finite number of seconds >= 0 or None, "
                          f"got {wall_limit!r}")
    _prepare(spec, out, resume)
    done = _finished(out, spec, step_budget)
    series = str(out / "series") if keep_series else None
    tol = (spec.phi_tolerance, spec.alpha_tolerance)
    # the tasks of the whole spec (fixed batches), minus those whose members are all finished
    tasks = [t for t in make_tasks(spec.members, spec.batch_size, tol, series, step_budget=step_budget,
                                   wall_limit=wall_limit)
             if any(k not in done for _, k, _ in t["members"])]
    total_keys = {m.key for m in spec.members}
    n_before = len(done)
    failed = sum(1 for r in done.values() if r["metrics"]["status"] != "ok")
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(spec.members), initial=sum(1 for m in spec.members if m.key in done), unit="run",
                   desc=spec.name, dynamic_ncols=True, smoothing=0.1)
        bar.set_postfix(failed=failed, refresh=False)
    by_key = {}
    for m in spec.members:
        by_key.setdefault(m.key, []).append(m)
    wall0 = time.perf_counter()
    interrupted = False
    kind, nworkers = "none", 0
    try:
        if tasks:
            with open_executor(workers, scheduler) as ex:
                kind, nworkers = ex.kind, ex.workers
                for _task, records in ex.map_unordered(run_task, tasks):
                    for rec in records:
                        key = rec["key"]
                        if key in done or rec["metrics"]["status"] not in ("ok", "failed"):
                            continue
                        rec = {**rec, "inputs": by_key[key][0].inputs, "step_budget": step_budget,
                               "metrics": _jsonable_metrics(rec["metrics"])}
                        write_file_atomic(out / "members" / f"{key}.json", json.dumps(rec, sort_keys=True) + "\n",
                                          durable=False)
                        done[key] = rec
                        failed += rec["metrics"]["status"] != "ok"
                        if bar is not None:   # postfix first, unrefreshed: one line per member in a log file
                            bar.set_postfix(failed=failed, refresh=False)
                            bar.update(len(by_key[key]))
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - wall0
    done = {k: v for k, v in done.items() if k in total_keys}
    _write_summary(out, spec, done)
    n_done = sum(1 for m in spec.members if m.key in done)
    counts = {o: 0 for o in OUTCOMES}
    for m in spec.members:
        if m.key in done:
            counts[done[m.key]["metrics"]["outcome"]] = counts.get(done[m.key]["metrics"]["outcome"], 0) + 1
    computed = len(done) - n_before
    from pipesim.results.provenance import git_revision, package_versions

    manifest = {
        "sweep": spec.name, "title": spec.title, "source": spec.source, "quick": spec.quick, "seed": spec.seed,
        "members": len(spec.members), "finished": n_done, "complete": n_done == len(spec.members),
        "interrupted": interrupted, "computed_this_session": computed, "finished_before": n_before,
        "outcomes": {k: v for k, v in counts.items() if v},
        "executor": kind, "workers": nworkers, "batch_size": spec.batch_size,
        "step_budget": step_budget, "wall_limit_s": wall_limit,
        "wall_time_s": wall, "runs_per_second": (computed / wall) if wall > 0 and computed else None,
        "base_run": spec.base.as_dict(), "axes": [{"key": a.key, **({"values": list(a.values)} if not a.random
                                                                  else {"dist": a.dist, **dict(a.args)})}
                                                 for a in spec.axes],
        "versions": package_versions(), "git_revision": git_revision(),
    }
    write_file_atomic(out / "manifest.json", json.dumps(manifest, indent=2, default=str) + "\n")
    return SweepOutcome(out=out, total=len(spec.members), done=n_done, computed=computed,
                        failed=sum(1 for m in spec.members if m.key in done and done[m.key]["metrics"]["status"] != "ok"),
                        interrupted=interrupted, wall_time=wall, counts=counts)
