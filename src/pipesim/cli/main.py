"""Command line: ``pipesim run`` (one closed-loop run, results saved to a folder), and the study
commands of :mod:`pipesim.cli.study` (``scenarios``, ``reproduce``, ``video``).

``pipesim run`` builds one :class:`~pipesim.runs.RunSpec` and calls :func:`pipesim.runs.execute`.
Every run flag defaults to "not typed": the description starts from the defaults of
:class:`RunSpec` (or from a scenario's run with ``--scenario``) and every flag the user typed
replaces its key, even when the typed value equals the default. Choices, defaults and help come
from the registries (:mod:`pipesim.registry`); a flag that does not apply to the chosen run
(``--switching`` with FL, ``--flow-speed`` without drag) is refused.

Exit status: 0 ok; 1 the run failed midway (partial results saved, the manifest says why);
2 a user error (bad option, parameter, reference or file, an output folder that cannot be
written), reported in one line without a traceback, before the run starts; 4 the results could
not be saved (another run saved into the same folder meanwhile, disk full; nothing half-written is
left); 130 interrupted (Ctrl-C / SIGINT: the rows computed so far are saved, marked interrupted).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any, Sequence

from pipesim.cli.args import Parser, floats, integer, key_values, number, once, params_help
from pipesim.errors import ConfigError, OutputError, PipesimError

#: Exit status of a run whose results could not be saved, and of an interrupted one (128 + SIGINT).
EXIT_NOT_SAVED = 4
EXIT_INTERRUPTED = 130

__all__ = ["main", "build_parser", "spec_from_args"]








def _run_flags():
    """``(flag, run key, parse(text) -> value, help)`` of the flags that set a RunSpec key directly."""
    from pipesim.controllers import CONTROLLERS
    from pipesim.dynamics import MODELS
    from pipesim.loads import DISTURBANCES, DRAGS
    from pipesim.plants import PLANTS
    from pipesim.references import REFERENCES
    from pipesim.runs import RUN_DEFAULTS as D

    same = lambda text: text  # noqa: E731 - checked by RunSpec against the registries
    return [
        ("--params", "params", same, params_help(D["params"])),
        ("--plant", "plant", same, f"{PLANTS.choices_help()} (default {D['plant']})"),
        ("--model", "model", same, f"equations of the analytic plant: {MODELS.choices_help()} (default {D['model']})"),
        ("--controller", "controller", same, f"{CONTROLLERS.choices_help()} | FILE.py:Class | module:Class (your "
                                             f"own controller class) (default {D['controller']})"),
        ("--controller-model", "controller_model", same,
         f"controller's internal model: {MODELS.choices_help()} (default {D['controller_model']})"),
        ("--reference", "reference", same,
         f"{REFERENCES.choices_help()} | FILE.csv with t,phi,alpha | none (default {D['reference']}; none with "
         "--controller none)"),
        ("--inputs", "inputs", same, "CSV t,T_m,T_s replayed by --controller none"),
        ("--drag", "drag", same, f"{DRAGS.choices_help()} (default {D['drag']})"),
        ("--flow-speed", "flow_speed", lambda t: floats(t, 1, "--flow-speed")[0],
         "downward fluid speed V [m/s] of the drag (default: the parameter set's)"),
        ("--disturbance", "disturbance", same,
         f"{DISTURBANCES.choices_help()} (sin: Eq. 59, d(t) = sin t on phi'') (default {D['disturbance']})"),
        ("--pipe", "pipe", same, "vertical | horizontal | RAD (inclination) | FILE.toml with a [pipe] table "
                                 "(default vertical)"),
        ("--x0", "x0", lambda t: floats(t, 4, "--x0"),
         "PHI,PHIDOT,ALPHA,ALPHADOT initial state (default: reference at t=0, zeros in open loop)"),
        ("--t-end", "t_end", lambda t: number(t, positive=True, name="--t-end"), f"horizon [s] (default {D['t_end']})"),
        ("--control-dt", "control_dt", lambda t: number(t, positive=True, name="--control-dt"),
         f"control interval [s] (default {D['control_dt']})"),
        ("--hold", "hold", same, "zoh: controller at the control rate, output held (default); continuous: "
                                 "controller evaluated at every integrator stage (analytic plant; the paper's "
                                 "continuous-time loop)"),
        ("--torque-limit", "torque_limits", lambda t: floats(t, 2, "--torque-limit"),
         "TM,TS actuator limits |T_m|, |T_s| [N m]; saturation is recorded"),
        ("--alpha-margin", "alpha_margin", lambda t: number(t, positive=True, name="--alpha-margin"),
         f"refuse references reaching |alpha| >= this [rad] (default {D['alpha_margin']})"),
    ]


def _option_flags():
    """``{flag: (registry, run key of its options table or None, [(entry, option), ...])}``."""
    from pipesim.controllers import CONTROLLERS
    from pipesim.plants import PLANTS

    out = {}
    for reg, key in ((CONTROLLERS, "controller_options"), (PLANTS, "plant_options")):
        for flag, pairs in reg.flagged_options().items():
            out[flag] = (reg, key, pairs)
    return out


def _dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def _registry_epilog() -> str:
    """The names of every registry with their one line of help, for ``pipesim run --help``."""
    from pipesim.runs.spec import registries

    lines = []
    seen = set()
    for reg in registries().values():
        if reg.kind in seen:
            continue
        seen.add(reg.kind)
        lines.append(f"{reg.kind}s:")
        lines += [f"  {e.name:10s} {e.help}" for e in reg]
    return "\n".join(lines)


def add_spec_arguments(a) -> None:
    """The flags that describe a run (``a``: a parser's ``add_argument``), shared by ``run`` and ``view``."""
    for flag, _key, _parse, help_ in _run_flags():
        a(flag, dest=_dest(flag), default=None, help=help_)
        if flag == "--params":
            a("--set", dest="overrides", action="append", default=None, metavar="KEY=VALUE",
              help="override one parameter (repeatable), e.g. --set normal_force=20")
    a("--compensate", action=argparse.BooleanOptionalAction, default=None,
      help="let the controller compensate the drag and disturbance with its model (default off)")
    a("--gravity", action=argparse.BooleanOptionalAction, default=None, help="gravity on or off (default on)")
    for flag, (reg, _key, pairs) in _option_flags().items():
        o = pairs[0][1]
        names = ", ".join(e.name for e, _ in pairs)
        default = "" if o.default is None else f"; default {o.default}"
        a(flag, dest=_dest(flag), default=None,
          help=f"{reg.kind} {names}: {o.help}: {o.expected()}{default}")
    for kind in _GENERIC_OPTION_KINDS:
        a(f"--{kind}-option", dest=f"{kind}_option", action="append", default=None, metavar="KEY=VALUE",
          help=f"any option of the chosen {kind} (repeatable; its registry entry lists them, e.g. "
               f"{_generic_example(kind)})")
    a("--scenario", default=None,
      help="start from a scenario's run (NAME or FILE.toml; see pipesim scenarios); typed flags replace its keys")
    a("--run", default=None, help="with --scenario: index or id of the scenario's run (default 0)")
    a("--quick", action="store_true", help="with --scenario: the scenario's quick form")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="pipesim", description="Plants and controllers of a steerable screw-drive in-pipe robot.")
    sub = parser.add_subparsers(dest="command", parser_class=Parser)
    run = sub.add_parser("run", help="run one closed loop and save results.csv, results.mat, manifest.json",
                         description="One closed-loop run. Every flag typed replaces the default (or, with "
                                     "--scenario, the scenario's value), even when equal to it.",
                         epilog=_registry_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    a = run.add_argument
    add_spec_arguments(a)
    a("--out", default=None, help="output folder (default runs/run-YYYYmmdd-HHMMSS, -2, -3, ... if taken)")
    a("--force", action="store_true", help="replace an existing run folder (a folder holding only a run's files)")
    a("--max-steps", default=None, help="refuse runs of more control intervals than this (default 2000000, "
                                        "about 1.6 GB of recorded series on the analytic plant, 3.2 GB on MuJoCo)")
    a("--wall-limit", default=None, metavar="SECONDS",
      help="stop the run after this much wall time (kept and saved as failed, exit 1)")
    a("--progress", action=argparse.BooleanOptionalAction, default=None,
      help="progress bar over simulated time, shown once a run has taken 1 s (default: on a terminal)")
    from pipesim.cli import linearize as cli_linearize, plan as cli_plan, stability as cli_stability
    from pipesim.cli import study as cli_study, sweep as cli_sweep

    cli_study.register(sub)
    cli_stability.register(sub)
    cli_linearize.register(sub)
    cli_plan.register(sub)
    cli_sweep.register(sub)
    from pipesim.cli import view as cli_view

    cli_view.register(sub)
    from pipesim.cli import robustness as cli_robustness

    cli_robustness.register(sub)
    return parser


def _scenario_run(args):
    """The scenario run that ``--scenario``/``--run``/``--quick`` name, and its source label."""
    from pipesim.study.scenarios import load_scenario

    sc = load_scenario(args.scenario, quick=args.quick)
    sel = args.run
    if sel is None:
        spec = sc.runs[0]
    elif re.fullmatch(r"\d+", sel):
        k = int(sel)
        if not 0 <= k < len(sc.runs):
            raise ConfigError(f"--run must be an index 0..{len(sc.runs) - 1} or a run id of scenario {sc.name!r}, "
                              f"got {sel!r}")
        spec = sc.runs[k]
    else:
        spec = sc.run(sel)
    if spec.inputs_from:
        raise ConfigError(f"run {spec.id!r} of scenario {sc.name!r} replays the inputs of run {spec.inputs_from!r}; "
                          "use 'pipesim reproduce' for it")
    return sc, spec


def _typed(args, flags):
    """``(typed, values, names)``: the run flags typed (flag -> text), their run-key values, key -> flag."""
    typed: dict[str, Any] = {}
    values: dict[str, Any] = {}
    names: dict[str, str] = {}
    for flag, key, parse, _help in flags:
        text = getattr(args, _dest(flag))
        if text is not None:
            typed[flag] = text
            values[key] = parse(text)
            names[key] = flag
    for flag, key in (("--compensate", "compensate"), ("--gravity", "gravity")):
        v = getattr(args, key)
        if v is not None:
            typed[flag if v else f"--no-{flag[2:]}"] = True
            values[key] = v
            names[key] = flag
    if args.overrides is not None:
        typed["--set"] = list(args.overrides)
        names["set"] = "--set"
    return typed, values, names


def _refuse(flag: str, applies, choice_flag: str, got: str):
    raise ConfigError(f"{flag} applies to {choice_flag} {', '.join(applies)} only, got {choice_flag} {got}")


def _check_flags_apply(typed, controller: str, plant: str, drag: str) -> None:
    """Refuse a typed run flag that means nothing for the chosen controller, plant or drag."""
    from pipesim.controllers import CONTROLLERS
    from pipesim.loads import DRAGS

    model_based = [e.name for e in CONTROLLERS if e.name != "none"]
    if CONTROLLERS.is_resolved(controller):
        model_based.append(controller)   # a user's class gets the model and the flag if it declares them
    for flag, applies, choice_flag, got in (
            ("--inputs", ["none"], "--controller", controller),
            ("--model", ["analytic"], "--plant", plant),
            ("--controller-model", model_based, "--controller", controller),
            ("--compensate", model_based, "--controller", controller),
            ("--flow-speed", [e.name for e in DRAGS if e.option("flow_speed")], "--drag", drag)):
        if flag in typed and got not in applies:
            _refuse(flag, applies, choice_flag, got)


def _option_flag_values(args, typed, mapping, controller: str, plant: str) -> None:
    """Put the typed option flags (``--switching``, ``--integrator``, ...) into ``mapping``'s options tables."""
    for flag, (reg, key, pairs) in _option_flags().items():
        text = getattr(args, _dest(flag))
        if text is None:
            continue
        typed[flag] = text
        chosen = controller if key == "controller_options" else plant
        match = [o for e, o in pairs if e.name == chosen]
        if not match:
            _refuse(flag, [e.name for e, _ in pairs], f"--{reg.kind}", chosen)
        mapping[key] = {**mapping.get(key, {}), match[0].name: match[0].parse(text, flag)}


#: Kinds with a generic ``--KIND-option KEY=VALUE`` flag, and the run key of their options table.
_GENERIC_OPTION_KINDS = {"controller": "controller_options", "plant": "plant_options", "drag": "drag_options",
                         "disturbance": "disturbance_options"}


def _generic_example(kind: str) -> str:
    return {"controller": "kp=300 for fl", "plant": "timestep=2.5e-4 for mujoco", "drag": "half=true for eq60",
            "disturbance": "amplitude=0.5 for sin"}[kind]


def _generic_option_values(args, typed, mapping, chosen: dict[str, str]) -> None:
    """Put ``--KIND-option KEY=VALUE`` items into the options tables, parsed by the chosen entry's options."""
    from pipesim.runs.spec import registries

    for kind, key in _GENERIC_OPTION_KINDS.items():
        items = getattr(args, f"{kind}_option")
        if items is None:
            continue
        flag = f"--{kind}-option"
        typed[flag] = list(items)
        entry = registries()[kind].get(chosen[kind])
        opts = dict(mapping.get(key, {}))
        given: dict[str, str] = {}
        flagged = {o.name: f for f, (_reg, k, pairs) in _option_flags().items() if f in typed and k == key
                   for e, o in pairs if e.name == chosen[kind]}     # options a typed flag (--switching) set
        for item in items:
            name, sep, text = item.partition("=")
            name = name.strip()
            if not sep or not name:
                raise ConfigError(f"{flag} expects KEY=VALUE, got {item!r}")
            once(flag, name, item, given)
            if name in flagged:
                other = flagged[name]
                raise ConfigError(f"{flag} {item!r} sets the option that {other} {typed[other]!r} sets too; "
                                  "give one of them")
            o = entry.option(name)
            if o is None:
                known = ", ".join(x.name for x in entry.options if x.data_valued) or "none"
                raise ConfigError(f"{flag} {name!r} does not apply to {kind} {entry.name}; its options: {known}")
            if not o.data_valued:
                raise ConfigError(f"{flag} {name!r} of {kind} {entry.name} can be set from Python only")
            opts[name] = o.parse(text.strip(), f"{flag} {name}")
        mapping[key] = opts


def spec_from_args(args):
    """The :class:`~pipesim.runs.RunSpec` of a parsed ``pipesim run`` command line.

    Starts from the defaults, or from the scenario's run; every flag typed (not None) replaces
    its key. Returns ``(spec, typed)`` where ``typed`` maps each typed flag to its text.
    """
    from pipesim.runs import RUN_DEFAULTS, RunSpec

    flags = _run_flags()
    typed, values, names = _typed(args, flags)
    if args.scenario:
        sc, base_spec = _scenario_run(args)
        base = base_spec.as_dict()
        where = f"scenario {sc.name!r}, run {base_spec.id!r}"
    else:
        if args.run is not None or args.quick:
            raise ConfigError("--run and --quick apply only with --scenario")
        base, where = {}, ""
        names.update({key: flag for flag, key, _p, _h in flags})
        names.update({"set": "--set", "compensate": "--compensate", "gravity": "--gravity"})
    mapping = dict(base)
    # a typed choice starts that choice's options afresh: the scenario's belong to its own choice
    for key, opts in (("controller", "controller_options"), ("plant", "plant_options"), ("drag", "drag_options"),
                      ("disturbance", "disturbance_options")):
        if key in values and values[key] != base.get(key, RUN_DEFAULTS[key]):
            mapping[opts] = {}
    mapping.update(values)
    if args.overrides is not None:
        mapping["set"] = {**mapping.get("set", {}), **key_values(args.overrides)}
    resolved = {**RUN_DEFAULTS, **mapping}
    controller, plant = resolved["controller"], resolved["plant"]
    if controller == "none" and "reference" not in values and not args.scenario:
        mapping["reference"] = "none"   # open loop: no reference unless one is asked for
    _check_flags_apply(typed, controller, plant, resolved["drag"])
    _option_flag_values(args, typed, mapping, controller, plant)
    _generic_option_values(args, typed, mapping, {"controller": controller, "plant": plant,
                                                  "drag": resolved["drag"], "disturbance": resolved["disturbance"]})
    return RunSpec.from_mapping(mapping, where=where, names=names), typed


def _run(args, argv: Sequence[str]) -> int:
    from pipesim.runs import execute
    from pipesim.runs.execute import MAX_STEPS, check_run_size

    spec, typed = spec_from_args(args)
    max_steps = MAX_STEPS if args.max_steps is None else integer(args.max_steps, "--max-steps")
    wall_limit = None if args.wall_limit is None else number(args.wall_limit, positive=True, name="--wall-limit")
    check_run_size(spec, max_steps)
    from pipesim.results import prepare_output, reserve_default_dir

    # checked before the run: a folder that cannot be written is a user error found now, not later
    reserved = not args.out
    out = reserve_default_dir() if reserved else prepare_output(args.out, force=args.force)
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    options = {_dest(f): v for f, v in typed.items()}
    options["out"] = str(out)
    meta = {"options": options, "command": "pipesim " + " ".join(argv),
            "scenario": args.scenario}
    try:
        result = execute(spec, metadata=meta, max_steps=max_steps, wall_limit=wall_limit, progress=progress)
    except BaseException:
        if reserved:
            out.rmdir()          # the empty folder reserved for this run
        raise
    result.save(out, overwrite=args.force)
    ref = "open loop" if spec.reference == "none" else spec.reference
    label = (f"{spec.controller}[{spec.controller_model}] on {spec.plant}"
             f"{'/' + spec.model if spec.plant == 'analytic' else ''}, {result.manifest['parameters']['name']}, {ref}")
    if spec.controller == "none":
        label = f"replay of {spec.inputs} on {spec.plant}, {result.manifest['parameters']['name']}, {ref}"
    print(f"{label}: {result.summary_line()} -> {out}")
    if result.interrupted:
        print(f"pipesim: run interrupted at t = {result.failure_time:.6g} s; the rows computed up to then are "
              f"saved in {out} (status interrupted)", file=sys.stderr)
        return EXIT_INTERRUPTED
    hint = run_hint(spec, result)
    if not result.ok:
        print(f"pipesim: run failed at t = {result.failure_time:.6g} s ({result.failure_cause}); "
              f"partial results up to t = {result.t[-1]:.6g} s saved in {out}", file=sys.stderr)
        if hint:
            print(f"pipesim: {hint}", file=sys.stderr)
        return 1
    if hint:
        print(f"pipesim: {hint}", file=sys.stderr)
    return 0


#: Wall seconds per simulated second beyond which a paper-model run under ZOH "crawls".
CRAWL_RATIO = 10.0


def run_hint(spec, result) -> str:
    """One line on why a run failed or crawled, where the cause is known ('' otherwise)."""
    t_sim = float(result.t[-1] - result.t[0]) if len(result.t) > 1 else 0.0
    crawled = t_sim > 0 and result.wall_time / t_sim > CRAWL_RATIO
    if spec.plant == "analytic" and spec.model == "paper" and spec.hold == "zoh" and (not result.ok or crawled):
        how = "failed" if not result.ok else f"crawled ({result.wall_time / t_sim:.0f} s per simulated second)"
        return (f"the run {how}: the paper's model is too stiff for a zero-order hold at the control rate "
                "(alpha'' of 2e6-7e7 rad/s^2); run it with --hold continuous, as the paper's Simulink loop did")
    if spec.controller == "none" and not result.ok and result.failure_cause == "alpha reached the singular limit":
        return ("the cause is open loop: alpha ran away (the steering equation is open-loop unstable, the wheels' "
                "gyroscopic torque pushes alpha away from 0); hold alpha with --controller steer, or close the loop")
    return ""


_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


def join_negative_values(argv: Sequence[str]) -> list[str]:
    """``["--x0", "-0.1,0,0,0"]`` -> ``["--x0=-0.1,0,0,0"]``: a value that starts with a minus sign
    and a digit is the flag's value (argparse would take ``-0.1,0,0,0`` for an option)."""
    out: list[str] = []
    k = 0
    argv = list(argv)
    while k < len(argv):
        tok = argv[k]
        if (tok.startswith("--") and "=" not in tok and k + 1 < len(argv)
                and _NEGATIVE_VALUE.match(argv[k + 1])):
            out.append(f"{tok}={argv[k + 1]}")
            k += 2
        else:
            out.append(tok)
            k += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pipesim`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = None
    try:
        args = parser.parse_args(join_negative_values(argv))
        if args.command is None:
            parser.print_help()
            return 2
        if getattr(args, "out", None) == "":     # an unset shell variable: not "the default" nor "no output"
            raise ConfigError("--out must name a path, got ''")
        if args.command == "run":
            return _run(args, argv)
        return int(args.func(args))
    except OutputError as exc:
        print(f"pipesim: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_NOT_SAVED
    except (PipesimError, OSError) as exc:  # OSError: an unreadable input or unwritable output
        msg = " ".join(str(exc).split())
        print(f"pipesim: error: {msg}", file=sys.stderr)
        return 2
    except RuntimeError as exc:             # `import mujoco` refuses an unknown MUJOCO_GL
        if "MUJOCO_GL" not in str(exc):
            raise
        print(f"pipesim: error: {' '.join(str(exc).split())} (MuJoCo accepts egl, osmesa or glfw here; "
              "unset MUJOCO_GL for the default)", file=sys.stderr)
        return 3 if getattr(args, "command", None) == "video" else 2   # 3: no GL backend for a video
    except KeyboardInterrupt:
        print("pipesim: interrupted; nothing was saved", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
