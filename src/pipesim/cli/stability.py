"""``pipesim stability``: exponents of steady screw motion, one operating point or a speed sweep.

``pipesim stability --params table3 --pipe horizontal --speed 10 --alpha 0.3 [--plant mujoco|model|kane]``
prints the exponents, the largest growth rate [1/s] and, last, the verdict (``stable`` or
``unstable``; see :mod:`pipesim.stability.analysis`); ``--plant kane`` (the dynamic 3-D model)
also prints the steady motion and the shape of the fastest-growing mode. ``--sweep-speed A:B:N``
instead writes ``stability.csv`` and ``stability.png`` (growth rate against rotor speed) into
``--out``, for MuJoCo and the model plant (``model``, or ``kane`` if asked for).

:func:`register` adds the command to the ``pipesim`` subparsers (it sets ``func``).
Exit status: 0 ok; 1 the MuJoCo plant did not reach steady motion (a sweep writes the other
points); 2 bad input.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

from pipesim.errors import ConfigError, PipesimError
from pipesim.cli.args import number, params_from_args, params_help

__all__ = ["register", "parse_sweep", "MAX_SWEEP_SPEEDS"]

#: Most speeds of one ``--sweep-speed`` (a MuJoCo point takes about 2 s: 1000 is half an hour).
MAX_SWEEP_SPEEDS = 1000
#: The files a sweep writes into ``--out`` (the partial table only when interrupted).
SWEEP_FILES = ("stability.csv", "stability.png", "stability.partial.csv")


def parse_sweep(text: str) -> list[float]:
    """``A:B:N`` -> N speeds from A to B [rad/s] (linear; A, B > 0, N >= 2)."""
    parts = text.split(":")
    try:
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
        if len(parts) != 3:
            raise ValueError
    except (ValueError, IndexError):
        raise ConfigError(f"--sweep-speed expects A:B:N (two speeds in rad/s and a count), got {text!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and 0 < a < b and n >= 2):
        raise ConfigError(f"--sweep-speed expects 0 < A < B and N >= 2, got {text!r}")
    if n > MAX_SWEEP_SPEEDS:
        raise ConfigError(f"--sweep-speed expects N <= {MAX_SWEEP_SPEEDS} speeds (each MuJoCo point takes seconds), "
                          f"got {text!r}")
    return [a + (b - a) * i / (n - 1) for i in range(n)]




def register(sub) -> None:
    """Add ``stability`` to an argparse subparsers object."""
    p = sub.add_parser("stability", help="growth rates of steady screw motion (MuJoCo linearisation or rolling model)")
    a = p.add_argument
    a("--params", default="table3", help=params_help("table3"))
    a("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override one parameter")
    a("--pipe", default="horizontal", help="vertical | horizontal | inclination in rad | FILE.toml of a straight "
                                           "pipe without features (default horizontal)")
    a("--gravity", action="store_true",
      help="gravity on (default off: the instability needs none); across the pipe the steady motion "
           "is found by shooting (about 5x the cost)")
    a("--speed", default=None, help="rotor speed held [rad/s] (default 10; a sweep's speeds are its --sweep-speed)")
    a("--alpha", default="0.3", help="steering angle held [rad] (default 0.3)")
    a("--plant", default="mujoco",
      help="mujoco | model (rolling kinematics) | kane (dynamic 3-D model) (default mujoco); a sweep runs "
           "mujoco and the model plant (model unless kane is asked for)")
    a("--creep", default=None, metavar="C|mujoco|tyre",
      help="model, kane: add a viscous lateral creep per wheel [N s/m], MuJoCo's own (mujoco) or the parameter "
           "set's tyre, C / V (tyre); default the set's tyre where it has one (tyre_law creep), else none")
    a("--horizon", default="5", help="horizon of the verdict [s] (default 5)")
    a("--sweep-speed", default=None, metavar="A:B:N", help="sweep N speeds from A to B, write a table and figure")
    a("--out", default=None, help="with --sweep-speed: folder of the sweep's stability.csv/png (default "
                                   "runs/stability)")
    a("--force", action="store_true", help="with --sweep-speed: replace the stability.csv/png already in --out")
    p.set_defaults(func=_cmd_stability)


def _cmd_stability(args) -> int:
    from pipesim.stability.analysis import PLANTS, check_pipe, stability, sweep_speed

    params = params_from_args(args.params, args.overrides)
    alpha = number(args.alpha, "--alpha")
    if not abs(alpha) < 0.5 * math.pi - 1e-3:
        raise ConfigError(f"--alpha expects a steering angle in (-pi/2, pi/2) rad, got {args.alpha!r}")
    horizon = number(args.horizon, "--horizon", positive=True)
    if args.plant not in PLANTS:
        raise ConfigError(f"--plant expects one of {', '.join(PLANTS)}, got {args.plant!r}")
    sweep_model = args.plant if args.plant != "mujoco" else "model"
    check_pipe(args.pipe, params, (args.plant,) if args.sweep_speed is None else ("mujoco", sweep_model), "--pipe")
    creep = None
    if args.creep is not None:
        creep = args.creep if args.creep in ("mujoco", "tyre") else number(args.creep, "--creep", positive=True)
        if args.plant == "mujoco" and args.sweep_speed is None:
            raise ConfigError("--creep applies to --plant model or kane (MuJoCo has its own contact creep), "
                              "got --plant mujoco")
    if creep is None and params.tyre_law == "creep":
        creep, args.creep = "tyre", "tyre"      # the models take the set's tyre, as stability() does
    if args.gravity and (args.plant if args.sweep_speed is None else sweep_model) == "model":
        raise ConfigError("--gravity does not apply to the rolling model (plant model: its exponents do not depend on "
                          "gravity); use --plant kane" + (" for the sweep's model curve" if args.sweep_speed else
                                                          " or mujoco"))
    common = dict(pipe=args.pipe, gravity=args.gravity, horizon=horizon)
    if args.sweep_speed is None:
        for flag, typed in (("--out", args.out is not None), ("--force", args.force)):
            if typed:
                raise ConfigError(f"{flag} applies only with --sweep-speed (one operating point prints its result)")
        speed = number("10" if args.speed is None else args.speed, "--speed", positive=True)
        try:
            r = stability(params, speed, alpha, plant=args.plant, creep=creep if args.plant != "mujoco" else None,
                          **common)
        except ValueError as exc:        # the MuJoCo run did not reach steady motion
            if isinstance(exc, PipesimError):
                raise
            print(f"pipesim: stability: {exc}", file=sys.stderr)
            return 1
        label = (f"mujoco ({'tyres' if params.tyre_law == 'creep' else 'rigid wheels'})" if r.plant == "mujoco" else
                 ("model (rolling, no slip)" if creep is None else f"model (rolling + creep {args.creep})")
                 if r.plant == "model" else
                 ("kane (3-D dynamics, no slip)" if creep is None else f"kane (3-D dynamics, lateral creep {args.creep})"))
        print(f"plant {label}, params {params.name}, pipe {args.pipe}, gravity {'on' if args.gravity else 'off'}, "
              f"rotor speed {r.omega:.6g} rad/s, alpha {alpha:g} rad")
        if r.plant == "mujoco" and args.gravity:
            x, y, tx, ty = r.extra["offset"]
            print(f"steady motion (found by shooting where gravity acts across the pipe): stator offset "
                  f"({x * 1e3:.3f}, {y * 1e3:.3f}) mm, tilt ({tx * 1e3:.3f}, {ty * 1e3:.3f}) mrad, "
                  f"roll creep {r.extra['roll_drift'] * 1e3:.3g} mrad/s")
        if r.plant == "kane":
            st = r.extra["steady"]
            (x, y), (tx, ty) = st["offset"], st["tilt"]
            print(f"steady motion: stator offset ({x * 1e3:.4f}, {y * 1e3:.4f}) mm, tilt ({tx * 1e3:.4f}, "
                  f"{ty * 1e3:.4f}) mrad, axial speed {st['axial_speed'] * 1e3:.4g} mm/s, roll rate "
                  f"{st['roll_rate'] * 1e3:.3g} mrad/s, T_m {st['T_m']:.4g} N m, legs "
                  + ("within" if st["within_travel"] else "beyond") + " their travel")
        print("exponents [1/s] (growth rate, frequency), fastest growth first:")
        for rate, kind in list(zip(r.rates, r.kinds))[:12]:
            print(f"  {rate.real:+10.4f} {rate.imag:+10.4f}j  {kind}")
        if len(r.rates) > 12:
            print(f"  ... {len(r.rates) - 12} more, all decaying faster")
        if r.plant == "kane":
            import numpy as np

            top = int(np.argmax(r.rates.real))
            shape = ", ".join(f"{lab} {abs(v):.3g} mm at {math.degrees(np.angle(v)):+.0f} deg"
                              for lab, v in r.extra["modes"][top][:5] if abs(v) > 1e-3)
            print(f"mode of the largest growth (positions, scaled to 1 mm): {shape}")
        print(f"largest growth rate: {r.largest_growth:.4g} 1/s ({r.reason})")
        print(r.verdict)
        return 0
    from pipesim.results.store import check_output_files, publish_files, staging_folder

    if args.speed is not None:
        raise ConfigError(f"--speed applies only without --sweep-speed (the sweep's speeds are its A:B:N), got "
                          f"--speed {args.speed!r} with --sweep-speed {args.sweep_speed!r}")
    speeds = parse_sweep(args.sweep_speed)
    out = check_output_files(args.out or "runs/stability", SWEEP_FILES, force=args.force)
    model = args.plant if args.plant != "mujoco" else "model"
    rows = []
    try:
        for w in speeds:
            rows += sweep_speed(params, [w], alpha, plants=("mujoco", model), creep=creep, **common)
    except KeyboardInterrupt:
        tmp = staging_folder(out)
        _write_table(rows, model, tmp / "stability.partial.csv")
        publish_files(tmp, out, force=args.force)
        print(f"pipesim: stability: interrupted after {len(rows)} of {len(speeds)} speeds; the rows computed are "
              f"in {out / 'stability.partial.csv'}", file=sys.stderr)
        return 130
    tmp = staging_folder(out)
    try:
        _write_table(rows, model, tmp / "stability.csv")
        name = "rolling model" if model == "model" else "3-D dynamic model"
        model_label = f"{name} (no slip)" if creep is None else f"{name} + creep {args.creep}"
        _figure(rows, tmp / "stability.png", model_label,
                f"{params.name}, alpha = {alpha:g} rad, pipe {args.pipe}, gravity {'on' if args.gravity else 'off'}")
    except BaseException:
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)
        raise
    publish_files(tmp, out, force=args.force)
    failed = [r for r in rows if "mujoco_error" in r]
    for row in rows:
        mg = row.get("mujoco_growth", float("nan"))
        print(f"speed {row['speed']:8.4g} rad/s: growth mujoco {mg:+9.4f}, model {row.get('model_growth', float('nan')):+9.4f} 1/s")
    print(f"wrote {out / 'stability.csv'} and {out / 'stability.png'}")
    if failed:
        why = "; ".join(f"{r['speed']:g}: {r['mujoco_error']}" for r in failed)
        print(f"{len(failed)} MuJoCo point(s) failed: {why}")
        return 1
    return 0


def _write_table(rows, model: str, path: Path) -> None:
    """``rows`` of :func:`sweep_speed` as the sweep's CSV (the model plant's columns named model_*)."""
    if model != "model":                 # the table's and figure's model columns
        for row in rows:
            for key in ("growth", "frequency", "verdict", "error"):
                if f"{model}_{key}" in row:
                    row[f"model_{key}"] = row.pop(f"{model}_{key}")
    keys = ["speed", "mujoco_speed", "mujoco_growth", "mujoco_frequency", "mujoco_verdict",
            "model_growth", "model_frequency", "model_verdict", "mujoco_error"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow(row)


def _figure(rows, path: Path, model_label: str, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    sp = [r["speed"] for r in rows]
    ax.plot(sp, [r.get("model_growth", float("nan")) for r in rows], "-", label=model_label)
    ax.plot([r.get("mujoco_speed", r["speed"]) for r in rows], [r.get("mujoco_growth", float("nan")) for r in rows],
            "o", label="MuJoCo (Floquet)")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("rotor speed [rad/s]")
    ax.set_ylabel("largest growth rate [1/s]")
    ax.set_title(title, fontsize=9)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
