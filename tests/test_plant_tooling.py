"""The MuJoCo plant's tooling: the native wall update against extra mj_forward calls, the failure
time after MuJoCo's automatic reset, and the first physical cause of a failure."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from pipesim.controllers import SteeringHold
from pipesim.errors import SimulationFailure
from pipesim.loads.laws import SinDisturbance
from pipesim.params import load_params
from pipesim.plants.mujoco_plant import MujocoPlant
from pipesim.study import validation as mv

pytestmark = pytest.mark.mujoco

T1, T3 = load_params("table1"), load_params("table3")


def _climb(extra_forward: bool, wall_update: str = "native", n: int = 500) -> np.ndarray:
    """Table 3, vertical, from 5 rad/s, 0.05 N m over the holding torque, alpha held at 0.3:
    ``(phi, phi_dot, alpha, alpha_dot, z)`` after ``n`` intervals."""
    plant = MujocoPlant(T3, pipe="vertical", wall_update=wall_update)
    plant.reset(np.array([0.0, 5.0, 0.3, 0.0]))
    a = plant.analytic
    p = a.params
    tm = p.translating_mass * a.axial_gravity * p.pipe_radius * math.tan(0.3) + 0.05
    steer = SteeringHold(a, omega=200.0)
    for _ in range(n):
        plant.step((tm, steer.call_scalar(plant.t, plant.state, mv.alpha_sample(0.3))[1]))
        if extra_forward:
            mujoco.mj_forward(plant.model, plant.data)
    return np.r_[plant.state, plant.z]


def test_extra_mj_forward_between_steps_does_not_change_the_native_run():
    """An mj_forward after every interval runs the native callback, which places the planes one
    physics step ahead of the next step's collision; the plant sees the callback's count move and
    puts them back on the wheels. Measured: phi and z differ by 5e-6 relative after 0.5 s (3.3e-2
    and 2.9e-2 before the fix); the bound is the native callback's own difference from the Python
    per-step update in the same run (4.6e-5 phi, 4.0e-5 z), which the extra calls must stay below."""
    native = _climb(False)
    extra = _climb(True)
    python = _climb(False, wall_update="step")
    bound = np.abs(python - native)[[0, 4]]
    np.testing.assert_array_less(np.abs(extra - native)[[0, 4]], bound)
    assert abs(extra[0] / native[0] - 1.0) < 2e-5


class _BlowUp(SinDisturbance):
    """A huge rotor acceleration from ``t_bad`` on (MuJoCo then resets the data)."""

    def __init__(self, t_bad: float):
        super().__init__(amplitude=1.0, omega=1.0)
        self.t_bad = t_bad

    def acceleration(self, t: float) -> float:
        return 1e30 if t >= self.t_bad else 0.0   # MuJoCo: qacc beyond 1e10 is bad


@pytest.mark.parametrize("control_dt,wall_update", [(0.001, "auto"), (0.002, "step")])
def test_divergence_time_is_the_bad_physics_step_after_mujocos_reset(control_dt, wall_update):
    """MuJoCo resets the data (time 0) on a bad qacc and steps on; the failure time is the physics
    step that diverged, not the reset clock (before the fix: 0.001 s for a divergence at 0.5 s).
    With 2 ms intervals of 4 physics steps and the loads applied every step, the bad step is the
    second of the interval that starts at 0.5 s: 0.5005 s."""
    t_bad = 0.5 if control_dt == 0.001 else 0.50049
    plant = MujocoPlant(T1, pipe="vertical", control_dt=control_dt, wall_update=wall_update,
                        load_update="step" if wall_update == "step" else "interval", loads=[_BlowUp(t_bad)])
    plant.reset(np.zeros(4))
    with pytest.raises(SimulationFailure) as exc:
        for _ in range(int(round(0.6 / control_dt))):
            plant.step((0.0, 0.0))
    expected = 0.5 if control_dt == 0.001 else 0.5005
    assert exc.value.cause == "diverged"
    assert exc.value.time == pytest.approx(expected, abs=1e-9), str(exc.value)
    assert "reset the data" in str(exc.value)


def test_whirl_before_the_lost_wall_is_reported_as_unstable_with_its_growth(monkeypatch):
    """Table 3, horizontal, zero gravity, 20 rad/s, alpha 0.3, from a 10 um stator offset: the whirl
    of steady screw motion (docs/stability.md; MuJoCo's linearisation 9.37 1/s) grows until a rotor
    wheel unloads. The cause is "unstable" and the growth fitted to the plant's own 5 ms samples
    is within 5 % of the linearisation (measured 9.38 1/s from 1e-12 m; the start-up transients
    of the speed loop are over long before)."""
    import re

    from pipesim.stability.measured import plant_hold

    messages = []
    fail = MujocoPlant._fail

    def spy(self, msg, cause, t=None):
        messages.append(msg)
        fail(self, msg, cause, t)

    monkeypatch.setattr(MujocoPlant, "_fail", spy)
    r = plant_hold(T3, 20.0, 0.3, pipe="horizontal", gravity=False, t_end=1.5, offset=1e-5)
    assert r["failure"] is not None and r["failure"][1] == "unstable", (r["failure"], messages)
    growth = float(re.search(r"grew at ([0-9.e+-]+) 1/s", messages[-1]).group(1))
    assert growth == pytest.approx(9.37, rel=0.05), messages[-1]
    assert "lost the wall" in messages[-1]


def test_a_shove_that_slips_before_a_wheel_lifts_is_the_slip():
    """A 400 N sideways shove drives the robot along the axis at 10 mm/s within 1 ms (twice the
    slip limit; its wheels' friction saturated) and lifts a rotor wheel at 2 ms: the slip came
    first and is the cause reported, with the lost wall it led to."""
    plant = MujocoPlant(T1, pipe="horizontal", gravity=False)
    plant.reset(np.zeros(4))
    plant.data.xfrc_applied[plant.idx.stator_body, 0] = 400.0
    with pytest.raises(SimulationFailure) as exc:
        for _ in range(200):
            plant.step((0.0, 0.0))
    assert exc.value.cause == "slip"
    assert "since t = 0.0010 s" in str(exc.value) and "lost the wall" in str(exc.value)
