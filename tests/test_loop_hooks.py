"""The loop's hooks: wall-time limit (also inside continuous-feedback stages), progress, observers, Ctrl-C."""

from __future__ import annotations

import time

import numpy as np
import pytest

from pipesim import load_params
from pipesim.controllers import make_controller
from pipesim.dynamics import make_model
from pipesim.errors import ConfigError, RunStopped
from pipesim.plants import make_plant
from pipesim.references import eq50_reference
from pipesim.simulate import INTERRUPTED_CAUSE, WALL_LIMIT_CAUSE, simulate, simulate_batch


def _setup():
    p = load_params("table1")
    return make_plant("analytic", p), make_controller("smc", model=make_model("corrected", p)), eq50_reference()


class _Slow:
    """A controller that sleeps ``pause`` s at every call, around a real one."""

    def __init__(self, inner, pause):
        self._inner, self._pause, self.calls = inner, pause, 0

    def __getattr__(self, name):
        return getattr(self._inner, name)

    def call_scalar(self, t, x, r):
        self.calls += 1
        time.sleep(self._pause)
        return self._inner.call_scalar(t, x, r)


def test_wall_limit_stops_the_run_and_keeps_its_rows():
    plant, ctrl, ref = _setup()
    slow = _Slow(ctrl, 0.002)
    res = simulate(plant, slow, ref, t_end=1.0, wall_limit=0.05)
    assert res.status == "failed" and res.failure_cause == WALL_LIMIT_CAUSE
    # 0.05 s of 2 ms calls: about 25 instants; the bound leaves room for a slow machine
    assert 2 <= len(res.t) < 1001 and res.failure_time == pytest.approx(res.t[-1])
    assert np.all(np.isfinite(res.x)) and res.manifest["wall_limit_s"] == 0.05


def test_wall_limit_acts_inside_the_integrator_stages_of_continuous_feedback():
    # continuous hold: the controller runs at each RK4 stage of an interval (at least 16: 4 stages
    # of 4 or more substeps); at 20 ms a call the first interval alone takes 0.32 s or more, so a limit of 0.05 s must stop the run
    # inside it (one row kept, failure time within the first interval), not after it
    plant, ctrl, ref = _setup()
    slow = _Slow(ctrl, 0.02)
    res = simulate(plant, slow, ref, t_end=0.1, hold="continuous", wall_limit=0.05)
    assert res.failure_cause == WALL_LIMIT_CAUSE
    assert len(res.t) == 1 and 0.0 <= res.failure_time < plant.control_dt
    assert slow.calls < 16


def test_bad_hook_arguments_name_the_argument():
    plant, ctrl, ref = _setup()
    for kw, match in ((dict(wall_limit=-1.0), "wall_limit must be"), (dict(wall_limit="10"), "wall_limit must be"),
                      (dict(progress="yes"), "progress must be"), (dict(observers=[1]), "observers must be")):
        with pytest.raises(ConfigError, match=match):
            simulate(plant, ctrl, ref, t_end=0.01, **kw)


def test_observers_see_every_control_instant_with_the_plant():
    plant, ctrl, ref = _setup()
    seen = []
    res = simulate(plant, ctrl, ref, t_end=0.05, observers=[lambda t, pl: seen.append((t, pl.t, pl.state[2]))])
    assert [s[0] for s in seen] == res.t.tolist()
    # the observer is called after the instant's row is recorded, with the plant at that instant
    np.testing.assert_array_equal([s[1] for s in seen], res.t)
    np.testing.assert_array_equal([s[2] for s in seen], res.x[:, 2])


def test_progress_callable_is_called_at_a_modest_rate_and_at_the_end():
    plant, ctrl, ref = _setup()
    calls = []
    res = simulate(plant, ctrl, ref, t_end=1.0, progress=lambda t, t_end: calls.append((t, t_end)))
    assert res.ok and calls[-1] == (1.0, 1.0)
    assert all(b[0] >= a[0] for a, b in zip(calls, calls[1:]))
    # at most one report per PROGRESS_PERIOD (0.1 s) of wall time, plus the first and the last
    assert len(calls) <= 2 + res.wall_time / 0.1 + 1


