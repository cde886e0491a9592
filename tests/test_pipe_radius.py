"""A pipe of inner radius rho != R = b + r: the legs are compressed by R - rho, the springs press
with F_N + k (R - rho), and the wheels roll at radius rho. The corrected model represents it by the
robot seated in the pipe (:meth:`pipesim.pipe.Pipe.seated_params`); the MuJoCo plant builds the
nominal robot and lets the wall compress its sprung legs. Measured at rho = R - 1 mm and R + 1 mm
on Table 3 (k = 3000 N/m, so F_N = 18 N and 12 N); measured values in the comments.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipesim.dynamics import CorrectedModel, make_model
from pipesim.errors import ConfigError
from pipesim.params import load_params
from pipesim.pipe import Pipe
from pipesim.study import validation as mv

pytestmark = pytest.mark.mujoco

T3 = load_params("table3")
R = T3.pipe_radius
OFFSETS = [-1e-3, 1e-3]   # rho - R [m]


def _pipe(d: float) -> Pipe:
    return Pipe(radius=R + d)


# ---- the seated robot: what the analytic models use ------------------------------------------
@pytest.mark.parametrize("d", OFFSETS)
def test_seated_robot_has_rho_in_the_kinematics_and_the_spring_force_in_eq13(d):
    rho = R + d
    m = CorrectedModel(T3, pipe=_pipe(d))
    fn = T3.normal_force + T3.spring_stiffness * (R - rho)
    assert m.params.pipe_radius == pytest.approx(rho, rel=1e-14)
    assert m.params.normal_force == pytest.approx(fn, rel=1e-14)
    assert m.nominal_params is T3
    x = np.array([0.0, 5.0, 0.7, 0.0])
    assert m.axial_velocity(x) == pytest.approx(rho * math.tan(0.7) * 5.0, rel=1e-14)
    # Eq. 13, T_f = Gamma b mu F_N |sin(alpha)|, with the wheel centre at b - (R - rho) = rho - r
    expected_tf = 3 * (rho - T3.wheel_radius) * T3.axle_friction * fn * math.sin(0.7)
    assert m.axle_friction(np.array([0.0, 10.0, 0.7, 0.0])) == pytest.approx(
        expected_tf * math.tanh(10.0 / m.friction_velocity), rel=1e-14)


def test_nominal_radius_is_the_nominal_robot():
    """radius None and radius = R give the very same parameter object (same numbers as before)."""
    assert Pipe().seated_params(T3) is T3
    assert Pipe(radius=R).seated_params(T3) is T3


@pytest.mark.parametrize("d, message", [
    (-0.0105, r"radius 0.0995 m needs every leg compressed by 10.5 mm \(R = b \+ r = 0.11 m\), beyond the leg "
              r"travel of 10 mm \(smallest radius 0.1 m\)"),
    (0.005, r"radius 0.115 m extends every leg by 5 mm .* F_N \+ k \(R - rho\) = 15 \+ 3000 x \(-0.005\) = .* N "
            r"<= 0, the wheels leave the wall \(largest radius below 0.115 m\)"),
])
def test_unreachable_radius_is_refused_with_the_numbers(d, message):
    from pipesim.plants import make_plant

    for build in (lambda p: make_model("corrected", T3, pipe=p), lambda p: make_model("paper", T3, pipe=p),
                  lambda p: make_plant("analytic", T3, pipe=p), lambda p: make_plant("mujoco", T3, pipe=p)):
        with pytest.raises(ConfigError, match=message):
            build({"radius": R + d})


# ---- MuJoCo against the seated robot ---------------------------------------------------------
@pytest.mark.parametrize("d", OFFSETS)
def test_leg_forces_follow_the_spring(d):
    """Normal forces at rest within 0.3 % of F_N + k (R - rho) (measured 17.988-17.998 N of 18 N,
    11.991-11.999 N of 12 N: 0.07 %, the same residue as 14.989-14.998 N of 15 N at rho = R; an
    unchanged F_N would be 20 % off)."""
    fn = mv.rest_normal_forces(T3, _pipe(d))
    np.testing.assert_allclose(fn, T3.normal_force + T3.spring_stiffness * (-d), rtol=3e-3)


@pytest.mark.parametrize("d", OFFSETS)
@pytest.mark.parametrize("alpha", [0.4, 1.0])
def test_wheels_roll_at_the_pipe_radius(d, alpha):
    """z_dot / (rho tan(alpha) phi_dot) within 0.3 % of 1 (measured 0.9988-0.9994, as at rho = R:
    the soft-contact creep under the climbing load). The contact radius R instead of rho would put
    it 0.9 % off."""
    r = mv.kinematic_ratio(T3, _pipe(d), alpha)
    assert abs(r["ratio"] - 1.0) < 3e-3, r
    assert r["alpha_err_max"] < 0.01, r


def _closed_loop(plant_name, pipe):
    from pipesim.controllers import make_controller
    from pipesim.loads.laws import make_drag
    from pipesim.plants import make_plant
    from pipesim.references import make_reference
    from pipesim.simulate import simulate

    opts = {"axle_friction_law": "regularized"} if plant_name == "mujoco" else {}
    plant = make_plant(plant_name, T3, pipe=pipe, loads=[make_drag("eq60", T3, flow_speed=4.0)], **opts)
    ctrl = make_controller("smc", model=make_model("corrected", T3, pipe=pipe))
    res = simulate(plant, ctrl, make_reference("eq61"), t_end=4.0)
    assert res.ok, res.failure_message
    return res


@pytest.fixture(scope="module")
def closed_loop_runs():
    """SMC on Eq. 61, vertical, Eq. 60 drag at 4 m/s, 4 s, on both plants at rho = R and R -+ 1 mm
    (MuJoCo with the regularized Eq. 13 law, which matches the model's near phi_dot = 0)."""
    return {(plant, d): _closed_loop(plant, _pipe(d) if d else Pipe())
            for plant in ("mujoco", "analytic") for d in [0.0] + OFFSETS}


def _rrms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))


