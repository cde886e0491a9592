"""Every plant channel in the results: the MuJoCo plant's wheel, leg and stator channels as columns."""

from __future__ import annotations

import csv
import math

import mujoco
import numpy as np
import pytest

from pipesim import load_params
from pipesim.controllers import make_controller
from pipesim.dynamics import make_model
from pipesim.plants.mujoco_channels import WHEELS, channel_units
from pipesim.plants.mujoco_plant import MujocoPlant
from pipesim.references import make_reference
from pipesim.results import CSV_COLUMNS, load_result
from pipesim.simulate import simulate


@pytest.fixture(scope="module")
def run():
    p = load_params("table3")
    plant = MujocoPlant(p, pipe="vertical")
    res = simulate(plant, make_controller("smc", model=make_model("corrected", p)), make_reference("eq61"), t_end=0.3)
    return p, plant, res


def test_result_keeps_every_mujoco_channel_after_the_standard_columns(run, tmp_path):
    p, plant, res = run
    assert res.ok
    units = channel_units()
    assert tuple(res.channel_units) == tuple(units) and res.csv_columns == CSV_COLUMNS + tuple(units)
    expected = ({f"normal_force_{w}" for w in WHEELS} | {f"slip_speed_{w}" for w in WHEELS}
                | {f"leg_compression_{w}" for w in WHEELS}
                | {f"wheel_angle_{w}" for w in WHEELS} | {f"wheel_z_{w}" for w in WHEELS}
                | {"steer_spread", "steer_input_error", "stator_tilt", "stator_offset", "screw_slip",
                   "motor_torque", "steer_torque"})
    assert set(units) == expected
    # what the plant reports now is what the last row recorded (one definition for both); the
    # motor torques differ by design: the last row's input is recorded but not applied
    now = plant.channels()
    for k in units:
        if k not in ("motor_torque", "steer_torque"):
            assert res.channels[k][-1] == now[k], k
        assert len(res.channels[k]) == len(res.t)
    res.save(tmp_path / "r")
    with open(tmp_path / "r" / "results.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert tuple(header[:12]) == CSV_COLUMNS and tuple(header[12:]) == tuple(units)
    back = load_result(tmp_path / "r")
    assert back.channel_units == units
    np.testing.assert_array_equal(back.csv_table(), res.csv_table())


def test_channels_agree_with_independent_readings(run):
    p, plant, res = run
    now = plant.channels()
    fn = plant.normal_forces()
    assert [now[f"normal_force_{w}"] for w in WHEELS] == fn.tolist()
    st = plant.steer_angles()
    assert now["steer_spread"] == st.max() - st.min()
    # the legs hold the wheels on the wall: spring force k * compression equals the normal force
    # up to the legs' damping and the wheels' inertia (measured 3e-5 relative; bound 1 %)
    k = p.spring_stiffness
    for w in WHEELS:
        assert res.channels[f"leg_compression_{w}"] * k == pytest.approx(res.channels[f"normal_force_{w}"], rel=1e-2)
    # the applied motor torque is the input while no actuator limit is set
    np.testing.assert_array_equal(res.channels["motor_torque"], res.u[:, 0])
    # screw slip from the recorded columns (Eq. 1: z_dot = R tan(alpha) phi_dot while rolling)
    slip = res.channels["z_dot"] - p.pipe_radius * np.tan(res.x[:, 2]) * res.x[:, 1]
    np.testing.assert_allclose(res.channels["screw_slip"], slip, rtol=0, atol=1e-15)


def test_stator_pose_channels_on_a_known_pose():
    p = load_params("table3")
    plant = MujocoPlant(p, pipe="vertical")
    d, a = plant.data, plant.idx.stator_qpos
    tilt = 0.1
    d.qpos[a: a + 2] = (0.003, -0.004)
    d.qpos[a + 3: a + 7] = (math.cos(tilt / 2), 0.6 * math.sin(tilt / 2), 0.8 * math.sin(tilt / 2), 0.0)
    ch = plant.channels()
    assert ch["stator_offset"] == pytest.approx(0.005, rel=1e-12)
    assert ch["stator_tilt"] == pytest.approx(tilt, rel=1e-12)
    mujoco.mj_kinematics(plant.model, d)    # MuJoCo's own rotation: cos(tilt) = R_zz
    assert math.cos(ch["stator_tilt"]) == pytest.approx(d.xmat[plant.idx.stator_body, 8], rel=1e-12)


def test_actuator_limits_show_in_the_applied_torques():
    p = load_params("table3")
    plant = MujocoPlant(p, pipe="vertical", actuator_limits=(0.2, 1.0))
    res = simulate(plant, make_controller("smc", model=make_model("corrected", p)), make_reference("eq61"), t_end=0.05)
    assert res.u[:, 0].max() > 0.2          # the controller asks for more than the motor gives
    np.testing.assert_array_equal(res.channels["motor_torque"], np.clip(res.u[:, 0], -0.2, 0.2))
    plant.step(res.u[-1])
    assert plant.data.actuator_force[0] == pytest.approx(plant.channels()["motor_torque"], rel=1e-12)
