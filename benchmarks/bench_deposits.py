"""Closed-loop MuJoCo throughput with 20 wall deposits against none (Table 3, SMC, vertical).

The deposits (caps, boxes and ellipsoids, 2 mm high) lie between z = 0.35 and 1.87 m, ahead of
the robot's 1 s climb at 5 rad/s and alpha 0.4 (rotor wheels from z = 0.12 to 0.35 m): they are
in the scene but near no wheel, so what they cost is MuJoCo's broad phase. Best of
``--repeat`` CPU times (``time.process_time``) per case; prints the throughput ratio.

Run: ``python benchmarks/bench_deposits.py [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pipesim.controllers import make_controller
from pipesim.dynamics import make_model
from pipesim.params import load_params
from pipesim.plants.mujoco_plant import MujocoPlant
from pipesim.references import PolynomialReference
from pipesim.simulate import simulate

SHAPES = ("cap", "box", "ellipsoid")


def deposits(n: int = 20) -> list[dict]:
    return [{"z": 0.35 + 0.08 * i, "angle": (0.7 * i) % 6.28, "height": 0.002, "length": 0.02, "width": 0.2,
             "shape": SHAPES[i % 3]} for i in range(n)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    p = load_params("table3")
    best = {}
    for name, pipe in (("none", "vertical"), ("20 deposits", {"inclination": "vertical", "deposits": deposits()})):
        plant = MujocoPlant(p, pipe=pipe)
        smc = make_controller("smc", model=make_model("corrected", p))
        ref = PolynomialReference(phi=(5.0, 0.0), alpha=(0.4,))
        times = []
        for _ in range(args.repeat):
            t0 = time.process_time()
            res = simulate(plant, smc, ref, t_end=1.0, x0=np.array([0.0, 5.0, 0.4, 0.0]))
            times.append(time.process_time() - t0)
            if not res.ok:
                raise SystemExit(f"{name}: {res.failure_message}")
        best[name] = min(times)
        print(f"{name}: {1e3 * best[name]:.1f} ms CPU for 1000 control intervals (best of {args.repeat})")
    print(f"throughput with 20 deposits / without: {best['none'] / best['20 deposits']:.3f}")


if __name__ == "__main__":
    main()
