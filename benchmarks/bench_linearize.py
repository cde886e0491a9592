"""Cost of ``pipesim linearize`` (the MuJoCo plant's A, B about steady screw motion) per operating point.

For each operating point: the best of ``--repeat`` wall times of
:func:`pipesim.stability.linearize.linearize` (vertical pipe, gravity on), split into building
the two plants and settling the held screw motion, the one-step differences (``1 + 2 (2 nv +
2)`` = 97 physics steps, each with its wall planes placed on the perturbed state) and the
reduction (Schur form, projector); then bare ``mj_step`` on the same model for the same number of
steps (the differences and the settle; best of ten times as many repeats: a few ms), and the ratio. The analytic model's linearisation is
timed alongside.

Run: ``python benchmarks/bench_linearize.py [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import time

import mujoco

from pipesim.params import load_params
from pipesim.plants.mujoco_plant import MujocoPlant
from pipesim.stability.linearize import linearize

POINTS = (("table3", 1.0, 0.2), ("table3", 5.0, 0.3), ("table3", 10.0, 0.3), ("table1", 1.0, 0.2))


def bare_steps(params, n: int, repeat: int) -> float:
    """Best wall time of ``n`` bare ``mj_step`` calls on the plant's model (walls by the native callback)."""
    pl = MujocoPlant(params, pipe="vertical", check_failures=False)
    pl.reset([0.0, 1.0, 0.2, 0.0])
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(pl.model, pl.data)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    linearize(load_params("table3"), 1.0, 0.2)          # imports, native callback, caches
    for name, speed, alpha in POINTS:
        p = load_params(name)
        runs = [linearize(p, speed, alpha) for _ in range(args.repeat)]
        best = min(runs, key=lambda r: r.seconds)
        tm = best.timing
        t_model = min(linearize(p, speed, alpha, plant="model").seconds for _ in range(args.repeat))
        nd, ns = tm["difference_steps"], tm["settle_steps"]
        bare_d, bare_s = bare_steps(p, nd, 10 * args.repeat), bare_steps(p, ns, 10 * args.repeat)
        print(f"{name} {speed:g} rad/s alpha {alpha:g}: {best.seconds:.3f} s per point "
              f"(plants + settle {tm['build_and_settle']:.3f} s [{ns} steps], differences {tm['differences']:.4f} s "
              f"[{nd} steps], reduction {tm['reduction']:.4f} s); bare mj_step x {nd}: {bare_d:.4f} s "
              f"(differences / bare {tm['differences'] / bare_d:.2f}), x {ns}: {bare_s:.3f} s; "
              f"analytic model {1e3 * t_model:.2f} ms")


if __name__ == "__main__":
    main()
