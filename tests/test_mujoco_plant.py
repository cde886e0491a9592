"""The MuJoCo plant against the corrected analytic model (issue 3).

Every comparison states its tolerance and the reason beside it. The scenarios are in
:mod:`pipesim.study.validation` (one definition, also quoted by the model README and the
benchmark). Measured values at the time of writing are in the comments ("measured ...").
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from pipesim.controllers import SteeringHold
from pipesim.study import validation as mv
from pipesim.loads.laws import SinDisturbance
from pipesim.errors import ConfigError, SimulationFailure
from pipesim.params import load_params, with_overrides
from pipesim.plants.mujoco_plant import MujocoPlant

pytestmark = pytest.mark.mujoco

T1, T3 = load_params("table1"), load_params("table3")


# ---- interface -----------------------------------------------------------------------------
def test_control_interval_must_be_whole_number_of_physics_steps():
    with pytest.raises(ConfigError, match=r"control_dt = 0\.0011 s .* timestep = 0\.0005 s"):
        MujocoPlant(T1, control_dt=0.0011, timestep=5e-4)
    plant = MujocoPlant(T1, control_dt=0.002, timestep=5e-4)
    assert plant.nstep == 4
    assert plant.describe()["timestep"] == 5e-4


@pytest.mark.parametrize("pipe", ["vertical", "horizontal"])
def test_reset_sets_a_rolling_consistent_state(pipe):
    """State, z and the rolling velocities exactly as requested (the settle does not move phi, alpha, z)."""
    plant = MujocoPlant(T1, pipe=pipe)
    x0 = np.array([0.4, 3.0, 0.7, 0.2])
    plant.reset(x0, z0=0.25, t0=1.5)
    np.testing.assert_array_equal(plant.state, x0)
    assert plant.t == 1.5
    assert plant.z == 0.25
    R, r = T1.pipe_radius, T1.wheel_radius
    assert plant.z_dot == pytest.approx(R * math.tan(0.7) * 3.0, rel=1e-12)
    d, ix = plant.data, plant.idx
    np.testing.assert_allclose(d.qvel[ix.rotor_spin_dof], -(R / r) * 3.0 / math.cos(0.7), rtol=1e-12)
    np.testing.assert_allclose(d.qpos[ix.steer_qpos], 0.7)
    # the named sensors measure the plant's state (after mj_forward, which reset ends with)
    sd = d.sensordata
    got = [sd[ix.sensor_phi], sd[ix.sensor_phi_dot], sd[ix.sensor_alpha], sd[ix.sensor_alpha_dot]]
    np.testing.assert_allclose(got, x0, rtol=1e-12)
    assert sd[ix.sensor_pos + 2] == pytest.approx(0.25) and sd[ix.sensor_linvel + 2] == pytest.approx(plant.z_dot)
    ch = plant.channels()
    assert {"z", "z_dot", "drag_force", "normal_force_rotor_0", "steer_spread", "screw_slip"} <= set(ch)
    # every wheel presses on its wall (lost-wall threshold is 5 % of F_N)
    assert plant.normal_forces().min() > 0.9 * T1.normal_force


def test_state_after_step_matches_the_sensors():
    """x from qpos/qvel at the interval's end = the named sensors after mj_forward (exact)."""
    plant = MujocoPlant(T1, pipe="vertical")
    plant.reset(np.array([0.0, 2.0, 0.3, 0.0]))
    for _ in range(20):
        plant.step((1.0, 0.0))
    x = plant.state
    mujoco.mj_forward(plant.model, plant.data)
    sd, ix = plant.data.sensordata, plant.idx
    np.testing.assert_allclose([sd[ix.sensor_phi], sd[ix.sensor_phi_dot], sd[ix.sensor_alpha],
                                sd[ix.sensor_alpha_dot]], x, rtol=1e-12, atol=1e-15)


