"""Throughput of the MuJoCo plant against bare ``mj_step`` on the same work (prints, asserts nothing).

Every configuration is compared with bare ``mj_step`` replaying its own trajectory:

* configurations (Table 3, vertical pipe, native wall callback where a C compiler exists):
  ``open loop``: :meth:`MujocoPlant.step` with a constant input from a spinning rotor at
  ``alpha = 0``, 0.5 s (the uncontrolled steering stays near 0 that long); ``smc``, ``fl``, ``lqr``:
  ``pipesim.simulate`` on Eq. 61 with Eq. 60 drag at 4 m/s, 4 s (the whole call is timed: reset
  with its leg settle, loop and result; the loop alone is printed beside it);
* its replay: one untimed run records the MuJoCo state at the first control interval and, for
  every interval, the inputs the plant applied (the two ``ctrl``, the loads' ``xfrc_applied`` on
  the stator and ``qfrc_applied`` on the rotor and steering input, the axle friction
  ``dof_frictionloss``). The replay restores that state and, interval by interval, writes those
  six numbers and calls ``mj_step(m, d, nstep)`` with the same native wall callback; only the
  ``mj_step`` calls are counted (the loop timed with and without them). The replay reproduces the run's trajectory bit for bit (checked
  on the final ``qpos``/``qvel`` and printed), so the ratio compares like with like: what the
  plant, the controller and the runner cost on top of the physics of that very trajectory;
* its floor (closed loops): the replay with the configuration's controller law also evaluated every
  interval on the recorded state and reference sample (output dropped, the recorded inputs drive):
  what any loop that calls this Python controller every interval costs at the least, the caches
  left as the controller leaves them. Replay over floor is the ceiling of the closed-loop ratio.

All configurations are built first (the LQR's Riccati design included), then timed in
``--repeat`` interleaved rounds (each round: every configuration, then every replay); each figure
is the best round, by default in this process's CPU time (``--clock wall`` for the wall clock:
on a shared machine it also counts other users' turns). Ratio = physics steps per second of the
configuration over its replay's; the real-time factor is simulated time over that time.
``--opcodes`` instead counts the Python bytecodes each closed loop executes per control
interval, by function (a deterministic count: the same on every machine, unlike the times).
``--breakdown`` also times the SMC run with each piece of its per-interval Python stubbed
(controller, failure checks, axle friction, loads, channel recording) and prints what each costs,
and once with the plant's four pieces stubbed together (the most that moving them into C could win). For context, bare ``mj_step`` on the robot
spinning at ``alpha = 0`` (the former reference) is printed first. OpenBLAS is held to one
thread: the loop's numpy calls are on vectors of at most 24 entries, and a BLAS thread pool woken
by the LQR design spins for a while and, on a shared 2-core machine, takes the CPU from the timed
runs. Run: ``python benchmarks/bench_mujoco.py [--repeat N] [--clock cpu|wall] [--breakdown] [--opcodes]``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import time  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from pipesim.params import load_params, with_overrides  # noqa: E402
from pipesim.plants.mujoco_plant import MujocoPlant  # noqa: E402

T_END = 4.0
T_OPEN = 0.5    # the uncontrolled steering stays near alpha = 0 that long (it diverges by 0.7 s)
OPEN_LOOP_X0 = np.array([0.0, 2.0, 0.0, 0.0])
OPEN_LOOP_U = (0.05, 0.0)
CONFIGS = ("open loop", "smc", "fl", "lqr")
#: The closed loops again with the wheels on tyres (pipesim.tyres: urethane on the steel pipe).
TYRE = {"tyre_law": "creep", "wheel_material": "urethane"}


class _Recorder:
    """Delegates to a plant and records MuJoCo's state before its first step (with ``qacc``, which
    the native wall callback reads) and, after every step, the inputs that step applied: the two
    controls, the axial force on the stator, the generalized forces on the rotor and steering
    input, and the axle friction."""

    PRE = mujoco.mjtState.mjSTATE_INTEGRATION

    def __init__(self, plant: MujocoPlant):
        self._plant = plant
        self.start: tuple[np.ndarray, np.ndarray] | None = None
        self.inputs: list[tuple[float, ...]] = []
        self.states: list[tuple[float, float, float, float, float]] = []   # (t, x) at each interval's start
        ix = plant.idx
        self.where = (plant.plugin.stator_body, ix.rotor_dof, ix.input_dof)

    def __getattr__(self, name):
        return getattr(self._plant, name)

    def step(self, u) -> None:
        m, d = self._plant.model, self._plant.data
        if self.start is None:
            pre = np.empty(mujoco.mj_stateSize(m, self.PRE))
            mujoco.mj_getState(m, d, pre, self.PRE)
            # sensordata too: a tyre's law reads the last step's contact forces from it (not state)
            self.start = (pre, d.qacc.copy(), d.sensordata.copy())
        self.states.append((float(d.time), *self._plant.state_tuple()))
        self._plant.step(u)
        body, rotor, inp = self.where
        self.inputs.append((float(d.ctrl[0]), float(d.ctrl[1]), float(d.xfrc_applied[body, 2]),
                            float(d.qfrc_applied[rotor]), float(d.qfrc_applied[inp]),
                            float(m.dof_frictionloss[rotor])))


def _no_step(m, d, n) -> None:
    """Stands in for ``mj_step`` when timing the replay loop's own cost."""


