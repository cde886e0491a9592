"""``reproduce``: run every shipped scenario, write CSVs, figures, videos and the claims report.

Layout of ``out_dir``::

    report.md, report.html          claims table, open question, figures, run log
    runs.json                       status, horizon and wall time of every run
    <scenario>/<run id>/            results.csv, results.mat, manifest.json (Result.save)
    <scenario>/sweeps/<sweep id>/   each sweep of the scenario (pipesim.sweeps.engine: summary.csv,
                                    manifest.json, members/), e.g. the domains of attraction
    <scenario>/validation/<id>/     the results of the scenario's validation steps (pipesim.study.steps)
    figures/<scenario>_<kind>.png   and .pdf
    videos/<scenario>.mp4           with videos=True (MuJoCo runs only)

Every run stops at the latest on its step budget (:data:`STEP_BUDGET`: right-hand-side
evaluations of the analytic plant, control intervals on MuJoCo), a count that is the same on every
machine, so the verdicts are too. A wall-time limit is only a safety net the caller sets: a run it
stops is listed as such and no claim is judged on it.

A run that fails (the plant stops it, the controller diverges, it exhausts its step budget or hits
the wall-time safety net) keeps the rows it computed, is saved, and is listed as failed in the report; a run that cannot
even be built is listed with its error. Nothing stops the other runs but Ctrl-C: the run it
interrupts is saved marked interrupted, ``runs.json`` lists what ran, and ``KeyboardInterrupt`` is
raised. Every output path is built from slugs and stays under ``out_dir``
(:func:`pipesim.results.child_path`).

A scenario's sweeps (``[[sweeps]]``: a sweep spec of :mod:`pipesim.sweeps`, e.g. the
domains of attraction) run after its runs through :func:`pipesim.sweeps.run_sweep` on the same
``workers`` / ``scheduler``; the claims read their ``summary.csv``.

``resume=True`` keeps every run folder whose manifest says the run finished (status ``ok``, or
failed by the simulation itself: not interrupted, not stopped by the wall-time limit) with the same
resolved description (``run_key``, :meth:`pipesim.runs.RunSpec.key`; a replay also needs its
source kept) under the same step budget (``step_budget`` of its manifest: a run stopped by one
budget is not the run another allows), loads it instead of running it, and runs the rest; a sweep
keeps its finished members (the sweep engine's own resume).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Sequence

from pipesim.study.claims import Study
from pipesim.errors import ConfigError, PipesimError
from pipesim.results import child_path, load_result, run_completed
from pipesim.study.report import RunRecord, write_report
from pipesim.runs import execute
from pipesim.study.scenarios import builtin_scenarios, load_scenario

__all__ = ["reproduce", "STUDY_SCENARIOS"]

#: The scenarios of the paper, in the order they are run.
STUDY_SCENARIOS = ("matlab_study", "adams_study", "fluid_vs_empty", "obstacle_bypass")
#: Work budget of one run (:func:`pipesim.simulate.simulate`'s ``step_budget``), full and ``quick``.
#: Only the paper model under zero-order hold comes near it: LSODA needs about 9e5 right-hand-side
#: evaluations per simulated second there (``lqr_noff_paper``), so 1e7 is about 2.5 s of that run
#: (about 2 minutes on a 2-core machine; every other run needs < 1e5). Sweep runs get half.
STEP_BUDGET = {False: 10_000_000, True: 1_500_000}
#: The share of a run's step budget and wall-time limit each member of a scenario's sweep gets
#: (a sweep has many members; one over it stops as failed, cause ``step budget``, alone).
SWEEP_SHARE = 0.5


def _progress(total: int, enabled: bool):
    from tqdm.auto import tqdm

    return tqdm(total=total, disable=not enabled, unit="run", desc="reproduce", dynamic_ncols=True)


def _record(scen: str, spec, res, wall: float, err: str = "", *, run_id: str = "", short: str = "") -> RunRecord:
    run_id, short = run_id or spec.id, short or spec.short()
    if res is None:
        return RunRecord(scen, run_id, short, "error", None, wall, err)
    status = "ok" if res.ok else f"failed: {res.failure_cause}"
    msg = err or ("" if res.ok else res.failure_message)
    return RunRecord(scen, run_id, short, status, float(res.t[-1]) if len(res.t) else None, wall, msg,
                     res.summary_line())


class _Interrupted(Exception):
    """Ctrl-C ended a run (saved, marked interrupted): the study stops after recording it."""


def _kept(out_dir: Path, key_name: str, key: str, step_budget: int | None):
    """The saved :class:`~pipesim.results.Result` in ``out_dir`` if its run finished with ``key`` under
    ``step_budget`` (a run stopped, or not, by another budget is another result), else None."""
    m = run_completed(out_dir)
    if m is None or m.get(key_name) != key or m.get("step_budget") != step_budget:
        return None
    try:
        return load_result(out_dir)
    except PipesimError:
        return None


def _run_one(scen, spec, results, out_dir: Path, wall_limit: float | None, resume: bool = False,
             rerun: set | None = None, step_budget: int | None = None):
    if resume and not (spec.inputs_from and spec.inputs_from in (rerun or set())):
        res = _kept(out_dir, "run_key", spec.key(), step_budget)
        if res is not None:
            return res, _record(scen, spec, res, res.wall_time, "kept from the previous run (--resume)")
    if rerun is not None:
        rerun.add(spec.id)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        res = execute(spec, results=results, metadata={"scenario": scen}, wall_limit=wall_limit,
                      step_budget=step_budget)
    except PipesimError as exc:
        return None, _record(scen, spec, None, time.perf_counter() - t0, " ".join(str(exc).split()))
    except Exception as exc:  # noqa: BLE001 - one broken run must not stop the study
        return None, _record(scen, spec, None, time.perf_counter() - t0, f"{type(exc).__name__}: {exc}")
    wall = time.perf_counter() - t0
    try:
        res.save(out_dir, overwrite=True)
    except (OSError, PipesimError) as exc:
        return res, _record(scen, spec, res, wall, f"could not save: {exc}")
    rec = _record(scen, spec, res, wall)
    rec.cpu = time.process_time() - c0
    if res.interrupted:
        raise _Interrupted(rec)
    return res, rec


def _run_step(scen, sc, vspec, out_dir: Path, wall_limit: float | None,
              resume: bool = False, step_budget: int | None = None) -> tuple[dict, list[RunRecord]]:
    """Execute validation step ``vspec`` of scenario ``sc``; save each result like a run under ``out_dir``."""
    from pipesim.study.steps import run_step

    if resume:
        key = sc.run(vspec.base).key()
        kept = {rid: _kept(child_path(out_dir, rid, what="validation result id"), "base_run_key", key, step_budget)
                for rid in vspec.result_ids}
        if all(r is not None for r in kept.values()):
            return kept, [_record(scen, vspec, r, r.wall_time, "kept from the previous run (--resume)", run_id=rid,
                                  short=vspec.short(rid)) for rid, r in kept.items()]
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        results = run_step(vspec, sc, wall_limit=wall_limit, step_budget=step_budget)
    except Exception as exc:  # noqa: BLE001 - one broken step must not stop the study
        msg = " ".join(str(exc).split()) if isinstance(exc, PipesimError) else f"{type(exc).__name__}: {exc}"
        wall = time.perf_counter() - t0
        return {}, [_record(scen, vspec, None, wall, msg, run_id=rid, short=vspec.short(rid))
                    for rid in vspec.result_ids]
    records = []
    interrupted = None
    for rid, res in results.items():
        err = ""
        try:
            res.save(child_path(out_dir, rid, what="validation result id"), overwrite=True)
        except (OSError, PipesimError) as exc:
            err = f"could not save: {exc}"
        records.append(_record(scen, vspec, res, res.wall_time, err, run_id=rid, short=vspec.short(rid)))
        if getattr(res, "interrupted", False):
            interrupted = records[-1]
    cpu = time.process_time() - c0
    for r in records:             # the step's CPU time, shared by its results
        r.cpu = cpu / len(records)
    if interrupted is not None:
        raise _Interrupted(records)
    return results, records


def _jobs(loaded, paths, out: Path, wall_limit, resume: bool, step_budget: int) -> list[dict]:
    """Every run, sweep run and validation step of the study, in the order one worker runs them."""
    jobs = []
    for name, sc in loaded.items():
        for spec in sc.runs:
            jobs.append({"kind": "run", "scenario": name, "spec": spec, "out": paths[name, spec.id],
                         "wall_limit": wall_limit, "resume": resume, "step_budget": step_budget})
        for vspec in sc.validation:
            jobs.append({"kind": "step", "scenario": name, "sc": sc, "vspec": vspec, "out": out / name / "validation",
                         "wall_limit": wall_limit, "resume": resume, "step_budget": step_budget})
    return jobs


def _cost(job: dict) -> float:
    """A machine-independent guess of a job's work [simulated s x a plant factor], only for the order
    in which a pool starts the jobs (longest first); results never depend on it. The factors are
    CPU times measured per simulated second (runs.json's ``cpu``): the paper model's LQR under
    continuous feedback is the slowest by far (LSODA; without feedforward it spends the whole step
    budget: 152 s of CPU against 44 s and 22 s with it), its other runs next, then MuJoCo."""
    spec = job["sc"].run(job["vspec"].base) if job["kind"] == "step" else job["spec"]
    t = job["vspec"].t_end if job["kind"] == "step" else spec.t_end
    if spec.plant == "mujoco":
        f = 0.3
    elif spec.model == "paper" or spec.controller_model == "paper":
        f = 30.0 if spec.controller == "lqr" else 1.0
        if spec.controller == "lqr" and spec.controller_options.get("feedforward") == "none":
            f *= 3.0
    else:
        f = 0.1
    return f * t * (3.0 if job["kind"] == "step" else 1.0)


def _job(job: dict, sources: dict | None = None, rerun: set | None = None) -> tuple:
    """Run one job (in any process): ``(result or results, [records])``."""
    if job["kind"] == "step":
        res, recs = _run_step(job["scenario"], job["sc"], job["vspec"], job["out"], job["wall_limit"],
                              job["resume"], step_budget=job["step_budget"])
        return res, recs
    rerun = set() if rerun is None else set(rerun)
    res, rec = _run_one(job["scenario"], job["spec"], sources or {}, job["out"], job["wall_limit"], job["resume"],
                        rerun, step_budget=job["step_budget"])
    return res, [rec], job["spec"].id in rerun


def _job_task(args) -> tuple:
    return _job(*args)


def _run_jobs(jobs: list[dict], done: dict, bar, workers: int, scheduler: str | None) -> None:
    """Run ``jobs`` into ``done[index] = (result, records)``: one by one in this process, or on the
    sweep executor in waves (a replay waits for its source, which it receives with its job)."""
    rerun: dict[str, set] = {}
    by_id = {(j["scenario"], j["spec"].id): i for i, j in enumerate(jobs) if j["kind"] == "run"}

    def ready(i):
        j = jobs[i]
        src = j["spec"].inputs_from if j["kind"] != "step" else ""
        return not src or by_id.get((j["scenario"], src)) in done or (j["scenario"], src) not in by_id

    def args(i):
        j = jobs[i]
        src = j["spec"].inputs_from if j["kind"] != "step" else ""
        sources = {}
        if src and (j["scenario"], src) in by_id:
            r = done[by_id[j["scenario"], src]][0]
            if r is not None:
                sources[src] = r
        return (j, sources, rerun.get(j["scenario"], set()))

    def record(i, out):
        j = jobs[i]
        if j["kind"] == "step":
            done[i] = out
        else:
            res, recs, was_rerun = out
            done[i] = (res, recs)
            if was_rerun:
                rerun.setdefault(j["scenario"], set()).add(j["spec"].id)
        bar.update(1)

    pending = list(range(len(jobs)))
    if workers <= 1 and scheduler is None:
        for i in pending:
            j = jobs[i]
            bar.set_postfix_str(f"{j['scenario']}/{j['spec'].id if j['kind'] != 'step' else j['vspec'].id}")
            record(i, _job(*args(i)))
        return
    from pipesim.sweeps.executors import open_executor

    with open_executor(workers, scheduler) as ex:
        while pending:
            wave = [i for i in pending if ready(i)]
            if not wave:
                raise ConfigError("runs replay each other's inputs in a cycle: "
                                  + ", ".join(jobs[i]["spec"].id for i in pending))
            wave.sort(key=lambda i: -_cost(jobs[i]))      # longest first: no long job starts last
            argl = [args(i) for i in wave]
            index = {id(a): i for i, a in zip(wave, argl)}
            for a, out in ex.map_unordered(_job_task, argl):
                record(index[id(a)], out)
            pending = [i for i in pending if i not in done]


def _run_sweep(scen: str, sid: str, spec, out_dir: Path, workers: int, scheduler: str | None, resume: bool,
               progress: bool, step_budget: int | None = None, wall_limit: float | None = None):
    """Run one sweep of a scenario into ``out_dir`` (its finished members kept with ``resume``), each
    member under ``step_budget`` and ``wall_limit`` (:data:`SWEEP_SHARE` of a run's);
    ``(RunRecord, Sweep or None)``."""
    import shutil

    from pipesim.study.claims import Sweep
    from pipesim.sweeps import read_summary, run_sweep

    if out_dir.exists() and not resume:
        shutil.rmtree(out_dir)        # --force: the sweep again from nothing
    t0 = time.perf_counter()
    try:
        res = run_sweep(spec, out_dir, workers=workers, scheduler=scheduler, resume=True, progress=progress,
                        step_budget=step_budget, wall_limit=wall_limit)
    except PipesimError as exc:
        return RunRecord(scen, f"sweep:{sid}", spec.title, "error", None, time.perf_counter() - t0,
                         " ".join(str(exc).split())), None
    counts = ", ".join(f"{k} {v}" for k, v in res.counts.items() if v)
    status = "interrupted" if res.interrupted else "ok" if res.complete else "failed: incomplete"
    rec = RunRecord(scen, f"sweep:{sid}", f"{spec.name}, {res.total} members", status, None,
                    time.perf_counter() - t0, f"{res.done}/{res.total} members finished ({counts})")
    rows = read_summary(out_dir / "summary.csv")
    return rec, (Sweep(spec, rows, complete=res.complete) if rows else None)


def reproduce(out_dir: str | Path, quick: bool = False, videos: bool = False, progress: bool = True, *,
              scenarios: Sequence[str] = STUDY_SCENARIOS, force: bool = False, wall_limit: float | None = None,
              video_options: dict | None = None, resume: bool = False, step_budget: int | None = None,
              workers: int | None = None, scheduler: str | None = None) -> dict:
    """Run ``scenarios`` (default: the paper's three), write everything into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output folder; an existing non-empty folder is refused unless ``force`` (write into it,
        replacing run folders) or ``resume``.
    quick : bool
        Use each scenario's ``[quick]`` form (short horizons; for CI).
    videos : bool
        Render one MP4 per scenario of its ``outputs.video_run`` (MuJoCo runs) into ``videos/``.
    progress : bool
        Show a tqdm progress bar over the runs.
    wall_limit : float, optional
        Wall-time safety net of one run [s] (default none; sweep runs half of it): a run it stops
        is listed as stopped and judged by no claim.
    step_budget : int, optional
        Work budget of one run (default :data:`STEP_BUDGET`; sweep runs half of it).
    video_options : dict, optional
        Keyword options of :func:`pipesim.study.video.render_run` (fps, width, height, camera,
        t_end); a study whose ``video_run`` is a validation step's result is filmed from its saved
        folder over its recorded horizon (``t_end`` does not apply to it).
    resume : bool
        Keep the finished runs of a previous call into ``out_dir`` (module docstring), run the rest.
    workers, scheduler : int or None, str or None
        ``workers``: default the cores this process may use
        (:func:`pipesim.sweeps.executors.default_workers`); 1 runs the runs in this process.
        ``workers`` > 1 or a ``scheduler`` (``"local"``, ``"tcp://HOST:PORT"``): the runs, sweep
        runs and validation steps go through the executor of :mod:`pipesim.sweeps.executors`,
        replays (``inputs_from``) after their sources; results and report are the same as with
        one worker (each run is computed alone, whichever process runs it).

    Returns
    -------
    dict with ``report_md``, ``report_html``, ``claims`` (rows), ``records``, ``figures``,
    ``videos``, ``wall_time`` [s].
    """
    if workers is None:
        from pipesim.sweeps.executors import default_workers

        workers = default_workers()
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"output folder {str(out)!r} exists and is not a folder")
    if out.exists() and any(out.iterdir()) and not (force or resume):
        raise ConfigError(f"output folder {str(out)!r} exists and is not empty; use --resume to keep its finished "
                          "runs, or --force to run everything again into it")
    if videos:
        from pipesim.study.video import check_packages

        check_packages()          # before the runs, not after them
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"output folder {str(out)!r} cannot be created: {exc.strerror or exc}") from None
    known = builtin_scenarios()
    for s in scenarios:
        if s not in known and not Path(s).exists():    # a folder or unreadable file: load_scenario says so
            raise ConfigError(f"scenario must be one of {', '.join(known)} or a TOML file, got {s!r} (no such file)")
    if step_budget is None:
        step_budget = STEP_BUDGET[bool(quick)]
    wall0 = time.perf_counter()
    loaded = {}
    for s in scenarios:
        sc = load_scenario(s, quick=quick)
        if sc.name in loaded:
            raise ConfigError(f"scenarios {loaded[sc.name].source} and {sc.source} have the same name {sc.name!r}; "
                              "their outputs would be merged: rename one")
        loaded[sc.name] = sc
    # every output folder from slugs, under out (a symbolic link inside out cannot lead elsewhere)
    paths: dict[tuple, Path] = {}
    for name, sc in loaded.items():
        child_path(out, name, what="scenario name")
        for spec in sc.runs:
            paths[name, spec.id] = child_path(out, name, spec.id, what="run id")
        for sw in sc.sweeps:
            paths[name, "sweeps", sw.id] = child_path(out, name, "sweeps", sw.id, what="sweep id")
        for vspec in sc.validation:
            child_path(out, name, "validation", vspec.id, what="validation step id")
    # every sweep spec validated, with all its members, before anything runs
    sweep_specs = {(name, sw.id): sw.load() for name, sc in loaded.items() for sw in sc.sweeps}
    total = sum(len(sc.runs) + len(sc.validation) for sc in loaded.values())
    jobs = _jobs(loaded, paths, out, wall_limit, resume, step_budget)
    bar = _progress(total, progress)
    done: dict[int, tuple] = {}
    try:
        _run_jobs(jobs, done, bar, workers, scheduler)
    except (_Interrupted, KeyboardInterrupt) as exc:
        records = [r for i in sorted(done) for r in done[i][1]]
        if isinstance(exc, _Interrupted):
            got = exc.args[0]
            records.extend(got if isinstance(got, list) else [got])
        (out / "runs.json").write_text(json.dumps([r.__dict__ for r in records], indent=2), encoding="utf-8")
        raise KeyboardInterrupt from None
    finally:
        bar.close()
    results: dict[str, dict] = {name: {} for name in loaded}
    records: list[RunRecord] = []
    for i, job in enumerate(jobs):        # in the order of the scenarios, as one worker runs them
        res, recs = done[i]
        records.extend(recs)
        if job["kind"] == "run":
            if res is not None:
                results[job["scenario"]][job["spec"].id] = res
        else:
            results[job["scenario"]].update(res)
    sweeps: dict[str, dict] = {name: {} for name in loaded}
    for (name, sid), spec in sweep_specs.items():
        rec, grid = _run_sweep(name, sid, spec, paths[name, "sweeps", sid], workers, scheduler, resume, progress,
                               step_budget=max(1, int(step_budget * SWEEP_SHARE)),
                               wall_limit=None if wall_limit is None else wall_limit * SWEEP_SHARE)
        records.append(rec)
        if grid is not None:
            sweeps[name][sid] = grid
        if rec.status == "interrupted":
            (out / "runs.json").write_text(json.dumps([r.__dict__ for r in records], indent=2), encoding="utf-8")
            raise KeyboardInterrupt

    figures: dict[str, dict] = {}
    from pipesim.study.figure_registry import figure_function

    for name, sc in loaded.items():
        figures[name] = {}
        # a figure reads the scenario's runs by id and its sweeps as "sweep:ID"
        available = {**results[name], **{f"sweep:{sid}": g for sid, g in sweeps[name].items()}}
        for kind in sc.figures:
            try:
                figures[name][kind] = figure_function(kind)(sc, available, out / "figures")
            except Exception as exc:  # noqa: BLE001 - a figure that cannot be drawn is reported, not fatal
                figures[name][kind] = None
                records.append(RunRecord(name, f"figure:{kind}", "figure", "error", None, 0.0,
                                         f"{type(exc).__name__}: {exc}"))

    vids: dict[str, str] = {}
    if videos:
        from pipesim.study.video import render_run, render_saved

        for name, sc in loaded.items():
            vspec = sc.validation_of(sc.video_run)
            # a validation step's result is filmed from its saved folder (its plant: manifest 'plant_run')
            spec = sc.run(vspec.base if vspec is not None else sc.video_run)
            if spec.plant != "mujoco":
                vids[name] = f"skipped: run {spec.id!r} is not on the MuJoCo plant"
                continue
            path = out / "videos" / f"{name}.mp4"
            try:
                if vspec is None:
                    render_run(spec, path, progress=progress, **(video_options or {}))
                else:
                    opts = {k: v for k, v in (video_options or {}).items() if k != "t_end"}
                    render_saved(out / name / "validation" / sc.video_run, path, progress=progress, **opts)
                vids[name] = str(path)
            except PipesimError as exc:
                vids[name] = f"failed: {' '.join(str(exc).split())}"
            records.append(RunRecord(name, f"video:{sc.video_run}", "video",
                                     "ok" if vids[name] == str(path) else "error",
                                     None, 0.0, "" if vids[name] == str(path) else vids[name], str(path)))

    study = Study(results=results, scenarios=loaded, sweeps=sweeps, quick=quick)
    wall = time.perf_counter() - wall0
    md, html_path, rows = write_report(out, study, figures, records, wall_time=wall)
    (out / "runs.json").write_text(json.dumps([r.__dict__ for r in records], indent=2), encoding="utf-8")
    return {"report_md": md, "report_html": html_path, "claims": rows, "records": records, "figures": figures,
            "videos": vids, "wall_time": wall}
