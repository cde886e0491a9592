"""Throughput of the MuJoCo plant, measured in one run on the same model (prints, asserts nothing).

* bare ``mj_step``: ``mj_step(m, d, n)`` in C on the plant's own model and state (open loop,
  rotor spinning up at alpha = 0 for 0.5 s), with the native wall callback moving the planes
  (without it the planes would stay behind and cut into the robot, which changes the contact
  solve); if no C compiler is available the planes stay put. This is the reference of the ratios;
* plant, open loop: :meth:`MujocoPlant.step` with a constant input, for each wall update
  (``native``: C callback inside ``mj_step``, the default where a C compiler exists; ``step``:
  Python before every physics step; ``interval``: Python once per control interval, inaccurate);
* closed loop: ``pipesim.simulate`` running SMC on Eq. 61, Table 3, vertical pipe, Eq. 60 drag at
  4 m/s, 4 s (the issue's scenario; the whole ``simulate`` call is timed, reset and result
  included), and the same with FL and LQR;
* for context, bare ``mj_step`` on the closed-loop SMC trajectory: every interval of one SMC run
  replayed from its recorded state and inputs (bit for bit the same trajectory), only the
  ``mj_step(m, d, 2)`` calls timed. Its gap to the first line is the physics of that
  trajectory, not Python.

All configurations are built first (the LQR's Riccati design included), then timed in
``--repeat`` interleaved rounds; each figure is the best round. Ratios are physics steps per
second against bare ``mj_step``; the real-time factor is simulated time over wall time.
OpenBLAS is held to one thread: the loop's numpy calls are on vectors of at most 24 entries,
and a BLAS thread pool woken by the LQR design spins for a while and, on a shared 2-core
machine, takes the CPU from the timed runs. Run: ``python benchmarks/bench_mujoco.py [--repeat N]``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from pipesim.params import load_params  # noqa: E402
from pipesim.plants.mujoco_plant import MujocoPlant  # noqa: E402

T_END = 4.0
BARE_STEPS = 1000  # 0.5 s: the uncontrolled steering stays near alpha = 0 that long
OPEN_LOOP_X0 = np.array([0.0, 2.0, 0.0, 0.0])
OPEN_LOOP_U = (0.05, 0.0)


def bare(plant: MujocoPlant, nstep: int = BARE_STEPS) -> float:
    plant.reset(OPEN_LOOP_X0)
    plant.data.ctrl[:] = OPEN_LOOP_U
    t0 = time.perf_counter()
    mujoco.mj_step(plant.model, plant.data, nstep)
    return time.perf_counter() - t0


def open_loop(plant: MujocoPlant, n_intervals: int) -> float:
    # alpha = 0, rotor spinning up in place: an open-loop run that stays physical for seconds
    # (at alpha > 0 the uncontrolled steering diverges, see pipesim.study.validation)
    plant.reset(OPEN_LOOP_X0)
    t0 = time.perf_counter()
    for _ in range(n_intervals):
        plant.step(OPEN_LOOP_U)
    return time.perf_counter() - t0


def closed_loop_setup(params, controller: str, **plant_opts):
    """``(plant, controller, reference)`` of the issue's closed-loop scenario."""
    from pipesim.controllers import make_controller
    from pipesim.loads.laws import make_drag
    from pipesim.dynamics import make_model
    from pipesim.references import make_reference

    drag = make_drag("eq60", params, flow_speed=4.0)
    plant = MujocoPlant(params, pipe="vertical", loads=[drag], **plant_opts)
    ctrl = make_controller(controller, model=make_model("corrected", params, pipe="vertical"))
    return plant, ctrl, make_reference("eq61")


def closed_loop(params, controller: str, t_end: float = T_END, *, setup=None, **plant_opts):
    """One ``simulate`` run of the issue's closed-loop scenario; ``(wall time, result, plant)``."""
    from pipesim.simulate import simulate

    plant, ctrl, ref = setup if setup is not None else closed_loop_setup(params, controller, **plant_opts)
    t0 = time.perf_counter()
    res = simulate(plant, ctrl, ref, t_end=t_end)
    return time.perf_counter() - t0, res, plant