def replay(plant: MujocoPlant, rec: _Recorder, clock, law=None, reference=None) -> tuple[float, np.ndarray]:
    """Seconds of ``mj_step(m, d, nstep)`` replaying ``rec``, and the final ``(qpos, qvel)``.

    The loop (write the interval's six inputs, step) is timed as a whole, not call by call (a
    clock read costs as much on a loaded machine as it measures), then once more with the
    physics left out; the difference is the ``mj_step`` calls alone.

    With ``law`` (a controller's ``call_scalar``) and its ``reference``, every interval also
    evaluates the law on the recorded state and reference sample (its output is dropped: the
    recorded inputs drive), and the physics is left out only of the second loop: the seconds are
    then the physics plus the controller, with the caches as a controller in the loop leaves them
    -- the least any closed loop with that Python controller costs (the floor).
    """
    m, d, n = plant.model, plant.data, plant.nstep
    body, rotor, inp = rec.where
    pre, qacc, sensordata = rec.start
    ctrl, xfrc, qfrc, fl = (memoryview(a) for a in (d.ctrl, d.xfrc_applied.reshape(-1), d.qfrc_applied,
                                                   m.dof_frictionloss))
    xa = 6 * body + 2
    if law is None:
        def law(t, x, r):
            return None
    refs = reference.sample(np.array([s[0] for s in rec.states])).tolist() if reference is not None \
        else [None] * len(rec.states)
    rows = [(inp_, s[0], s[1:], r) for inp_, s, r in zip(rec.inputs, rec.states, refs)]
    totals = []
    for step, lw in ((mujoco.mj_step, law), (_no_step, _no_law)):
        mujoco.mj_setState(m, d, pre, _Recorder.PRE)
        d.qacc[:] = qacc
        d.sensordata[:] = sensordata
        t0 = clock()
        for (c0, c1, fz, q_phi, q_alpha, f), t, x, r in rows:
            lw(t, x, r)
            ctrl[0] = c0
            ctrl[1] = c1
            xfrc[xa] = fz
            qfrc[rotor] = q_phi
            qfrc[inp] = q_alpha
            fl[rotor] = f
            step(m, d, n)
        totals.append(clock() - t0)
        if step is mujoco.mj_step:
            final = np.concatenate([d.qpos, d.qvel])
    return totals[0] - totals[1], final


def _no_law(t, x, r) -> None:
    """Stands in for the controller in the replay's bookkeeping loop."""


def bare_at_rest(plant: MujocoPlant, clock, nstep: int = 1000) -> float:
    """Seconds of ``mj_step(m, d, nstep)`` from the open-loop start (the former reference)."""
    plant.reset(OPEN_LOOP_X0)
    plant.data.ctrl[:] = OPEN_LOOP_U
    t0 = clock()
    mujoco.mj_step(plant.model, plant.data, nstep)
    return clock() - t0