@pytest.mark.parametrize("d", OFFSETS)
def test_closed_loop_motor_torque_follows_the_seated_model(closed_loop_runs, d):
    """T_m of the MuJoCo run within 1 % rel RMS of the analytic plant at the same rho (measured
    0.47 % at R - 1 mm, 0.28 % at R + 1 mm; the plants differ by 0.37 % at rho = R), where the
    nominal robot's T_m is 5.7 % off (Eq. 13's friction changes by Gamma b mu k (R - rho) = 0.18 N m
    at sin(alpha) = 1). The MuJoCo plant imposes Eq. 13 on the rotor hinge from the same predicted
    F_N + k (R - rho) (the wheels' contact force itself is measured by the leg-force test above), so
    this checks that plant, controller model and analytic plant use one seated robot, and that the
    kinematics and inertias at rho agree."""
    mj, an, nominal = (closed_loop_runs[("mujoco", d)], closed_loop_runs[("analytic", d)],
                       closed_loop_runs[("analytic", 0.0)])
    assert _rrms(mj.u[:, 0], an.u[:, 0]) < 0.01
    assert _rrms(mj.u[:, 0], nominal.u[:, 0]) > 0.03   # the check above can tell the radii apart


@pytest.mark.parametrize("d", OFFSETS)
def test_closed_loop_axial_advance_changes_as_rho_tan_alpha_phi(closed_loop_runs, d):
    """z(rho) - z(R) of the MuJoCo runs within 2 % rel RMS of the analytic plant's (measured 0.79 %
    and 0.76 %, 0.945 against 0.951 mm at 4 s). z itself differs from the model by the soft-contact
    creep, 1.15 mm at 4 s, which changes by 6-7 um as F_N goes 12-18 N: 0.7 % of the difference.
    With the wheels rolling at R in both pipes the MuJoCo difference would be about 0."""
    dz_mj = closed_loop_runs[("mujoco", d)].channels["z"] - closed_loop_runs[("mujoco", 0.0)].channels["z"]
    dz_an = closed_loop_runs[("analytic", d)].channels["z"] - closed_loop_runs[("analytic", 0.0)].channels["z"]
    assert abs(dz_an[-1]) > 5e-4            # the radius changes the advance measurably
    assert _rrms(dz_mj, dz_an) < 0.02, (dz_mj[-1], dz_an[-1])
    assert np.sign(dz_an[-1]) == np.sign(dz_mj[-1])


@pytest.mark.parametrize("plant_name", ["analytic", "mujoco"])
def test_manifest_records_the_pipe_the_seated_robot_and_the_given_parameters(plant_name):
    from pipesim.controllers import make_controller
    from pipesim.plants import make_plant
    from pipesim.references import make_reference
    from pipesim.simulate import simulate

    pipe = _pipe(-1e-3)
    res = simulate(make_plant(plant_name, T3, pipe=pipe),
                   make_controller("smc", model=make_model("corrected", T3, pipe=pipe)),
                   make_reference("eq61"), t_end=0.01)
    m = res.full_manifest()
    assert m["plant"]["pipe"] == pipe.as_dict()
    assert m["plant"]["seated"] == pytest.approx({"pipe_radius": R - 1e-3, "leg_compression": 1e-3,
                                                  "normal_force": 18.0}, rel=1e-12)
    assert m["parameters"] == T3.as_dict()      # the parameter set as given, not the seated one


@pytest.mark.parametrize("wall_update, wall_normal", [("native", "leg"), ("step", "leg"), ("step", "pipe")])
def test_both_wall_updates_place_the_planes_at_the_pipe_radius(wall_update, wall_normal):
    """After 20 control intervals of rolling, every wall plane's point is at rho from the axis
    (within 1e-6 m, 1000 times closer than R would be; measured 5e-15 m: with the legs normal to
    the axis the point is rho n to rounding)."""
    from pipesim.multibody import native_walls
    from pipesim.plants.mujoco_plant import MujocoPlant

    if wall_update == "native" and not native_walls.available()[0]:
        pytest.skip("native wall callback unavailable")
    rho = R - 1e-3
    plant = MujocoPlant(T3, pipe=_pipe(-1e-3), wall_update=wall_update, wall_normal=wall_normal)
    assert plant.wall_update == wall_update
    plant.reset(np.array([0.0, 5.0, 0.6, 0.0]))
    for _ in range(20):
        plant.step((0.5, 0.0))
    pos = plant.data.mocap_pos
    np.testing.assert_allclose(np.hypot(pos[:, 0], pos[:, 1]), rho, atol=1e-6)
