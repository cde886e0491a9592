"""Command line: ``pipesim run`` (one closed-loop run, results saved to a folder), and the study
commands of :mod:`pipesim.cli.study` (``scenarios``, ``reproduce``, ``video``).

Exit status: 0 ok; 1 the run failed midway (partial results saved, the manifest says why);
2 a user error (bad option, parameter, reference or file), reported in one line without a
traceback.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import sys
from pathlib import Path
from typing import Sequence

from pipesim.errors import ConfigError, PipesimError

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and raise :class:`ConfigError` (exit 2)."""

    def error(self, message):  # noqa: D401 - argparse API
        raise ConfigError(message)


def _floats(text: str, n: int, name: str) -> tuple[float, ...]:
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"{name} expects {n} comma-separated finite numbers, got {text!r}")
    return vals


def _positive(text: str, name: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"{name} expects a number > 0, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ConfigError(f"{name} expects a finite number > 0, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="pipesim", description="Plants and controllers of a steerable screw-drive in-pipe robot.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    run = sub.add_parser("run", help="run one closed loop and save results.csv, results.mat, manifest.json")
    a = run.add_argument
    a("--params", default="table1", help="table1 | table3 | FILE.toml (default table1)")
    a("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
      help="override one parameter (repeatable), e.g. --set normal_force=20")
    a("--plant", default="analytic", help="analytic | mujoco (default analytic)")
    a("--model", default="corrected", help="equations of the analytic plant: corrected | paper (default corrected)")
    a("--controller", default="smc", help="smc | fl | lqr | none (default smc)")
    a("--controller-model", default="corrected", help="controller's internal model: corrected | paper (default corrected)")
    a("--reference", default=None, help="eq50 | eq61 | FILE.csv with t,phi,alpha (default eq50; none in open loop)")
    a("--inputs", default=None, help="CSV t,T_m,T_s replayed by --controller none")
    a("--drag", default="none", help="none | eq60 | eq14 (default none)")
    a("--flow-speed", default=None, help="downward fluid speed V [m/s] (default: the parameter set's)")
    a("--disturbance", default="none", help="none | sin (Eq. 59, d(t) = sin t on phi'') (default none)")
    a("--pipe", default="vertical", help="vertical | horizontal | inclination in rad (default vertical)")
    a("--x0", default=None, help="PHI,PHIDOT,ALPHA,ALPHADOT initial state (default: reference at t=0, zeros in open loop)")
    a("--t-end", default="3.5", help="horizon [s] (default 3.5)")
    a("--control-dt", default="1e-3", help="control interval [s] (default 1e-3)")
    a("--out", default=None, help="output folder (default runs/run-YYYYmmdd-HHMMSS)")
    a("--force", action="store_true", help="overwrite an existing output folder")
    a("--compensate", action="store_true",
      help="let the controller compensate the drag and disturbance with its model (default off)")
    a("--switching", default="tanh", help="SMC switching function: tanh | sat | sign (default tanh)")
    a("--boundary-layer", default="0.1", help="SMC boundary layer Phi [rad/s] (default 0.1)")
    a("--lqr-gains", default="continuous", help="LQR gains: continuous | discrete | table2 (default continuous)")
    a("--feedforward", default="inverse", help="LQR feedforward: inverse | none (default inverse)")
    a("--interpolation", default="zoh", help="open-loop inputs: zoh | linear (default zoh)")
    a("--torque-limit", default=None, metavar="TM,TS", help="actuator limits |T_m|, |T_s| [N m]; saturation is recorded")
    a("--alpha-margin", default="1.4", help="refuse references reaching |alpha| >= this [rad] (default 1.4)")
    a("--integrator", default=None, help="analytic plant: rk4 | LSODA | Radau | BDF (default rk4 corrected, LSODA paper)")
    a("--no-gravity", action="store_true", help="switch gravity off")
    a("--hold", default="zoh",
      help="zoh: controller at the control rate, output held (default); continuous: controller "
           "evaluated at every integrator stage (analytic plant; the paper's continuous-time loop)")
    a("--scenario", default=None,
      help="take every option not given on the command line from a scenario (NAME or FILE.toml; "
           "see pipesim scenarios)")
    a("--run", default=None, help="with --scenario: index of the scenario's run (default 0)")
    a("--quick", action="store_true", help="with --scenario: the scenario's quick form")
    from pipesim.cli import study as cli_study

    cli_study.register(sub)
    parser.set_defaults(run_parser=run)  # --scenario tells typed options from defaults with it
    return parser


def _run(args) -> int:
    from pipesim import params as params_mod
    from pipesim.controllers import make_controller
    from pipesim.loads.laws import make_disturbance, make_drag
    from pipesim.dynamics import MODEL_NAMES, make_model
    from pipesim.plants import make_plant
    from pipesim.references import make_reference
    from pipesim.simulate import simulate

    t_end = _positive(args.t_end, "--t-end")
    control_dt = _positive(args.control_dt, "--control-dt")
    margin = _positive(args.alpha_margin, "--alpha-margin")
    flow = None if args.flow_speed is None else _floats(args.flow_speed, 1, "--flow-speed")[0]
    bl = _positive(args.boundary_layer, "--boundary-layer")
    limits = None if args.torque_limit is None else _floats(args.torque_limit, 2, "--torque-limit")
    x0 = None if args.x0 is None else _floats(args.x0, 4, "--x0")
    for name, value in (("--model", args.model), ("--controller-model", args.controller_model)):
        if value not in MODEL_NAMES:
            raise ConfigError(f"{name} must be one of {', '.join(MODEL_NAMES)}, got {value!r}")

    overrides = {}
    for item in args.overrides:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
        overrides[key.strip()] = value.strip()
    params = params_mod.load_params(args.params)
    if overrides:
        params = params_mod.with_overrides(params, overrides)

    out = Path(args.out) if args.out else Path("runs") / _dt.datetime.now().strftime("run-%Y%m%d-%H%M%S")
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not args.force:
        raise ConfigError(f"output folder {str(out)!r} exists and is not empty; use --force to overwrite it")

    if args.controller == "none":
        reference = make_reference(args.reference) if args.reference else None
    else:
        if args.inputs is not None:
            raise ConfigError(f"--inputs is only used with --controller none, got --controller {args.controller}")
        reference = make_reference(args.reference or "eq50")

    loads = [make_drag(args.drag, params, flow_speed=flow), make_disturbance(args.disturbance)]
    loads = [ld for ld in loads if ld.name != "none"]
    gravity = not args.no_gravity
    plant_opts = {}
    if args.integrator is not None:
        if args.plant != "analytic":
            raise ConfigError(f"--integrator applies to --plant analytic only, got --plant {args.plant}")
        plant_opts["integrator"] = args.integrator
    plant = make_plant(args.plant, params, model=args.model, pipe=args.pipe, loads=loads,
                       control_dt=control_dt, gravity=gravity, **plant_opts)

    ctrl_opts: dict = {}
    if args.controller == "smc":
        ctrl_opts = {"switching": args.switching, "boundary_layer": bl}
    elif args.controller == "lqr":
        ctrl_opts = {"gains": args.lqr_gains, "feedforward": args.feedforward, "control_dt": control_dt}
    elif args.controller == "none":
        ctrl_opts = {"interpolation": args.interpolation}
    cmodel = None
    if args.controller != "none":
        cmodel = make_model(args.controller_model, params, pipe=args.pipe, gravity=gravity)
    controller = make_controller(args.controller, model=cmodel, inputs=args.inputs, loads=loads,
                                 compensate=args.compensate, **ctrl_opts)

    options = {k: v for k, v in vars(args).items() if k not in ("command", "func", "run_parser")}
    options["out"] = str(out)
    result = simulate(plant, controller, reference, t_end=t_end, x0=x0, torque_limits=limits,
                      alpha_margin=margin, hold=args.hold,
                      metadata={"parameters": params.as_dict(), "options": options,
                                "command": "pipesim " + " ".join(sys.argv[1:])})
    result.save(out, overwrite=True)
    label = (f"{args.controller}[{args.controller_model}] on {args.plant}"
             f"{'/' + args.model if args.plant == 'analytic' else ''}, {params.name}, "
             f"{reference.name if reference else 'open loop'}")
    print(f"{label}: {result.summary_line()} -> {out}")
    if not result.ok:
        print(f"pipesim: run failed at t = {result.failure_time:.6g} s ({result.failure_cause}); "
              f"partial results up to t = {result.t[-1]:.6g} s saved in {out}", file=sys.stderr)
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pipesim`` console script; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        if args.command == "run":
            if args.scenario:
                from pipesim.cli.main.study import apply_scenario

                args = apply_scenario(args, args.run_parser, quick=args.quick)
            elif args.run is not None or args.quick:
                raise ConfigError("--run and --quick apply only with --scenario")
            return _run(args)
        return int(args.func(args))
    except (PipesimError, OSError) as exc:  # OSError: an unreadable input or unwritable output
        msg = " ".join(str(exc).split())
        print(f"pipesim: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