def closed_loop_setup(params, controller: str, **plant_opts):
    """``(plant, controller, reference)`` of the closed-loop scenario."""
    from pipesim.controllers import make_controller
    from pipesim.dynamics import make_model
    from pipesim.loads.laws import make_drag
    from pipesim.references import make_reference

    drag = make_drag("eq60", params, flow_speed=4.0)
    plant = MujocoPlant(params, pipe="vertical", loads=[drag], **plant_opts)
    ctrl = make_controller(controller, model=make_model("corrected", params, pipe="vertical"))
    return plant, ctrl, make_reference("eq61")


def run_config(name: str, setup, clock=time.perf_counter, t_end: float = T_END):
    """One timed run: ``(seconds of the whole run, of its loop, result or None, final (qpos, qvel))``.

    The loop of a closed-loop run is its ``Result.wall_time`` (wall clock, whatever ``clock``).
    """
    plant, ctrl, ref = setup
    from pipesim.simulate import simulate

    if name == "open loop":
        t0 = clock()
        plant.reset(OPEN_LOOP_X0)
        t1 = clock()
        for _ in range(round(min(t_end, T_OPEN) / plant.control_dt)):
            plant.step(OPEN_LOOP_U)
        t2 = clock()
        res = None
        wall, loop = t2 - t0, t2 - t1
    else:
        t0 = clock()
        res = simulate(plant, ctrl, ref, t_end=t_end)
        wall, loop = clock() - t0, res.wall_time
    d = plant.data
    return wall, loop, res, np.concatenate([d.qpos, d.qvel])


class _Stubbed:
    """Context manager: the SMC configuration with one piece of its per-interval Python replaced by
    the cheapest stand-in, so that the run's time less the stubbed run's is that piece's cost
    (with the caches as cold as the loop leaves them). The stand-ins change the trajectory a
    little (held friction, no drag) or not at all (inputs replayed, checks or channels off)."""

    PIECES = ("controller", "failure checks", "axle friction", "loads", "channel recording")

    def __init__(self, piece: str, setup, inputs):
        self.piece, (self.plant, self.ctrl, _) = piece, setup
        self.inputs = inputs

    def __enter__(self):
        plant, piece = self.plant, self.piece
        if piece == "controller":           # the run's own inputs, in order
            nxt = iter(self.inputs).__next__
            self.ctrl.call_scalar = lambda t, x, r: nxt()
        elif piece == "failure checks":
            plant.check_failures = False
        elif piece == "axle friction":
            plant._set_friction = lambda alpha: None
        elif piece == "loads":
            plant.plugin.apply = lambda data, t, x, z_dot: 0.0
        elif piece == "channel recording":
            class Bare:      # the runner's recorder interface without the raw copies
                units: dict = {}
                sample = plant.sample

                def channels(self, *args):
                    return {}
            plant.recorder = Bare
            plant.events = lambda t, channels: []   # the events read the recorded channels
        return self

    def __exit__(self, *exc):
        import functools
        import math

        self.ctrl.call_scalar = functools.partial(self.ctrl._law, math)
        self.plant.check_failures = True
        for obj, attr in ((self.plant, "_set_friction"), (self.plant.plugin, "apply"), (self.plant, "recorder"),
                          (self.plant, "events")):
            obj.__dict__.pop(attr, None)


def bytecodes_per_interval(setup, t_short: float = 0.5, t_long: float = 1.5) -> dict[str, float]:
    """Python bytecodes executed per control interval of a closed loop, by function (a count, the
    same on every machine): a run of ``t_long`` less a run of ``t_short`` (which cancels the fixed
    costs), traced opcode by opcode, divided by the intervals between them."""
    import sys
    from collections import Counter

    plant, ctrl, ref = setup
    from pipesim.simulate import simulate

    counts: Counter = Counter()

    def local(frame, event, arg):
        if event == "opcode":
            co = frame.f_code
            counts[f"{co.co_filename.rsplit('/', 1)[-1]}:{co.co_name}"] += 1
        return local

    def tracer(frame, event, arg):
        frame.f_trace_opcodes, frame.f_trace_lines = True, False
        return local

    def run(t_end):
        counts.clear()
        sys.settrace(tracer)
        try:
            simulate(plant, ctrl, ref, t_end=t_end)
        finally:
            sys.settrace(None)
        return dict(counts)

    short, long_ = run(t_short), run(t_long)
    n = round((t_long - t_short) / plant.control_dt)
    per = {k: (long_.get(k, 0) - short.get(k, 0)) / n for k in set(short) | set(long_)}
    return {k: v for k, v in sorted(per.items(), key=lambda kv: -kv[1]) if abs(v) >= 0.5}


