"""SMC on MuJoCo rejects the rotor's dry friction only while its switching gain exceeds the
friction's acceleration ``D = T_f,max |sin(alpha)| / m_phi`` (docs/robustness.md)."""

from __future__ import annotations

import math

import numpy as np

from pipesim.controllers import make_controller
from pipesim.dynamics import make_model
from pipesim.loads.laws import make_drag
from pipesim.params import load_params
from pipesim.plants.mujoco_plant import MujocoPlant
from pipesim.references import make_reference
from pipesim.simulate import simulate

T3 = load_params("table3")


def _adams_smc(eta1: float) -> float:
    """RMS phi error [rad] of the ADAMS study's SMC on MuJoCo (Table 3, Eq. 60 drag, 4 s)."""
    plant = MujocoPlant(T3, pipe="vertical", loads=[make_drag("eq60", T3, flow_speed=4.0)])
    ctrl = make_controller("smc", model=make_model("corrected", T3, pipe="vertical"), eta=(eta1, 20.0))
    r = simulate(plant, ctrl, make_reference("eq61"), t_end=4.0)
    assert r.ok, r.failure_message
    return math.sqrt(float(np.mean((r.x[:, 0] - r.ref[:, 0]) ** 2)))


def test_the_error_drops_two_decades_once_eta1_exceeds_the_friction_acceleration():
    # D = 94.6 rad/s^2 at the chosen values and alpha_d(0) = 0.09: Table 2's eta1 = 60 leaves
    # 1.7e-2 rad, eta1 = 100 gives 2.2e-4 (measured); the bounds sit a factor 3-5 from those
    m = make_model("corrected", T3, pipe="vertical")
    d = T3.axle_friction_torque_max * math.sin(0.09) / float(m.mass(np.array([0.0, 0.05, 0.09, 0.0]))[0])
    assert 60.0 < d < 100.0
    assert _adams_smc(60.0) > 5e-3
    assert _adams_smc(100.0) < 1e-3