class _Recorder:
    """Delegates to a plant and records, for each interval, MuJoCo's state before the step (with
    ``qacc``, which the native wall callback reads), and the inputs the step applied (controls,
    applied forces, axle friction)."""

    PRE = mujoco.mjtState.mjSTATE_INTEGRATION
    INPUTS = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_QFRC_APPLIED | mujoco.mjtState.mjSTATE_XFRC_APPLIED

    def __init__(self, plant: MujocoPlant):
        self._plant = plant
        self.intervals: list[tuple[np.ndarray, np.ndarray, np.ndarray, float]] = []

    def __getattr__(self, name):
        return getattr(self._plant, name)

    def _get(self, spec) -> np.ndarray:
        m, d = self._plant.model, self._plant.data
        out = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, out, spec)
        return out

    def step(self, u) -> None:
        pre, qacc = self._get(self.PRE), self._plant.data.qacc.copy()
        self._plant.step(u)
        fl = float(self._plant.model.dof_frictionloss[self._plant.idx.rotor_dof])
        self.intervals.append((pre, qacc, self._get(self.INPUTS), fl))


def replay(plant: MujocoPlant, intervals) -> float:
    """Seconds spent in ``mj_step(m, d, nstep)`` replaying ``intervals`` (recorded by :class:`_Recorder`)."""
    m, d, r, n = plant.model, plant.data, plant.idx.rotor_dof, plant.nstep
    pc = time.perf_counter
    total = 0.0
    for pre, qacc, inputs, fl in intervals:
        mujoco.mj_setState(m, d, pre, _Recorder.PRE)
        d.qacc[:] = qacc
        mujoco.mj_setState(m, d, inputs, _Recorder.INPUTS)
        m.dof_frictionloss[r] = fl
        t0 = pc()
        mujoco.mj_step(m, d, n)
        total += pc() - t0
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="interleaved rounds, best of N (default 5)")
    args = ap.parse_args()
    p = load_params("table3")
    plant = MujocoPlant(p, pipe="vertical", check_failures=False)  # wall_update auto: native if possible
    dt = plant.timestep
    n_int = BARE_STEPS // plant.nstep

    open_plants = {}
    for wu in ("native", "step", "interval"):
        try:
            open_plants[wu] = MujocoPlant(p, pipe="vertical", wall_update=wu, check_failures=True)
        except Exception as exc:  # native: no compiler
            open_plants[wu] = exc
    configs = {(c, wu): closed_loop_setup(p, c, wall_update=wu)
               for c, wu in (("smc", "auto"), ("smc", "step"), ("fl", "auto"), ("lqr", "auto"))}

    # the SMC trajectory, recorded once (untimed) for the replay
    smc_plant, smc_ctrl, smc_ref = configs[("smc", "auto")]
    rec = _Recorder(smc_plant)
    closed_loop(p, "smc", setup=(rec, smc_ctrl, smc_ref))

    best: dict = {}
    results: dict = {}

    def keep(key, seconds):
        best[key] = min(best.get(key, np.inf), seconds)

    for _ in range(args.repeat):
        keep("bare", bare(plant))
        for wu, pl in open_plants.items():
            if isinstance(pl, MujocoPlant):
                keep(("open", wu), open_loop(pl, n_int))
        for key, setup in configs.items():
            wall, res, _ = closed_loop(p, key[0], setup=setup)
            keep(key, wall)
            results[key] = res
        keep("replay", replay(smc_plant, rec.intervals))

    sps_bare = BARE_STEPS / best["bare"]
    print(f"model: table3 vertical, nq={plant.model.nq} nv={plant.model.nv}, timestep {dt:g} s, "
          f"control_dt {plant.control_dt:g} s ({plant.nstep} substeps); best of {args.repeat} interleaved rounds")
    print(f"bare mj_step:                    {sps_bare:10.0f} steps/s   ratio  1.00   real-time factor {sps_bare * dt:6.1f}")
    for wu, pl in open_plants.items():
        if not isinstance(pl, MujocoPlant):
            print(f"plant open loop ({wu:8s}):       unavailable: {pl}")
            continue
        sps = n_int * pl.nstep / best[("open", wu)]
        print(f"plant open loop ({wu:8s}):       {sps:10.0f} steps/s   ratio {sps / sps_bare:5.2f}   "
              f"real-time factor {sps * dt:6.1f}")
    for key in configs:
        res, pl = results[key], configs[key][0]
        n_steps = round((res.t[-1] - res.t[0]) / pl.timestep)
        sps = n_steps / best[key]
        print(f"closed loop {key[0]:3s} ({pl.wall_update:6s}):        {sps:10.0f} steps/s   ratio {sps / sps_bare:5.2f}   "
              f"real-time factor {sps * dt:6.1f}   [{res.summary_line()}]")
    sps = len(rec.intervals) * smc_plant.nstep / best["replay"]
    print(f"bare mj_step on the SMC trajectory: {sps:7.0f} steps/s   ratio {sps / sps_bare:5.2f}   "
          f"real-time factor {sps * dt:6.1f}   (replayed interval by interval, only mj_step timed)")


if __name__ == "__main__":
    main()