# ---- kinematics, rolling resistance, legs ---------------------------------------------------
@pytest.mark.parametrize("pipe", ["horizontal", "vertical"])
@pytest.mark.parametrize("alpha", [0.1, 0.4, 0.8, 1.2])
def test_kinematics_screw_ratio(pipe, alpha):
    """z_dot / (R tan(alpha) phi_dot) within 1 % of 1 (issue 3), rotor at 5 rad/s, alpha held.

    Measured 0.998-1.0013 (Table 1); the residue is soft-contact creep under the climbing load.
    """
    r = mv.kinematic_ratio(T1, pipe, alpha)
    assert abs(r["ratio"] - 1.0) < 0.01, r
    assert r["alpha_err_max"] < 0.01, r  # the hold worked, so the ratio is measured at alpha


@pytest.mark.parametrize("alpha", [0.4, 1.0])
def test_kinematics_screw_ratio_table3(alpha):
    """Same on Table 3 (R/r = 11), vertical: within 1 % (measured 0.9988-0.9994)."""
    r = mv.kinematic_ratio(T3, "vertical", alpha)
    assert abs(r["ratio"] - 1.0) < 0.01, r


@pytest.mark.parametrize("params", [T1, T3], ids=["table1", "table3"])
@pytest.mark.parametrize("alpha, mu0", [(0.0, False), (0.5, True)])
def test_rolling_resistance(params, alpha, mu0):
    """Horizontal pipe, no gravity, T_m = 0.01 N m: phi_dot(0.3 s) and phi(t) within 3 % of the
    corrected model (issue 3). At alpha = 0.5 Eq. 13's friction (0.43 N m) would hold the rotor,
    so mu = 0 there. Measured: phi_dot within 0.07 %, phi RMS within 0.15 %."""
    r = mv.rolling_resistance(params, alpha, no_axle_friction=mu0)
    assert abs(r["phi_dot_rel_err"]) < 0.03, r
    assert r["phi_rrms"] < 0.03, r


@pytest.mark.parametrize("params", [T1, T3], ids=["table1", "table3"])
@pytest.mark.parametrize("pipe, gravity", [("vertical", True), ("horizontal", False)])
def test_legs_at_rest_press_with_F_N(params, pipe, gravity):
    """Wheel normal forces at rest within 5 % of F_N (issue 3). Measured 14.989-14.998 N of 15 N
    (the builder's settle calibrates springref for the contact's rest penetration). A horizontal
    pipe with gravity is not asserted: the weight shifts the forces (measured 14.4-15.3 N)."""
    fn = mv.rest_normal_forces(params, pipe, gravity=gravity)
    np.testing.assert_allclose(fn, params.normal_force, rtol=0.05)


# ---- dynamics against the corrected model ---------------------------------------------------
DYN_CASES = [("table1", "horizontal", False), ("table1", "vertical", True),
             ("table3", "horizontal", False), ("table3", "vertical", True)]


@pytest.fixture(scope="module")
def dynamics_runs():
    return {case: mv.dynamics_comparison(load_params(case[0]), case[1], gravity=case[2]) for case in DYN_CASES}


@pytest.mark.parametrize("case", DYN_CASES, ids=["-".join(map(str, c)) for c in DYN_CASES])
def test_dynamics_against_corrected_model(dynamics_runs, case):
    """T_m steps (0.3/0.6/0.2 N m over the holding torque) and alpha 0.3 -> 0.6 rad over 2 s;
    phi, phi_dot, alpha, z relative RMS within 3 % (issue 3). alpha follows the same steering law
    on both plants because the steering equation is open-loop unstable (see
    test_open_loop_steering_is_ill_conditioned). Measured: <= 0.6 % (Table 3 vertical phi_dot)."""
    r = dynamics_runs[case]
    for key in ("phi_rrms", "phi_dot_rrms", "alpha_rrms", "z_rrms"):
        assert r[key] < 0.03, (key, r[key])


@pytest.mark.parametrize("case", DYN_CASES, ids=["-".join(map(str, c)) for c in DYN_CASES])
def test_differential_keeps_steering_angles_equal(dynamics_runs, case):
    """The three steering angles agree within 1e-3 rad (issue 3), and follow the input joint
    within 1e-3 rad. Measured: spread < 1e-9 rad, steering minus input < 2e-5 rad."""
    r = dynamics_runs[case]
    assert r["steer_spread_max"] < 1e-3
    assert r["steer_input_error_max"] < 1e-3


