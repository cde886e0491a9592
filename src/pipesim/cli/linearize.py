"""``pipesim linearize``: ``A``, ``B`` of the plant about steady screw motion (the Adams ``LINEAR`` counterpart).

``pipesim linearize --params table3 --pipe vertical --speed 1 --alpha 0.2 [--plant mujoco|model]
[--out DIR] [--lqr [--Q q1,q2,q3,q4] [--R r1,r2] [--t-end T]]`` prints the reduced ``A_r``,
``B_r`` over ``(phi, phi', alpha, alpha')`` and ``(T_m, T_s)``, their eigenvalues and, for
MuJoCo, the size of the full tangent-space system, its modes left out of the reduction and the
analytic corrected model's linearisation at the same point beside it
(:mod:`pipesim.stability.linearize`). ``--out DIR`` writes ``linearize.npz`` (every matrix),
``A_r.csv``, ``B_r.csv``, ``A.csv``, ``B.csv`` and ``linearize.json`` (labels, operating point).

``--lqr`` designs the continuous LQR on the MuJoCo linearisation and on the analytic one with the
same weights (default the LQR's Bryson weights; ``--Q``, ``--R`` their diagonals), prints both
gains and closed-loop poles, then runs both on the MuJoCo plant under the ADAMS study's
conditions (:mod:`pipesim.study.linear_lqr`) and prints RMS errors and peak inputs; with
``--out`` it writes ``lqr.npz``, whose gain a run uses with ``--controller lqr --controller-option
gains_from=DIR/lqr.npz``.

Exit status: 0 ok; 1 the MuJoCo plant did not reach steady motion, or a closed-loop run failed;
2 bad input.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from pipesim.cli.args import floats, key_values, number, params_from_args, params_help
from pipesim.errors import ConfigError, PipesimError

__all__ = ["register", "OUT_FILES"]

#: Every file ``--out`` may receive (``A.csv``, ``B.csv``: MuJoCo; ``lqr.npz``: ``--lqr``).
OUT_FILES = ("linearize.npz", "A_r.csv", "B_r.csv", "A.csv", "B.csv", "linearize.json", "lqr.npz")


def register(sub) -> None:
    """Add ``linearize`` to an argparse subparsers object."""
    p = sub.add_parser("linearize", help="A, B of the plant about steady screw motion, full and reduced to the "
                                         "four states; --lqr: LQR designed on it, closed loop on MuJoCo")
    a = p.add_argument
    a("--params", default="table3", help=params_help("table3"))
    a("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override one parameter")
    a("--pipe", default="vertical", help="vertical | horizontal | inclination in rad (default vertical)")
    a("--no-gravity", dest="gravity", action="store_false", help="gravity off (default on, as in runs)")
    a("--speed", default="1", help="rotor speed [rad/s] of the operating point (default 1: the LQR's)")
    a("--alpha", default="0.2", help="steering angle [rad] of the operating point (default 0.2: the LQR's)")
    a("--plant", default="mujoco", help="mujoco | model (default mujoco)")
    a("--out", default=None, metavar="DIR", help="write the matrices (npz, csv) and linearize.json here")
    a("--force", action="store_true", help="with --out: replace the files of an earlier linearisation in DIR")
    a("--lqr", action="store_true", help="design the LQR on the MuJoCo linearisation and on the analytic one, "
                                        "compare gains and the closed loop on MuJoCo (ADAMS study conditions)")
    a("--Q", default=None, metavar="Q1,Q2,Q3,Q4", help="with --lqr: diagonal of Q (default Bryson's)")
    a("--R", default=None, metavar="R1,R2", help="with --lqr: diagonal of R on (T_m, T_s) (default Bryson's)")
    a("--t-end", default=None, help="with --lqr: horizon of the closed-loop runs [s] (default the study's 4 s)")
    p.set_defaults(func=_cmd_linearize)


def _positive(text, n, flag):
    vals = floats(text, n, flag)
    if not all(v > 0 for v in vals):
        raise ConfigError(f"{flag} expects {n} comma-separated numbers > 0, got {text!r}")
    return vals


def _fmt_matrix(M, rows, cols, indent="  ") -> str:
    """Rows of ``M`` under column labels; entries below 1e-12 of the largest print as 0 (round-off
    of the projection in the kinematic rows)."""
    M = np.where(np.abs(M) < 1e-12 * np.abs(M).max(), 0.0, M)
    w = max(len(r) for r in rows)
    head = indent + " " * w + "".join(f"{c:>14}" for c in cols)
    lines = [head] + [indent + f"{r:<{w}}" + "".join(f"{v:14.6g}" for v in row) for r, row in zip(rows, M)]
    return "\n".join(lines)


def _fmt_eig(ev) -> str:
    return ", ".join(f"{z.real:+.5g}{z.imag:+.4g}j" if abs(z.imag) > 1e-9 else f"{z.real:+.5g}" for z in ev)


def _cmd_linearize(args) -> int:
    from pipesim.stability.linearize import (INPUT_LABELS, PLANTS, STATE_LABELS, compare, design_lqr_pair,
                                             linearize, model_at)

    params = params_from_args(args.params, args.overrides)
    speed = number(args.speed, "--speed", positive=True)
    alpha = number(args.alpha, "--alpha")
    if not abs(alpha) < 0.5 * math.pi - 1e-3:
        raise ConfigError(f"--alpha expects a steering angle in (-pi/2, pi/2) rad, got {args.alpha!r}")
    if args.plant not in PLANTS:
        raise ConfigError(f"--plant expects one of {', '.join(PLANTS)}, got {args.plant!r}")
    for flag, val in (("--Q", args.Q), ("--R", args.R), ("--t-end", args.t_end)):
        if val is not None and not args.lqr:
            raise ConfigError(f"{flag} applies only with --lqr")
    if args.lqr and args.plant != "mujoco":
        raise ConfigError("--lqr designs on the MuJoCo linearisation: it needs --plant mujoco")
    Q = _positive(args.Q, 4, "--Q") if args.Q is not None else None
    R = _positive(args.R, 2, "--R") if args.R is not None else None
    t_end = number(args.t_end, "--t-end", positive=True) if args.t_end is not None else None
    from pipesim.results.store import check_output_files, publish_files, staging_folder

    if args.force and not args.out:
        raise ConfigError("--force applies only with --out")
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        raise ConfigError(f"--out expects a folder, got the file {args.out!r}")
    if out is not None:
        check_output_files(out, OUT_FILES, force=args.force)
    from pipesim.pipe import Pipe

    Pipe.parse(args.pipe, where="--pipe")
    try:
        lin = linearize(params, speed, alpha, plant=args.plant, pipe=args.pipe, gravity=args.gravity)
    except ValueError as exc:           # the held MuJoCo plant did not reach steady motion
        if isinstance(exc, PipesimError):
            raise
        print(f"pipesim: linearize: {exc}", file=sys.stderr)
        return 1
    print(f"plant {lin.plant}, params {params.name}, pipe {args.pipe}, gravity {'on' if args.gravity else 'off'}, "
          f"rotor speed {lin.speed:.6g} rad/s, alpha {lin.alpha:g} rad  ({lin.seconds:.2f} s)")
    x, u = lin.x_op, lin.u_op
    print(f"operating point x_op = (phi, phi', alpha, alpha') = ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}, {x[3]:.3g}), "
          f"u_op = (T_m, T_s) = ({u[0]:.6g}, {u[1]:.6g}) N m (corrected model, zero accelerations)")
    if lin.plant == "mujoco":
        n = lin.A.shape[0]
        print(f"MuJoCo's accelerations at (x_op, u_op): phi'' {lin.residual[0]:+.4g}, alpha'' {lin.residual[1]:+.4g} "
              f"rad/s^2; stator offset {math.hypot(*lin.offset[:2]) * 1e6:.3g} um")
        print(f"full system: {n} tangent states (positions and velocities of {n // 2} dofs), 2 inputs; reduced by "
              f"projection onto the slow invariant subspace (|lambda| < {lin.cut:.4g} 1/s, gap ratio {lin.gap:.3g})")
    print("reduced A_r [SI, continuous time]:")
    print(_fmt_matrix(lin.A_r, STATE_LABELS, STATE_LABELS))
    print("reduced B_r:")
    print(_fmt_matrix(lin.B_r, STATE_LABELS, INPUT_LABELS))
    print(f"eigenvalues of A_r [1/s]: {_fmt_eig(lin.reduced_eigenvalues())}")
    if lin.plant == "mujoco":
        an = model_at(params, lin)
        c = compare(lin, an)
        print("analytic corrected model at the same x_op, u_op: dynamic rows")
        print(_fmt_matrix(an.A_r[[1, 3]], ("phi''", "alpha''"), STATE_LABELS))
        print(_fmt_matrix(an.B_r[[1, 3]], ("phi''", "alpha''"), INPUT_LABELS))
        print(f"  eigenvalues [1/s]: {_fmt_eig(an.reduced_eigenvalues())}")
        print(f"agreement: A_r rows within {100 * c['A_r_max']:.3g} % (of each row's largest entry), B_r columns "
              f"within {100 * c['B_r_max']:.3g} % (of each input's largest effect), eigenvalues within "
              f"{100 * c['eig_max']:.3g} %")
        print("left out of the reduction (modes of the full A):")
        groups: dict[str, list] = {}
        for lam, kind in lin.left_out():
            groups.setdefault("neutral" if kind == "neutral" else
                              ("whirl (stator offset/tilt)" if kind == "offset/tilt" and abs(lam) < lin.cut else
                               (kind if abs(lam) < lin.cut else "fast")), []).append(lam)
        for kind, lams in groups.items():
            if kind == "neutral":
                print(f"  neutral: {len(lams)} (phi, z, wheel spin angles, input gear: cyclic)")
            elif kind == "fast":
                mags = np.abs(lams)
                print(f"  fast (legs, contacts, equalities): {len(lams)}, |lambda| {mags.min():.4g} to {mags.max():.4g} 1/s")
            else:
                print(f"  {kind}: {_fmt_eig(sorted(lams, key=lambda z: -z.real))}")
    if out is not None:
        tmp = staging_folder(out)
        paths = [out / p.name for p in lin.save(tmp)]
        written = {p.name for p in paths}      # an earlier lqr.npz goes too: this one is written once designed
        publish_files(tmp, out, force=args.force, remove=tuple(n for n in OUT_FILES if n not in written))
        print(f"wrote {', '.join(str(p) for p in paths)}")
    if not args.lqr:
        return 0
    pair = design_lqr_pair(params, lin, Q=Q, R=R)
    print(f"LQR (continuous; Q = diag({', '.join(f'{v:.4g}' for v in np.diag(pair.Q))}), "
          f"R = diag({', '.join(f'{v:.4g}' for v in np.diag(pair.R))})):")
    print(_fmt_matrix(pair.K_mujoco, ("K T_m (MuJoCo)", "K T_s (MuJoCo)"), STATE_LABELS))
    print(_fmt_matrix(pair.K_model, ("K T_m (model)", "K T_s (model)"), STATE_LABELS))
    print(f"  gains differ by {100 * pair.difference[0]:.3g} % (T_m row) and {100 * pair.difference[1]:.3g} % "
          "(T_s row) of each row's largest entry")
    print(f"  closed-loop poles [1/s]: MuJoCo design on MuJoCo {_fmt_eig(sorted(pair.poles_mujoco, key=abs))}; "
          f"model design on model {_fmt_eig(sorted(pair.poles_model, key=abs))}; model design on MuJoCo "
          f"{_fmt_eig(sorted(pair.poles_cross, key=abs))}")
    if out is not None:
        tmp = staging_folder(out)
        pair.save(tmp)
        publish_files(tmp, out, force=args.force)
        print(f"wrote {out / 'lqr.npz'} (run it: --controller lqr --controller-option gains_from={out / 'lqr.npz'})")
    from pipesim.study.linear_lqr import closed_loop

    runs = closed_loop({"mujoco": pair.K_mujoco, "model": pair.K_model}, params=args.params,
                       overrides=key_values(args.overrides) or None,
                       t_end=t_end)
    first = next(iter(runs.values()))
    print(f"closed loop on MuJoCo, ADAMS study conditions ({params.name}, Eq. 61 over {first['t_end']:g} s, vertical, "
          "Eq. 60 drag at 4 m/s, ZOH 1 ms; inverse-dynamics feedforward of the corrected model):")
    print(f"  {'design':<8}{'phi rms [rad]':>15}{'phi max':>12}{'alpha rms':>12}{'alpha max':>12}"
          f"{'max|T_m| [N m]':>16}{'max|T_s| [N m]':>16}  status")
    bad = 0
    for name, r in runs.items():
        s = r["summary"]
        print(f"  {name:<8}{s['phi_err_rms']:15.4e}{s['phi_err_max']:12.4e}{s['alpha_err_rms']:12.4e}"
              f"{s['alpha_err_max']:12.4e}{s['T_m_max']:16.5g}{s['T_s_max']:16.5g}  {r['status']}"
              + (f" ({r['message']})" if r["message"] else ""))
        bad += not r["ok"]
    return 1 if bad else 0
