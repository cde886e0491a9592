"""``pipesim plan``: a pitch reference that steers the rotor wheels around the pipe's deposits.

``pipesim plan --params P --pipe FILE.toml --from Z0 --to Z1 --out ref.csv`` writes the planned
reference as a ``t,phi,alpha,z`` CSV that ``pipesim run --reference ref.csv`` takes (see
:mod:`pipesim.planning.planner`), and prints the plan and its independent check.

:func:`register` adds the command to the ``pipesim`` subparsers (it sets ``func``).
Exit status: 0 planned and written; 1 no reference exists (the blocking deposits are named);
2 bad input.
"""

from __future__ import annotations

import sys
from pathlib import Path

from pipesim.errors import ConfigError
from pipesim.cli.args import number, params_from_args, params_help

__all__ = ["register"]

_BOUNDS = (  # (flag, option, unit, help)
    ("--clearance", "clearance", "m", "clearance of every wheel from every deposit's footprint"),
    ("--alpha-min", "alpha_min", "rad", "least |alpha|"),
    ("--alpha-max", "alpha_max", "rad", "largest |alpha|"),
    ("--alpha-rate-max", "alpha_rate_max", "rad/s", "largest |alpha_dot|"),
    ("--alpha-acc-max", "alpha_acc_max", "rad/s^2", "largest |alpha_ddot|"),
    ("--phi-rate-max", "phi_rate_max", "rad/s", "largest |phi_dot|"),
    ("--phi-acc-max", "phi_acc_max", "rad/s^2", "largest |phi_ddot|"),
    ("--z-rate-max", "z_rate_max", "m/s", "largest axial speed (default none)"),
    ("--phi-start", "phi_start", "rad", "the rotor's angle at the start"),
    ("--hold", "hold", "s", "time at rest at the goal after arriving"),
)


def register(sub) -> None:
    """Add ``plan`` to an argparse subparsers object."""
    from pipesim.planning.planner import PLAN_DEFAULTS

    p = sub.add_parser("plan", help="plan a pitch reference around the pipe's deposits; write it as a reference CSV")
    a = p.add_argument
    a("--params", default="table3", help=params_help("table3"))
    a("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override one parameter")
    a("--pipe", required=True, help="FILE.toml with a [pipe] table (its deposits), or vertical | horizontal | RAD")
    a("--from", dest="z_from", required=True, metavar="Z0", help="start: the stator origin's axial position [m]")
    a("--to", dest="z_to", required=True, metavar="Z1", help="goal [m]")
    a("--out", required=True, help="reference CSV to write (t,phi,alpha,z)")
    a("--force", action="store_true", help="replace an existing --out (a symbolic link is replaced, not written "
                                           "through)")
    for flag, key, unit, text in _BOUNDS:
        d = PLAN_DEFAULTS[key]
        a(flag, default=None, help=f"{text} [{unit}] (default {'none' if d is None else d})")
    a("--stator", default="refuse", choices=("refuse", "climb"),
      help="a deposit on a stator wheel's line: refuse the plan (default) or plan the rotor and let the legs climb it")
    p.set_defaults(func=_cmd_plan)




def _cmd_plan(args) -> int:
    from pipesim.pipe import Pipe
    from pipesim.planning.planner import PlanInfeasible, describe_deposit, plan_pitch

    params = params_from_args(args.params, args.overrides)
    pipe = Pipe.parse(args.pipe, where="--pipe")
    z0, z1 = number(args.z_from, "--from"), number(args.z_to, "--to")
    opts = {"stator": args.stator}
    for flag, key, _, _ in _BOUNDS:
        val = getattr(args, key)
        if val is not None:
            opts[key] = number(val, flag)
    out = Path(args.out)
    if out.suffix.lower() != ".csv":
        raise ConfigError(f"--out must be a .csv file, got {args.out!r}")
    if (out.exists() or out.is_symlink()) and not args.force:
        raise ConfigError(f"--out {args.out!r} exists; add --force to overwrite it")
    if out.is_dir() and not out.is_symlink():
        raise ConfigError(f"--out {args.out!r} is a folder; expected a .csv file")
    if not out.parent.is_dir():
        why = "is a file, not a folder" if out.parent.exists() else "does not exist"
        raise ConfigError(f"--out {args.out!r}: {str(out.parent)!r} {why}")
    try:
        ref = plan_pitch(params, pipe, z0, z1, **opts)
    except PlanInfeasible as exc:
        print(f"pipesim: plan: no reference: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    ref.write_csv(out)
    pl, ck = ref.plan, ref.plan["check"]
    pk = ck["peaks"]
    print(f"planned {params.name} from z {z0:g} to {z1:g} m past {len(pipe.deposits)} deposit(s): time to goal "
          f"{pl['time_to_goal']:.3f} s, then {pl['hold']:g} s hold; reference {ref.t1:.3f} s -> {out}")
    print(f"independent check (Eq. 1 integrated along the written reference): min clearance rotor wheels "
          f"{1e3 * ck['rotor_clearance']:.3f} mm (required {1e3 * pl['clearance']:g}), stator wheels "
          f"{1e3 * ck['stator_clearance']:.3f} mm; z at the end {ck['z_end']:.6f} m")
    print(f"peaks: |alpha| {pk['alpha_min']:.3f}..{pk['alpha']:.3f} rad, |alpha_dot| {pk['alpha_rate']:.3f} rad/s, "
          f"|alpha_ddot| {pk['alpha_acc']:.3f} rad/s^2, |phi_dot| {pk['phi_rate']:.3f} rad/s, |phi_ddot| "
          f"{pk['phi_acc']:.3f} rad/s^2")
    for c in pl["climbs"]:
        print(f"to climb: {describe_deposit(pipe, c['deposit'])} on {c['wheel']}'s line "
              f"(clearance {1e3 * c['clearance']:.3g} mm)")
    plant = " --plant mujoco" if pipe.features() else ""     # the analytic plant refuses deposits
    print(f"run it: pipesim run --params {args.params}{plant} --pipe {args.pipe} --reference {out} --t-end {ref.t1:.6g}")
    return 0
