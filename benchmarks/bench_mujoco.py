"""Throughput of the MuJoCo plant, measured in one run on the same model (prints, asserts nothing).

* bare ``mj_step``: ``mj_step(m, d, n)`` in C on the plant's own model and state, with the native
  wall callback moving the planes (without it the planes would stay behind and cut into the
  robot, which changes the contact solve); if no C compiler is available the planes stay put;
* plant, open loop: :meth:`MujocoPlant.step` with a constant input, for each wall update
  (``native``: C callback inside ``mj_step``, the default where a C compiler exists; ``step``:
  Python before every physics step; ``interval``: Python once per control interval, inaccurate);
* closed loop: ``pipesim.simulate`` running SMC on Eq. 61, Table 3, vertical pipe, Eq. 60 drag at
  4 m/s, 4 s (the issue's scenario), and the same with FL and LQR.

Ratios are physics steps per second of each against bare ``mj_step``; the real-time factor is
simulated time over wall time. Run: ``python benchmarks/bench_mujoco.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from pipesim.params import load_params
from pipesim.plants.mujoco_plant import MujocoPlant


def _best(fn, repeat: int) -> float:
    return min(fn() for _ in range(repeat))


def bare(plant: MujocoPlant, nstep: int) -> float:
    plant.reset(np.array([0.0, 2.0, 0.0, 0.0]))
    plant.data.ctrl[:] = (0.05, 0.0)
    t0 = time.perf_counter()
    mujoco.mj_step(plant.model, plant.data, nstep)
    return time.perf_counter() - t0


def open_loop(plant: MujocoPlant, n_intervals: int) -> float:
    # alpha = 0, rotor spinning up in place: an open-loop run that stays physical for seconds
    # (at alpha > 0 the uncontrolled steering diverges, see pipesim.mujoco_validation)
    plant.reset(np.array([0.0, 2.0, 0.0, 0.0]))
    u = (0.05, 0.0)
    t0 = time.perf_counter()
    for _ in range(n_intervals):
        plant.step(u)
    return time.perf_counter() - t0


def closed_loop(params, controller: str, t_end: float = 4.0, **plant_opts):
    """One ``simulate`` run of the issue's closed-loop scenario; ``(wall time, result, plant)``."""
    from pipesim.controllers import make_controller
    from pipesim.disturbances import make_drag
    from pipesim.dynamics import make_model
    from pipesim.references import make_reference
    from pipesim.simulate import simulate

    drag = make_drag("eq60", params)
    plant = MujocoPlant(params, pipe="vertical", loads=[drag], **plant_opts)
    ctrl = make_controller(controller, model=make_model("corrected", params, pipe="vertical"))
    ref = make_reference("eq61")
    t0 = time.perf_counter()
    res = simulate(plant, ctrl, ref, t_end=t_end)
    return time.perf_counter() - t0, res, plant


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="best of N (default 3)")
    args = ap.parse_args()
    p = load_params("table3")
    plant = MujocoPlant(p, pipe="vertical", check_failures=False)  # wall_update auto: native if possible
    dt = plant.timestep
    nstep = 1000  # 0.5 s: the uncontrolled steering stays near alpha = 0 that long
    t_bare = _best(lambda: bare(plant, nstep), args.repeat)
    sps_bare = nstep / t_bare
    print(f"model: table3 vertical, nq={plant.model.nq} nv={plant.model.nv}, timestep {dt:g} s, "
          f"control_dt {plant.control_dt:g} s ({plant.nstep} substeps)")
    print(f"bare mj_step:                {sps_bare:10.0f} steps/s   real-time factor {sps_bare * dt:7.1f}")
    n_int = nstep // plant.nstep
    for wu in ("native", "step", "interval"):
        try:
            pl = MujocoPlant(p, pipe="vertical", wall_update=wu, check_failures=True)
        except Exception as exc:  # native: no compiler
            print(f"plant open loop ({wu:8s}):   unavailable: {exc}")
            continue
        t = _best(lambda: open_loop(pl, n_int), args.repeat)
        sps = n_int * pl.nstep / t
        print(f"plant open loop ({wu:8s}):   {sps:10.0f} steps/s   ratio {sps / sps_bare:5.2f}   "
              f"real-time factor {sps * dt:7.1f}")
    for ctrl, wu in (("smc", "auto"), ("smc", "step"), ("fl", "auto"), ("lqr", "auto")):
        best = None
        for _ in range(args.repeat):
            wall, res, pl = closed_loop(p, ctrl, wall_update=wu)
            best = wall if best is None else min(best, wall)
        n_steps = round(res.t[-1] / pl.timestep)
        sps = n_steps / best
        print(f"closed loop {ctrl:3s} ({pl.wall_update:6s}):    {sps:10.0f} steps/s   ratio {sps / sps_bare:5.2f}   "
              f"real-time factor {res.t[-1] / best:7.1f}   [{res.summary_line()}]")


if __name__ == "__main__":
    main()
