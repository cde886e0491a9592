"""``pipesim sweep SPEC --out DIR``: a sweep of runs (see :mod:`pipesim.sweeps`), and ``pipesim
sweeps``, the list of shipped specs.

Exit status: 0 every member finished (members whose run failed are results, counted in the
summary); 2 a refused spec or option, one line, before anything runs; 130 interrupted (the
finished members are kept and summarised; ``--resume`` finishes the rest).
"""

from __future__ import annotations

import sys

from pipesim.cli.args import integer

__all__ = ["register"]

EXIT_INTERRUPTED = 130


def register(sub) -> None:
    """Add ``sweep`` and ``sweeps`` to an argparse subparsers object (``func`` set)."""
    p = sub.add_parser("sweep", help="run a spec's grid / random samples of runs; summary.csv in --out")
    a = p.add_argument
    a("spec", metavar="SPEC", help="a shipped spec (pipesim sweeps lists them) or a TOML file")
    a("--out", required=True, help="output folder (summary.csv, spec.toml, manifest.json, members/)")
    a("--workers", default=None, help="worker processes (default: the cores)")
    a("--scheduler", default=None,
      help="'local': a Dask LocalCluster of --workers processes; tcp://HOST:PORT: that Dask scheduler "
           "(default: a local process pool)")
    a("--resume", action="store_true", help="finish the sweep in --out, keeping its finished members")
    a("--keep-series", action="store_true", help="also save every member's run folder under DIR/series/")
    a("--quick", action="store_true", help="the spec's quick form (short horizon, coarse grid)")
    a("--progress", action=__import__("argparse").BooleanOptionalAction, default=None,
      help="progress bar (default: on a terminal)")
    a("--step-budget", default=None, metavar="N",
      help="work budget of each member's run: right-hand-side evaluations of the analytic plant, control "
           "intervals on MuJoCo (default none); a member beyond it fails alone, cause 'step budget', at the "
           "instant its run alone would stop; the same on every machine")
    a("--wall-limit", default=None, metavar="SECONDS",
      help="safety net: stop each member's run after this much wall time (default none); such a member is "
           "listed as stopped and run again by --resume")
    p.set_defaults(func=_cmd_sweep)
    q = sub.add_parser("sweeps", help="list the shipped sweep specs")
    q.set_defaults(func=_cmd_sweeps)


def _cmd_sweeps(args) -> int:
    from pipesim.study.scenarios import scenario_run_keys
    from pipesim.sweeps import builtin_sweeps, load_sweep

    for name in builtin_sweeps():
        full = load_sweep(name, scenario_run=scenario_run_keys)
        quick = load_sweep(name, quick=True, scenario_run=scenario_run_keys)
        print(f"{name:20s} {len(full.members):6d} runs ({len(quick.members)} quick)  {full.title}")
    return 0


def _cmd_sweep(args) -> int:
    from pipesim.study.scenarios import scenario_run_keys
    from pipesim.sweeps import load_sweep, run_sweep
    from pipesim.sweeps.executors import check_scheduler

    from pipesim.cli.study import _count, _seconds

    workers = None if args.workers is None else integer(args.workers, "--workers")
    budget = None if args.step_budget is None else _count(args.step_budget, "--step-budget")
    wall_limit = None if args.wall_limit is None else _seconds(args.wall_limit, "--wall-limit")
    check_scheduler(args.scheduler)
    spec = load_sweep(args.spec, quick=args.quick, scenario_run=scenario_run_keys)
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    res = run_sweep(spec, args.out, workers=workers, scheduler=args.scheduler, resume=args.resume,
                    keep_series=args.keep_series, progress=progress, step_budget=budget, wall_limit=wall_limit)
    outcomes = ", ".join(f"{k} {v}" for k, v in res.counts.items() if v)
    state = "complete" if res.complete else ("INTERRUPTED" if res.interrupted else "incomplete")
    print(f"{spec.name}: {res.done}/{res.total} runs finished ({res.computed} now, {res.failed} failed; {outcomes}); "
          f"{state}, {res.wall_time:.3g} s -> {res.out / 'summary.csv'}")
    if args.keep_series:        # members finished by an earlier session without --keep-series have none
        bare = sum(1 for m in spec.members if not (res.out / "series" / f"m{m.index:06d}").is_dir()
                   and (res.out / "members" / f"{m.key}.json").is_file())
        if bare:
            print(f"note: {bare} finished member(s) have no run folder in {res.out / 'series'} (run before without "
                  f"--keep-series; --resume keeps them as they are)")
    if res.complete:
        from pipesim.sweeps.doa import draw_doa, is_doa

        if is_doa(spec):
            print(f"domains of attraction -> {draw_doa(spec, res.out / 'summary.csv', res.out)}")
    if res.interrupted:
        print("pipesim: interrupted; the finished runs are kept, --resume finishes the rest", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0