#: the pieces of the plant's own per-interval Python (not the controller's, not the runner's)
_PLANT_PIECES = ("failure checks", "axle friction", "loads", "channel recording")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="interleaved rounds, best of N (default 5)")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                    help="cpu: this process's CPU time (default; on a shared machine the wall clock also "
                         "counts the other users' turns); wall: perf_counter")
    ap.add_argument("--breakdown", action="store_true",
                    help="also time the SMC run with each piece of its per-interval Python stubbed")
    ap.add_argument("--opcodes", action="store_true",
                    help="only count the Python bytecodes per control interval of each closed loop, by "
                         "function (no timing: the same on every machine)")
    args = ap.parse_args()
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    p = load_params("table3")
    if args.opcodes:
        for c in CONFIGS[1:]:
            per = bytecodes_per_interval(closed_loop_setup(p, c))
            print(f"{c}: {sum(per.values()):.0f} Python bytecodes per control interval")
            for k, v in per.items():
                print(f"  {v:7.1f}  {k}")
        return
    setups = {"open loop": (MujocoPlant(p, pipe="vertical"), None, None)}
    setups.update({c: closed_loop_setup(p, c) for c in CONFIGS[1:]})
    p_tyre = with_overrides(p, TYRE)
    setups.update({f"{c} tyre": closed_loop_setup(p_tyre, c) for c in CONFIGS[1:]})
    rest = MujocoPlant(p, pipe="vertical", check_failures=False)

    # each configuration's trajectory, recorded once (untimed)
    recs = {}
    for name, (plant, ctrl, ref) in setups.items():
        recs[name] = _Recorder(plant)
        run_config(name, (recs[name], ctrl, ref))

    best: dict = {}
    results, same = {}, {}

    def keep(key, seconds):
        best[key] = min(best.get(key, np.inf), seconds)

    for _ in range(args.repeat):
        keep("rest", bare_at_rest(rest, clock))
        for name, setup in setups.items():
            wall, _, res, final = run_config(name, setup, clock)
            keep((name, "wall"), wall)
            results[name] = (res, final)
            # the run's fixed costs (reset with its leg settle, checks, result assembly): a run of
            # two control intervals, less its two intervals at the replay's pace
            keep((name, "fixed"), run_config(name, setup, clock, t_end=2 * setup[0].control_dt)[0])
        if args.breakdown:
            inputs = [tuple(u) for u in results["smc"][0].u.tolist()]
            for piece in _Stubbed.PIECES:
                with _Stubbed(piece, setups["smc"], inputs):
                    keep(("smc", piece), run_config("smc", setups["smc"], clock)[0])
            with contextlib.ExitStack() as stack:   # the plant's own pieces all free at once
                for piece in _PLANT_PIECES:
                    stack.enter_context(_Stubbed(piece, setups["smc"], inputs))
                keep(("smc", "plant pieces"), run_config("smc", setups["smc"], clock)[0])
        for name, setup in setups.items():
            seconds, final = replay(setup[0], recs[name], clock)
            keep((name, "replay"), seconds)
            if setup[1] is not None:   # the floor: the replay with the controller evaluated every interval
                keep((name, "floor"), replay(setup[0], recs[name], clock, law=setup[1].call_scalar,
                                             reference=setup[2])[0])
            same[name] = bool(np.array_equal(final, results[name][1]))

    plant0 = setups["open loop"][0]
    dt, nstep = plant0.timestep, plant0.nstep
    sps_rest = 1000 / best["rest"]
    print(f"model: table3 vertical, nq={plant0.model.nq} nv={plant0.model.nv}, timestep {dt:g} s, control_dt "
          f"{plant0.control_dt:g} s ({nstep} substeps), wall update {plant0.wall_update}; best of {args.repeat} "
          f"interleaved rounds, {args.clock} clock")
    print(f"context: bare mj_step on the robot spinning at alpha = 0: {sps_rest:7.0f} steps/s "
          f"(real-time factor {sps_rest * dt:5.1f})")
    print(f"{'configuration':12s} {'replay steps/s':>14s} {'run steps/s':>12s} {'ratio':>6s} {'loop ratio':>10s} "
          f"{'real-time':>10s} {'extra/interval':>15s} {'fixed':>8s} {'floor ratio':>11s}  same trajectory")
    for name in setups:
        n_int = len(recs[name].inputs)
        steps = n_int * nstep
        rep, run = best[(name, "replay")], best[(name, "wall")]
        fixed = best[(name, "fixed")] - 2 * rep / n_int
        sps_rep, sps_run = steps / rep, steps / run
        extra_us = (run - rep) / n_int * 1e6
        floor = f"{rep / best[(name, 'floor')]:11.2f}" if (name, "floor") in best else f"{'-':>11s}"
        print(f"{name:12s} {sps_rep:14.0f} {sps_run:12.0f} {rep / run:6.2f} {rep / (run - fixed):10.2f} "
              f"{sps_run * dt:10.1f} {extra_us:12.1f} us {fixed * 1e3:5.1f} ms {floor}  {'yes' if same[name] else 'NO'}")
    print("  ratio: replay time over run time (the whole run: reset with its leg settle, loop, result); loop ratio: "
          "the same without the run's fixed costs (fixed: a run of two intervals less their physics); "
          "extra/interval: (run - replay) per control interval, fixed costs included; floor ratio: replay over the "
          "replay with the controller's law evaluated on the recorded states (the ceiling of any loop that calls "
          "this Python controller every interval)")
    for name in CONFIGS[1:]:
        print(f"  {name}: {results[name][0].summary_line()}")
        print(f"  {name} tyre: {results[name + ' tyre'][0].summary_line()}")
    print("tyres against MuJoCo's rigid friction (urethane tread; the trajectories differ, so per physics step "
          "of each run's own trajectory):")
    for name in CONFIGS[1:]:
        per = {k: best[(k, "wall")] / (len(recs[k].inputs) * nstep) for k in (name, name + " tyre")}
        rep = {k: best[(k, "replay")] / (len(recs[k].inputs) * nstep) for k in (name, name + " tyre")}
        print(f"  {name}: run {per[name + ' tyre'] * 1e6:.2f} against {per[name] * 1e6:.2f} us per step, "
              f"tyre/rigid {per[name + ' tyre'] / per[name]:.3f}; bare mj_step replay "
              f"{rep[name + ' tyre'] / rep[name]:.3f}")
    if args.breakdown:
        n_int = len(recs["smc"].inputs)
        run = best[("smc", "wall")]
        parts = {piece: (run - best[("smc", piece)]) / n_int * 1e6 for piece in _Stubbed.PIECES}
        fixed = (best[("smc", "fixed")] - 2 * best[("smc", "replay")] / n_int) / n_int * 1e6
        total = (run - best[("smc", "replay")]) / n_int * 1e6
        print(f"smc, where the {total:.1f} us per interval beyond its replay go (run less the run with the piece "
              "stubbed):")
        for piece, us in parts.items():
            print(f"  {piece:18s} {us:5.2f} us")
        print(f"  {'fixed costs':18s} {fixed:5.2f} us (reset with its 30 ms leg settle, checks, result assembly)")
        rest = total - fixed - sum(parts.values())
        print(f"  {'the rest':18s} {rest:5.2f} us (runner loop and its recording, "
              "reading the state, the plant's step around mj_step)")
        if min(rest, *parts.values()) < 0:
            print("  (a negative figure: the pieces' costs are not additive, each one stubbed also frees cache for "
                  "the others, and each is a difference of two short runs; read them as rough sizes)")
        free = best[("smc", "plant pieces")]
        print(f"with {', '.join(_PLANT_PIECES)} all stubbed at once (what moving them out of Python, into C, could "
              f"win at most): ratio {best[('smc', 'replay')] / free:.2f}, {(free - best[('smc', 'replay')]) / n_int * 1e6:.1f} "
              "us per interval beyond the replay")


if __name__ == "__main__":
    main()
