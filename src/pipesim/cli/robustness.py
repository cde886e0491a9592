"""``pipesim robustness DIR [DIR ...]``: figures and tables of finished sweeps, from their summaries
only (no simulation).

* A Monte Carlo sweep (random axes, e.g. ``montecarlo_adams``): success rates per controller with
  95 % intervals, error and input distributions, rank sensitivity of each output to each input
  (:mod:`pipesim.sweeps.robustness`), written to ``--out`` (default ``DIR/robustness``).
* One-at-a-time sweeps ``sensitivity_NAME`` (one chosen value varied): for each claim that reads
  them, its verdict at every value and where it flips, one figure per claim, and the controllers'
  RMS phi error against each value (:mod:`pipesim.study.sensitivity`), written to ``--out``
  (default: the folder holding the first such sweep).

A ``DIR`` is a sweep folder (with ``summary.csv``) or a summary CSV file; a folder that holds the
``sensitivity_NAME`` sweeps as subfolders or CSVs is read whole. Exit status: 0 ok; 2 a folder
without a readable summary, one line.
"""

from __future__ import annotations

import os
from pathlib import Path

from pipesim.errors import ConfigError

__all__ = ["register"]


def register(sub) -> None:
    """Add ``robustness`` to an argparse subparsers object (``func`` set)."""
    p = sub.add_parser("robustness", help="figures and tables of finished Monte Carlo / one-at-a-time sweeps "
                                          "(success rates, sensitivity, where the verdicts flip)")
    p.add_argument("dirs", nargs="+", metavar="DIR", help="sweep folders or summary CSVs")
    p.add_argument("--out", default=None, help="output folder (default: DIR/robustness for a Monte Carlo sweep, "
                                               "the sweeps' folder for one-at-a-time sweeps)")
    p.add_argument("--force", action="store_true", help="replace the figures and tables of an earlier pipesim "
                                                        "robustness in the output folder")
    p.set_defaults(func=_cmd)


def _spec(path: Path) -> dict:
    """The sweep's spec.toml beside its summary ({} if none)."""
    spec = path / "spec.toml" if path.is_dir() else path.parent / "spec.toml"
    if spec.is_file():
        import tomllib

        try:
            return tomllib.loads(spec.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, OSError):
            pass
    return {}


def _title(path: Path) -> str:
    return str(_spec(path).get("name", path.stem if path.is_file() else path.name))


def _random(path: Path, table) -> bool:
    """A Monte Carlo sweep: its spec has random axes (without a spec: the summary looks like one)."""
    from pipesim.sweeps.robustness import is_montecarlo

    spec = _spec(path)
    if spec:
        return any(isinstance(a, dict) and "dist" in a for a in spec.get("axes", []))
    return is_montecarlo(table)


def _sensitivity_name(path: Path) -> str | None:
    from pipesim.study.sensitivity import SENSITIVITY_SWEEPS

    name = _title(path)
    return name if name in SENSITIVITY_SWEEPS else None