@pytest.mark.parametrize("wall_update", [
    "step",
    pytest.param("native", marks=pytest.mark.xfail(strict=True, reason=(
        "measured phi_dot RMS 4.3 %: the native callback predicts the planes one step ahead "
        "(error O(dt^2 x change of acceleration)); the open-loop steering amplifies such errors "
        "~760x over 2 s. Closed-loop runs agree with the exact per-step update to 1e-4."))),
])
def test_open_loop_replay_table1_horizontal(wall_update):
    """Fully open loop (the analytic run's T_s sequence replayed) where the steering instability is
    mild enough (corrected model amplifies alpha errors ~760x over 2 s): within 3 %.
    Measured (per-step Python planes): phi 0.09 %, phi_dot 0.6 %, alpha 2.4 %, z 0.04 %."""
    r = mv.dynamics_comparison(T1, "horizontal", gravity=False, steering="open", wall_update=wall_update)
    for key in ("phi_rrms", "phi_dot_rrms", "alpha_rrms", "z_rrms"):
        assert r[key] < 0.03, (key, r[key])


def test_open_loop_steering_is_ill_conditioned():
    """Why the other cases hold alpha by feedback: the corrected model itself, fed the same open-loop
    inputs, amplifies a 1e-6 rad change of alpha(0) more than 100-fold (Table 1 horizontal:
    measured 765) and, in the vertical pipe, reaches the pi/2 singularity (measured: inf)."""
    assert mv.open_loop_sensitivity(T1, "horizontal", gravity=False) > 100
    assert mv.open_loop_sensitivity(T3, "vertical") == math.inf


@pytest.mark.parametrize("params", [T1, T3], ids=["table1", "table3"])
def test_timestep_halving(params, dynamics_runs):
    """Vertical dynamics run at 2.5e-4 s against 5e-4 s: phi(t_end), z(t_end) change < 0.5 %
    (issue 3). Measured 0.11-0.18 % (native walls)."""
    ref = dynamics_runs[(params.name, "vertical", True)]
    half = mv.dynamics_comparison(params, "vertical", gravity=True, timestep=2.5e-4)
    for i in (0, 4):  # phi, z
        assert half["end_mujoco"][i] == pytest.approx(ref["end_mujoco"][i], rel=0.005)


def test_sample_is_state_and_channels():
    """``sample()`` (what the runner records) reads exactly ``state`` and ``channels()``."""
    from pipesim.loads.laws import make_drag

    plant = MujocoPlant(T3, loads=[make_drag("eq60", T3, flow_speed=4.0)])
    plant.reset(np.array([0.1, 1.0, 0.2, 0.0]))
    for _ in range(3):
        plant.step((0.3, 0.0))
    x, z, z_dot, drag = plant.sample()
    ch = plant.channels()
    assert x == tuple(plant.state.tolist()) == plant.state_tuple()
    assert (z, z_dot, drag) == (ch["z"], ch["z_dot"], ch["drag_force"])
    assert drag != 0.0 and all(type(v) is float for v in (*x, z, z_dot, drag))


# ---- drag plugin ----------------------------------------------------------------------------
@pytest.mark.parametrize("params", [T1, T3], ids=["table1", "table3"])
def test_drag_plugin(params):
    """Rotor at constant speed (PI loop), horizontal, no gravity. Recorded drag = Eq. 60 at the
    measured z_dot (exact: 1e-9, same formula, same input), and the extra motor torque with drag
    = R tan(alpha) |d| within 3 % (issue 3). Measured 0.03 %."""
    r = mv.drag_torque_check(params)
    assert r["mean_drag"] < 0  # robot climbing into a downward flow: drag along -z
    assert r["recorded_vs_eq60_max_rel"] < 1e-9
    assert abs(r["rel_err"]) < 0.03, r


def test_sin_disturbance_reaches_the_rotor_hinge():
    """Eq. 59 goes to qfrc_applied on the rotor hinge as m_phi(x) d(t) (corrected model's m_phi)."""
    dist = SinDisturbance(amplitude=2.0, omega=3.0)
    plant = MujocoPlant(T1, pipe="horizontal", gravity=False, loads=[dist])
    plant.reset(np.array([0.0, 1.0, 0.4, 0.0]), t0=0.5)
    plant.step((0.0, 0.0))
    expect = float(plant.analytic.mass_phi(0.4)) * 2.0 * math.sin(1.5)  # evaluated at the interval start
    assert plant.data.qfrc_applied[plant.idx.rotor_dof] == pytest.approx(expect, rel=1e-9)
    assert plant.plugin.force == 0.0  # no axial part


