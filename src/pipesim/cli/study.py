"""Study commands of the ``pipesim`` CLI: ``scenarios``, ``reproduce``, ``video``.

:func:`register` adds the three subcommands to an ``argparse`` subparsers object (each sets
``func`` on the namespace: ``args.func(args) -> exit status``); :mod:`pipesim.cli.main` wires them
into ``pipesim``, and ``python -m pipesim.cli.study`` runs them alone (:func:`main`).

Exit status: 0 ok (``reproduce``: runs that stop midway, e.g. a diverging controller, are results
of the study, kept and reported, not errors); 1 ``reproduce``: a run could not run at all (it is
listed in the report), ``video``: the filmed run stopped midway; 2 bad input (one line, no
traceback); 3 no OpenGL backend (``video``, or ``reproduce --videos`` when every video failed);
130 interrupted (Ctrl-C; ``reproduce`` keeps the runs finished so far, ``--resume`` continues;
``video`` leaves no partial MP4).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Sequence

from pipesim.cli.args import Parser, checked, finite_positive, integer
from pipesim.errors import ConfigError, PipesimError

__all__ = ["register", "main", "build_parser"]


def _positive_int(text: str, name: str) -> int:
    return checked(text, name, int, "a positive even integer")


def _whole(text: str) -> int:
    """``"2000"``, ``"2e3"``, ``"2000.0"``: 2000 (a number that is whole)."""
    v = float(text)
    if not v.is_integer():
        raise ValueError(f"not a whole number: {text!r}")
    return int(v)


def _count(text: str, name: str) -> int:
    return checked(text, name, _whole, "an integer >= 2", lambda v: v >= 2)


def _seconds(text: str, name: str) -> float:
    return checked(text, name, float, "a number of seconds > 0", finite_positive)


def _fps(text: str) -> float:
    return checked(text, "--fps", float, "a number in (0, 240]", lambda v: math.isfinite(v) and 0 < v <= 240)


# ---- commands --------------------------------------------------------------------------------

def _cmd_scenarios(args) -> int:
    from pipesim.study.scenarios import builtin_scenarios, load_scenario

    for name in builtin_scenarios():
        sc = load_scenario(name)
        nsw = sum(len(sw.load().members) for sw in sc.sweeps)
        extra = f" + {nsw} sweep runs" if nsw else ""
        print(f"{name:16s} {len(sc.runs):3d} runs{extra}  {sc.title}")
        if args.verbose:
            for k, r in enumerate(sc.runs):
                print(f"    [{k:2d}] {r.id:26s} {r.short()}, {r.params}, {r.reference}, drag {r.drag}, "
                      f"t_end {r.t_end:g} s")
    return 0


def _cmd_reproduce(args) -> int:
    from pipesim.study.reproduce import STUDY_SCENARIOS, reproduce
    from pipesim.sweeps.executors import check_scheduler

    scen = tuple(args.scenario) if args.scenario else STUDY_SCENARIOS
    for flag in ("--fps", "--width", "--height"):
        if getattr(args, flag[2:]) is not None and not args.videos:
            raise ConfigError(f"{flag} applies only with --videos")
    vopts = {"fps": _fps(args.fps or "30"), "width": _positive_int(args.width or "640", "--width"),
             "height": _positive_int(args.height or "480", "--height")}
    if args.videos:                  # checked now, not after the study's runs
        from pipesim.study.video import check_video_size

        check_video_size(vopts["fps"], vopts["width"], vopts["height"])
    budget = None if args.step_budget is None else _count(args.step_budget, "--step-budget")
    wall_limit = None if args.wall_limit is None else _seconds(args.wall_limit, "--wall-limit")
    if args.force and args.resume:
        raise ConfigError("--force runs everything again, --resume keeps finished runs: give one of them")
    try:
        out = reproduce(args.out, quick=args.quick, videos=args.videos, progress=not args.no_progress,
                        scenarios=scen, force=args.force, video_options=vopts, resume=args.resume,
                        step_budget=budget, wall_limit=wall_limit, workers=None if args.workers is None else integer(args.workers, "--workers"),
                        scheduler=check_scheduler(args.scheduler))
    except KeyboardInterrupt:
        print(f"pipesim reproduce: interrupted; the runs finished so far are saved in {args.out} (runs.json lists "
              f"them); 'pipesim reproduce --resume --out {args.out}' with the same options runs the rest",
              file=sys.stderr)
        return 130
    failed = [r for r in out["records"] if r.status != "ok"]
    counts: dict[str, int] = {}
    for row in out["claims"]:
        counts[row.verdict] = counts.get(row.verdict, 0) + 1
    print(f"pipesim reproduce: {len(out['records'])} runs in {out['wall_time']:.1f} s, {len(failed)} not ok; "
          f"claims{' (smoke check of --quick: not the study verdicts)' if args.quick else ''}: "
          f"{', '.join(f'{k} {v}' for k, v in sorted(counts.items())) or 'none'}; report: {out['report_md']}")
    if args.videos:
        for name, v in out["videos"].items():
            print(f"  video {name}: {v}")
        if out["videos"] and all(str(v).startswith("failed") for v in out["videos"].values()):
            return 3
    # runs that stop midway are results of the study (kept and reported); a run that could not run is not
    return 1 if any(r.status == "error" for r in failed) else 0


def _cmd_video(args) -> int:
    from pathlib import Path

    from pipesim.study.video import NoGLBackend, render_saved, render_scenario

    if (args.run_dir is None) == (args.scenario is None):
        raise ConfigError("pipesim video needs a saved run folder (pipesim video RUN_DIR) or --scenario NAME|FILE, "
                          "not both" if args.run_dir else "pipesim video needs a saved run folder (pipesim video "
                          "RUN_DIR) or --scenario NAME|FILE")
    if args.out is None:
        if args.run_dir is None:
            raise ConfigError("--out FILE.mp4 is required with --scenario")
        args.out = str(Path(args.run_dir) / "video.mp4")
    out = Path(args.out)
    if out.suffix.lower() != ".mp4":
        raise ConfigError(f"--out must name an .mp4 file, got {args.out!r}")
    if out.is_dir() and not out.is_symlink():
        raise ConfigError(f"--out {args.out!r} is a folder; expected an .mp4 file")
    if out.exists() and not args.force:
        raise ConfigError(f"output file {args.out!r} exists; use --force to overwrite it")
    if not out.parent.is_dir():       # found now, not after the frames are rendered
        why = "is a file, not a folder" if out.parent.exists() else "does not exist"
        raise ConfigError(f"--out {args.out!r}: {str(out.parent)!r} {why}")
    run = None
    if args.run is not None:
        try:
            run = int(args.run)
        except ValueError:
            run = args.run  # a run id
    t_end = None
    if args.t_end is not None:
        t_end = checked(args.t_end, "--t-end", float, "a number > 0", finite_positive)
    if args.run_dir is not None:
        for flag, v in (("--run", args.run), ("--t-end", args.t_end), ("--quick", args.quick or None)):
            if v is not None:
                raise ConfigError(f"{flag} applies with --scenario only; a saved run is filmed as it ran")
        try:
            info, how = render_saved(args.run_dir, out, fps=_fps(args.fps), width=_positive_int(args.width, "--width"),
                                     height=_positive_int(args.height, "--height"), camera=args.camera,
                                     progress=not args.no_progress)
        except NoGLBackend as exc:
            print(f"pipesim: error: {' '.join(str(exc).split())}", file=sys.stderr)
            return 3
        print(f"pipesim video: {info.frames} frames at {info.fps:g} fps, {info.width}x{info.height} -> {out}; {how}")
        return 0
    try:
        info = render_scenario(args.scenario, out, run=run, quick=args.quick, fps=_fps(args.fps),
                               width=_positive_int(args.width, "--width"), height=_positive_int(args.height, "--height"),
                               camera=args.camera, progress=not args.no_progress, t_end=t_end)
    except NoGLBackend as exc:
        print(f"pipesim: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 3
    res = info.result
    print(f"pipesim video: {info.frames} frames at {info.fps:g} fps, {info.width}x{info.height} -> {out}; "
          f"{res.summary_line()}")
    return 0 if res.ok else 1


def register(subparsers) -> None:
    """Add ``scenarios``, ``reproduce`` and ``video`` to an argparse subparsers object (``args.func`` set)."""
    p = subparsers.add_parser("scenarios", help="list the shipped scenarios")
    p.add_argument("-v", "--verbose", action="store_true", help="list every run of each scenario")
    p.set_defaults(func=_cmd_scenarios)

    p = subparsers.add_parser("reproduce", help="run every scenario; write CSVs, figures, report.md/.html")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quick", action="store_true", help="short horizons (the CI form of each scenario)")
    p.add_argument("--videos", action="store_true", help="also render one MP4 per scenario (MuJoCo runs, EGL)")
    p.add_argument("--force", action="store_true", help="write into an existing non-empty folder, running every run again")
    p.add_argument("--resume", action="store_true",
                   help="keep the runs of an earlier reproduce into --out that finished with the same description; "
                        "run the rest")
    p.add_argument("--scenario", action="append", default=None,
                   help="only this scenario (NAME or FILE; repeatable; default the paper's three)")
    p.add_argument("--fps", default=None, help="with --videos: frames per second of simulated time (default 30)")
    p.add_argument("--width", default=None, help="with --videos: video width [px] (default 640)")
    p.add_argument("--height", default=None, help="with --videos: video height [px] (default 480)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--step-budget", default=None, metavar="N",
                   help="work budget of one run: right-hand-side evaluations of the analytic plant, control intervals "
                        "on MuJoCo (default 10000000, quick 1500000; sweep runs half); the same on every machine")
    p.add_argument("--wall-limit", default=None, metavar="SECONDS",
                   help="safety net: stop a run after this much wall time (default none); a run it stops is listed "
                        "as stopped and no claim is judged on it")
    p.add_argument("--workers", default=None,
                   help="worker processes for the runs and sweeps (default: the cores this process may use; 1 runs "
                        "the runs in this process; the same results with any number)")
    p.add_argument("--scheduler", default=None,
                   help="'local' (a Dask LocalCluster of --workers processes) or tcp://HOST:PORT (a Dask scheduler)")
    p.set_defaults(func=_cmd_reproduce)

    p = subparsers.add_parser("video", help="render a saved MuJoCo run, or one run of a scenario, to an MP4 (offscreen)")
    p.add_argument("run_dir", nargs="?", default=None, metavar="RUN_DIR",
                   help="a saved run folder (pipesim run --out): its recorded inputs replayed on MuJoCo rebuilt from "
                        "its manifest")
    p.add_argument("--scenario", default=None, help="scenario NAME or FILE (instead of RUN_DIR): the run is simulated")
    p.add_argument("--out", default=None, help="output FILE.mp4 (default RUN_DIR/video.mp4; required with --scenario)")
    p.add_argument("--run", default=None, help="run index or id, or a validation step's result id such as "
                   "bypass_planned_smc (default the scenario's video run)")
    p.add_argument("--fps", default="30", help="frames per second of simulated time (default 30)")
    p.add_argument("--width", default="640", help="frame width [px], even (default 640)")
    p.add_argument("--height", default="480", help="frame height [px], even (default 480)")
    p.add_argument("--camera", default="cutaway", help="cutaway | stator_tracking | overview (default cutaway)")
    p.add_argument("--t-end", default=None, help="horizon [s] (default the run's)")
    p.add_argument("--quick", action="store_true", help="use the scenario's quick form")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_video)


def build_parser() -> argparse.ArgumentParser:
    """Parser with only the study commands (for ``python -m pipesim.cli.study``)."""
    parser = Parser(prog="pipesim", description="Study commands of pipesim: scenarios, reproduce, video.")
    sub = parser.add_subparsers(dest="command", parser_class=Parser)
    register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m pipesim.cli.study``; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if getattr(args, "func", None) is None:
            parser.print_help()
            return 2
        return int(args.func(args))
    except PipesimError as exc:
        print(f"pipesim: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pipesim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