def _refuse_unfinished(path: Path) -> None:
    """A sweep folder whose manifest says it is not complete (interrupted, killed) holds the summary
    of its finished members only: refused, so no statistic is drawn from part of a sample."""
    import json

    man = (path if path.is_dir() else path.parent) / "manifest.json"
    if not man.is_file():
        return
    try:
        m = json.loads(man.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return
    if isinstance(m, dict) and "members" in m and m.get("complete") is False:
        how = "interrupted" if m.get("interrupted") else "not finished"
        raise ConfigError(f"DIR {str(path)!r} holds an unfinished sweep ({m.get('finished', '?')} of {m['members']} "
                          f"members, {how}); finish it first: pipesim sweep {m.get('source') or m.get('sweep', 'SPEC')} --out "
                          f"{str(path if path.is_dir() else path.parent)} --resume")


def _cmd(args) -> int:
    from pipesim.study.sensitivity import (SENSITIVITY_SWEEPS, draw_claim_sensitivity, draw_lqr_vs_smc, dependence,
                                           dependence_text)
    from pipesim.sweeps.robustness import draw_montecarlo, is_one_at_a_time, read_table, success_stats

    oat: dict[str, object] = {}
    oat_home: Path | None = None
    montecarlo = []              # (name, table, output folder): drawn once every DIR has been read
    for d in args.dirs:
        path = Path(d)
        if path.is_dir() and not (path / "summary.csv").is_file():
            subs = [path / n for n in SENSITIVITY_SWEEPS if (path / n / "summary.csv").is_file()
                    or (path / f"{n}.csv").is_file()]
            if not subs:
                raise ConfigError(f"DIR must be a sweep folder (with summary.csv), a summary CSV or a folder of "
                                  f"sensitivity_NAME sweeps, got {d!r}")
            for s in subs:
                src = s if s.is_dir() else path / f"{s.name}.csv"
                _refuse_unfinished(src)
                oat[s.name.removeprefix("sensitivity_")] = read_table(src)
            oat_home = oat_home or path
            continue
        _refuse_unfinished(path)
        t = read_table(path)
        name = _title(path)
        if _random(path, t):
            out = Path(args.out) if args.out else (path if path.is_dir() else path.parent) / "robustness"
            montecarlo.append((d, name, t, out))
        elif is_one_at_a_time(t) and _sensitivity_name(path):
            oat[_sensitivity_name(path).removeprefix("sensitivity_")] = t
            oat_home = oat_home or (path.parent if path.is_dir() else path.parent)
        else:
            raise ConfigError(f"DIR {d!r} holds neither a Monte Carlo sweep (random axes) nor one of the "
                              f"one-at-a-time sweeps {', '.join(SENSITIVITY_SWEEPS)}")
    # one output folder per Monte Carlo sweep (and the one-at-a-time figures'): two would write the
    # same files, the second replacing the first's (or refused after the first was written)
    outs = [(d, out) for d, _, _, out in montecarlo] + ([("the one-at-a-time sweeps", Path(args.out) if args.out
                                                           else oat_home)] if oat else [])
    seen: dict[str, str] = {}
    for d, out in outs:
        key = os.path.realpath(out)
        if key in seen:
            raise ConfigError(f"DIR {d!r} and {seen[key]!r} would write their figures into the same folder "
                              f"{str(out)!r}; give them one pipesim robustness each"
                              + (" (without --out: each Monte Carlo sweep's own DIR/robustness)" if args.out else ""))
        seen[key] = d
    for d, name, t, out in montecarlo:
        paths = _drawn(out, args.force, lambda tmp: draw_montecarlo(t, tmp, title=name))
        for s in success_stats(t):
            print(f"{name} {s['variant']}: {s['successes']}/{s['n']} succeed ({100 * s['rate']:.1f} %, 95 % Wilson "
                  f"[{100 * s['wilson_lo']:.1f}, {100 * s['wilson_hi']:.1f}] %); median RMS phi error "
                  f"{s['phi_err_rms_q50']:.3g} rad")
        print(f"figures -> {', '.join(str(p) for k, p in paths.items())}")
    if oat:
        from pipesim.study.claims import CLAIMS

        out = Path(args.out) if args.out else oat_home
        claims = [c for c in CLAIMS if c.sensitivity is not None]

        def draw(tmp):
            paths = {c.key: draw_claim_sensitivity(c.key, c.claim, c.sensitivity, tmp, oat) for c in claims}
            paths["controllers"] = draw_lqr_vs_smc(tmp, oat)
            return paths

        paths = _drawn(out, args.force, draw)
        for c in claims:
            print(f"{c.key}: {dependence_text(dependence(c.sensitivity, oat))}\n  -> {paths[c.key]}")
        print(f"controllers -> {paths['controllers']}")
    return 0


def _drawn(out: Path, force: bool, draw) -> dict:
    """``draw(folder)`` into a folder beside ``out``, then its files moved into ``out``: refused
    (one line) where ``out`` already holds one of them without ``force``, is a link or a file; no
    file is written through a link or left half-written. Returns draw's paths, moved into ``out``."""
    import os
    import shutil

    from pipesim.results.store import check_output_files, publish_files, staging_folder

    check_output_files(out, (), force=force)
    tmp = staging_folder(out)
    try:
        paths = draw(tmp)
        check_output_files(out, sorted(os.listdir(tmp)), force=force)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    publish_files(tmp, out, force=force)
    return {k: out / Path(p).name for k, p in paths.items()}