# ---- failure detection ----------------------------------------------------------------------
def test_lost_wall_is_detected_with_time():
    """A 100 N sideways shove lifts a stator wheel at 4 ms without screw slip (z_dot < 1 um/s;
    400 N also drives the robot along the axis at 10 mm/s from the first millisecond, a slip)."""
    plant = MujocoPlant(T1, pipe="horizontal", gravity=False)
    plant.reset(np.zeros(4))
    plant.data.xfrc_applied[plant.idx.stator_body, 0] = 100.0  # shove the stator sideways
    with pytest.raises(SimulationFailure) as exc:
        for _ in range(200):
            plant.step((0.0, 0.0))
    assert exc.value.cause == "lost_wall"
    assert 0 < exc.value.time <= 0.2 and "lost the wall" in str(exc.value)
    with pytest.raises(SimulationFailure):  # a failed plant stays failed
        plant.step((0.0, 0.0))


SLIP_OVERRIDES = {"wall_friction": 0.3, "rotor_damping": 50.0}


def test_slip_is_detected():
    """Vertical pipe, alpha = 1.2, wall friction 0.3: the weight (22 N) exceeds what the wheels'
    axle-direction friction can hold once the rotor is braked (K_f = 50 N m s, implicit in MuJoCo):
    W / cos(alpha) = 61 N needed, 3 mu F_N = 13.5 N available, so the robot slides down."""
    p = with_overrides(T1, SLIP_OVERRIDES)
    plant = MujocoPlant(p, pipe="vertical")
    plant.reset(np.array([0.0, 0.0, 1.2, 0.0]))
    steer = SteeringHold(plant.analytic, omega=200.0)
    with pytest.raises(SimulationFailure) as exc:
        for _ in range(500):
            plant.step(steer.call_scalar(plant.t, plant.state, mv.alpha_sample(1.2)))
    assert exc.value.cause == "slip", str(exc.value)
    assert 0 < exc.value.time < 0.1 and "screw slip" in str(exc.value)  # measured: 8 ms


@pytest.mark.parametrize("where", ["qvel rotor", "qpos steering joint", "qvel stator"])
def test_divergence_is_detected(where):
    """A non-finite entry anywhere in the state, even one the runner never reads, ends the run as
    diverged: MuJoCo's own checks at the next physics step raise the warning the plant reports."""
    plant = MujocoPlant(T1, pipe="vertical")
    plant.reset(np.zeros(4))
    d, ix = plant.data, plant.idx
    if where == "qvel rotor":
        d.qvel[ix.rotor_dof] = np.nan
    elif where == "qpos steering joint":
        d.qpos[ix.steer_qpos[1]] = np.inf
    else:
        d.qvel[ix.stator_dof + 4] = np.nan
    with pytest.raises(SimulationFailure) as exc:
        plant.step((0.0, 0.0))
    assert exc.value.cause == "diverged" and "MuJoCo warning" in str(exc.value)


def test_nominal_climb_raises_no_failure():
    """The failure checks (on by default) do not fire on a normal climb: the Table 3 vertical dynamics
    scenario runs to its end (a false alarm would raise SimulationFailure here)."""
    r = mv.dynamics_comparison(T3, "vertical", gravity=True, t_end=1.0)
    assert r["plant"].check_failures and r["plant"].t == pytest.approx(1.0)


def test_closed_loop_runner_keeps_partial_results_on_failure():
    """simulate() returns the rows up to the failure, status failed, with time and cause."""
    from pipesim.controllers.openloop import OpenLoopReplay
    from pipesim.simulate import simulate

    p = with_overrides(T1, SLIP_OVERRIDES)
    plant = MujocoPlant(p, pipe="vertical")
    ctrl = OpenLoopReplay(np.array([0.0, 1.0]), np.zeros(2), np.zeros(2))
    res = simulate(plant, ctrl, None, t_end=0.5, x0=np.array([0.0, 0.0, 1.2, 0.0]))
    assert res.status == "failed" and res.failure_cause in ("slip", "lost_wall"), res.failure_message
    assert 0 < res.failure_time < 0.5 and 1 < len(res.t) < 501