def test_progress_bar_once_the_run_takes_a_second(capsys):
    plant, ctrl, ref = _setup()
    res = simulate(plant, ctrl, ref, t_end=0.2, progress=True)
    assert res.ok and "s simulated" not in capsys.readouterr().err     # a short run shows no bar
    res = simulate(plant, _Slow(ctrl, 0.02), ref, t_end=0.07, progress=True)    # 71 x 20 ms: 1.4 s
    assert res.ok
    assert "s simulated" in capsys.readouterr().err


def test_keyboard_interrupt_ends_the_run_as_interrupted_with_its_rows():
    plant, ctrl, ref = _setup()

    def ctrl_c(t, _plant):
        if t >= 0.0495:
            raise KeyboardInterrupt
    res = simulate(plant, ctrl, ref, t_end=1.0, observers=[ctrl_c])
    assert res.status == "interrupted" and res.interrupted and not res.ok
    assert res.failure_cause == INTERRUPTED_CAUSE
    assert res.t[-1] == pytest.approx(0.05) and len(res.t) == 51
    assert res.x.shape == (51, 4) and res.u.shape == (51, 2) and len(res.channels["z"]) == 51
    assert "INTERRUPTED at t = 0.05" in res.summary_line()


def test_keyboard_interrupt_inside_a_plant_step_keeps_the_complete_rows():
    plant, ctrl, ref = _setup()
    step = plant.step
    count = [0]

    def interrupted_step(u):
        count[0] += 1
        if count[0] == 10:
            raise KeyboardInterrupt
        step(u)
    plant.step = interrupted_step
    res = simulate(plant, ctrl, ref, t_end=1.0)
    assert res.status == "interrupted" and len(res.t) == 10 and res.failure_time == pytest.approx(res.t[-1])


def test_batch_hooks_and_interrupt():
    p = load_params("table1")
    plant = make_plant("analytic", p)
    ctrl = make_controller("smc", model=make_model("corrected", p))
    x0 = np.zeros((3, 4))
    seen = []

    def obs(t, pl):
        seen.append(t)
        if len(seen) == 20:
            raise KeyboardInterrupt
    b = simulate_batch(plant, ctrl, eq50_reference(), t_end=0.1, x0=x0, observers=[obs])
    assert b.status == "interrupted" and len(b.t) == 20 and b.x.shape == (20, 3, 4)
    b = simulate_batch(plant, ctrl, eq50_reference(), t_end=0.1, x0=x0, wall_limit=0.0)
    assert b.failure_cause == WALL_LIMIT_CAUSE and len(b.t) == 1


def test_keyboard_interrupt_while_a_stop_is_recorded_is_still_an_interrupted_run():
    """Ctrl-C that lands in the loop's handling of a stop event (the extra row it records) ends the
    run as interrupted with its rows, as anywhere else in the loop, rather than escaping."""
    plant, ctrl, ref = _setup()
    step, law = plant.step, ctrl.call_scalar
    calls = [0]

    def stopping_step(u):
        step(u)
        calls[0] += 1
        if calls[0] == 10:
            raise RunStopped("t = 0.01 s: stop", time=0.01, kind="leg_travel")

    def law_then_ctrl_c(t, x, r):
        if calls[0] >= 10:
            raise KeyboardInterrupt
        return law(t, x, r)
    plant.step = stopping_step
    ctrl.call_scalar = law_then_ctrl_c
    res = simulate(plant, ctrl, ref, t_end=1.0)
    assert res.status == "interrupted" and res.failure_cause == INTERRUPTED_CAUSE
    assert len(res.t) == 10 and res.x.shape == (10, 4)