# ---- wall update modes ----------------------------------------------------------------------
def test_native_wall_callback_matches_python_per_step_update():
    """The C callback (default where a compiler exists) and the Python per-step update place the
    same planes up to the acceleration change within one step: the Table 3 vertical dynamics run
    ends within 1e-4 (relative, phi) and 1e-4 m (z) of each other (measured 2.4e-5, 3e-6 m)."""
    from pipesim.multibody import native_walls

    ok, why = native_walls.available()
    if not ok:
        pytest.skip(f"native wall callback unavailable: {why}")
    native = mv.dynamics_comparison(T3, "vertical", gravity=True, wall_update="native")
    python = mv.dynamics_comparison(T3, "vertical", gravity=True, wall_update="step")
    assert native["plant"].wall_update == "native" and python["plant"].wall_update == "step"
    assert native["end_mujoco"][0] == pytest.approx(python["end_mujoco"][0], rel=1e-4)
    assert abs(native["end_mujoco"][4] - python["end_mujoco"][4]) < 1e-4


def test_native_callback_ignores_other_models():
    """The global mjcb_control acts only on data whose userdata carries the pipesim magic number."""
    from pipesim.multibody import native_walls

    if not native_walls.available()[0]:
        pytest.skip("native wall callback unavailable")
    m = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body mocap="true"><geom size="0.1"/></body>'
        '<body><freejoint/><geom size="0.1"/></body></worldbody></mujoco>')
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, 10)
    np.testing.assert_array_equal(d.mocap_pos, 0.0)


def test_interval_wall_update_is_refused_as_default_and_measurably_worse():
    """wall_update='interval' (planes once per control interval, azimuth predicted for mid-interval)
    stays available for measurement; on Table 1 it disturbs the tiny steering inertia (measured
    alpha RMS 117 % against 0.01 % per step), so it must stay off by default."""
    plant = MujocoPlant(T1)
    assert plant.wall_update in ("native", "step")
    r = mv.dynamics_comparison(T1, "horizontal", gravity=False, wall_update="interval", check_failures=False)
    assert r["alpha_rrms"] > 0.03


def test_drag_per_interval_equals_per_step():
    """Loads computed once per control interval (default) against every physics step: the extra
    motor torque agrees to 1e-3 relative (measured 1e-7), so the per-interval default is safe."""
    a = mv.drag_torque_check(T3, load_update="interval")
    b = mv.drag_torque_check(T3, load_update="step")
    assert a["extra_torque"] == pytest.approx(b["extra_torque"], rel=1e-3)


# ---- closed loop (issue 3: SMC on Eq. 61, Table 3, vertical, Eq. 60 drag at 4 m/s, 4 s) -------
def _closed_loop(plant_name, params, controller="smc"):
    from pipesim.controllers import make_controller
    from pipesim.loads.laws import make_drag
    from pipesim.dynamics import make_model
    from pipesim.plants import make_plant
    from pipesim.references import make_reference
    from pipesim.simulate import simulate

    plant = make_plant(plant_name, params, pipe="vertical", loads=[make_drag("eq60", params, flow_speed=4.0)])
    ctrl = make_controller(controller, model=make_model("corrected", params, pipe="vertical"))
    return simulate(plant, ctrl, make_reference("eq61"), t_end=4.0)


def test_closed_loop_smc_without_axle_friction_matches_analytic_plant():
    """With Eq. 13's friction off, SMC tracks Eq. 61 on the MuJoCo plant as on the analytic plant:
    phi error RMS within a factor 1.5 (measured 4.88e-5 against 4.72e-5 rad), alpha error RMS
    below 1e-3 rad (measured 4.9e-5)."""
    p = with_overrides(T3, {"axle_friction": 0.0})
    mj, an = _closed_loop("mujoco", p), _closed_loop("analytic", p)
    assert mj.ok and an.ok
    s_mj, s_an = mj.summary(), an.summary()
    assert s_mj["phi_err_rms"] < 1.5 * s_an["phi_err_rms"], (s_mj, s_an)
    assert s_mj["alpha_err_rms"] < 1e-3


def test_closed_loop_smc_with_axle_friction_runs():
    """The issue's scenario with Eq. 13's friction completes on the MuJoCo plant. Its phi error
    (measured RMS 1.74e-2 rad, max 8.9e-2, at t = 0.06-0.6 s where phi_dot_ref passes near 0) is
    far above the analytic plant's 4.8e-5: MuJoCo's dry friction sticks where the corrected
    model's tanh(phi_dot / 0.01) lets the rotor creep (the analytic plant with omega_f = 1e-3 gives
    9.3e-3, with 3e-4 2.9e-2). Asserted: it runs, and alpha is tracked to 1e-3 rad RMS."""
    mj = _closed_loop("mujoco", T3)
    assert mj.ok, mj.failure_message
    assert mj.summary()["alpha_err_rms"] < 1e-3


def test_closed_loop_smc_with_regularized_friction_matches_analytic_plant():
    """axle_friction_law='regularized' gives MuJoCo's friction the corrected model's creep slope
    T_f / omega_f: the issue's SMC scenario with Eq. 13 on then tracks phi within a factor 3 of the
    analytic plant (measured 9.1e-5 against 4.8e-5 rad RMS; the residue is the shape of the law,
    linear-then-saturated in MuJoCo against tanh). This pins the dry-friction disagreement above on
    the friction law near phi_dot = 0."""
    from pipesim.controllers import make_controller
    from pipesim.loads.laws import make_drag
    from pipesim.dynamics import make_model
    from pipesim.references import make_reference
    from pipesim.simulate import simulate

    plant = MujocoPlant(T3, pipe="vertical", loads=[make_drag("eq60", T3, flow_speed=4.0)],
                        axle_friction_law="regularized")
    ctrl = make_controller("smc", model=make_model("corrected", T3, pipe="vertical"))
    mj = simulate(plant, ctrl, make_reference("eq61"), t_end=4.0)
    an = _closed_loop("analytic", T3)
    assert mj.ok
    assert mj.summary()["phi_err_rms"] < 3.0 * an.summary()["phi_err_rms"], (mj.summary(), an.summary())


def test_whirl_seed_sets_when_an_unstable_whirl_fails_by_its_growth_rate():
    """``whirl_seed`` starts every run with the stator exactly that far off the axis (no tilt), and
    an unstable whirl then fails ``ln(seed ratio) / growth`` later for a smaller seed: Table 3,
    vertical, 10 rad/s held at alpha 0.45 (growth 6.65 1/s) fails at 1.920 s from 1e-8 m and 1.212 s
    from 1e-6 m, 0.708 s apart against ln(100) / 6.65 = 0.692 s. Tolerance 5 %: the growth is a
    least-squares fit, and the start-up transient adds its own small seed."""
    from pipesim.study.envelope import hold_run

    p = load_params("table3")
    times, growth = {}, []
    for seed in (1e-8, 1e-6):
        pl = MujocoPlant(p, pipe="vertical", whirl_seed=seed)
        pl.reset(np.array([0.0, 10.0, 0.45, 0.0]))
        a = pl.idx.stator_qpos
        assert tuple(pl.data.qpos[a:a + 2]) == (seed, 0.0) and tuple(pl.data.qpos[a + 4:a + 6]) == (0.0, 0.0)
        f = hold_run(pl, 10.0, 0.45, 3.0)["failure"]
        assert f is not None and f.cause == "unstable"
        times[seed] = f.time
        growth.append(pl.whirl_growth)
    assert np.ptp(growth) < 0.01 * np.mean(growth)          # the growth does not depend on the seed
    assert times[1e-8] - times[1e-6] == pytest.approx(math.log(100.0) / np.mean(growth), rel=0.05)
    with pytest.raises(ConfigError, match=r"whirl_seed=1e-06\) needs a pipe without transverse gravity"):
        MujocoPlant(p, pipe="horizontal", whirl_seed=1e-6)
    assert MujocoPlant(p, pipe="horizontal", gravity=False, whirl_seed=0.0).whirl_seed == 0.0
