"""Controllers: exact tracking of FL, SMC accuracy under d(t) = sin t, LQR stability, interfaces."""

from __future__ import annotations

import numpy as np
import pytest

from pipesim import load_params
from pipesim.controllers import (
    TABLE2_LQR, FeedbackLinearization, LQRController, OpenLoopReplay, SlidingModeController, SteeringHold,
    design_lqr, linearize, make_controller,
)
from pipesim.loads.laws import make_disturbance, make_drag
from pipesim.dynamics import make_model
from pipesim.errors import ConfigError
from pipesim.plants import make_plant
from pipesim.references import eq50_reference, eq61_reference
from pipesim.simulate import simulate

TABLES = ("table1", "table3")
REFS = {"eq50": (eq50_reference(), 3.5), "eq61": (eq61_reference(), 4.0)}


def _run(table, ctrl, *, ref="eq50", plant_model="corrected", ctrl_model="corrected", ctrl_params=None,
         loads=(), hold="zoh", control_dt=1e-3, compensate=False, **opts):
    p = load_params(table)
    reference, t_end = REFS[ref]
    plant = make_plant("analytic", p, model=plant_model, loads=loads, control_dt=control_dt)
    cm = make_model(ctrl_model, load_params(ctrl_params or table))
    c = make_controller(ctrl, model=cm, loads=loads, compensate=compensate, **opts)
    return simulate(plant, c, reference, t_end=t_end, hold=hold)


# ---- FL: exact tracking when the internal model is the plant --------------------------------
@pytest.mark.parametrize("table", TABLES)
@pytest.mark.parametrize("ref", ["eq50", "eq61"])
def test_fl_tracks_exactly_in_continuous_time(table, ref):
    # Controller evaluated inside the integrator: the closed loop is e'' + Kd e' + Kp e = 0 from
    # e(0) = 0, so e stays 0 up to round-off. Measured <= 1.5e-13 rad; tolerance 1e-9 rad
    # (margin for platform rounding, 7 orders below the model errors we study).
    r = _run(table, "fl", ref=ref, hold="continuous")
    assert r.ok
    assert np.max(np.abs(r.errors())) < 1e-9


@pytest.mark.parametrize("table", TABLES)
def test_fl_zoh_error_is_sampling_only(table):
    # With the 1 kHz zero-order hold the only error left is sampling: the plant's bias h(x)
    # changes within each interval while u is held, an error of first order in dt. Halving dt
    # must halve the error (ratio 2 within 15 %), and at 1 kHz it stays below 2e-3 rad
    # (measured 1.1e-3 / 9.3e-4 rad on Tables 1 / 3; bound from (dh/dt)(dt/2)/(m_phi Kp)).
    e1 = np.max(np.abs(_run(table, "fl", control_dt=1e-3).errors()), axis=0)
    e2 = np.max(np.abs(_run(table, "fl", control_dt=5e-4).errors()), axis=0)
    assert e1[0] < 2e-3 and e1[1] < 2e-3
    np.testing.assert_allclose(e1 / e2, 2.0, rtol=0.15)


def test_fl_with_a_wrong_model_does_not_track():
    # Negative control for the two tests above: Table 3's model driving the Table 1 plant
    # misses by far more than the sampling error (measured 0.22 rad in alpha, 7e-3 in phi).
    r = _run("table1", "fl", ctrl_params="table3", hold="continuous")
    assert np.max(np.abs(r.errors()[:, 1])) > 1e-2


# ---- SMC: the paper's accuracy claim ---------------------------------------------------------
def test_smc_tanh_alpha_error_below_1e2_under_sin_disturbance():
    # Table 1, Eqs. 50-51 over 3.5 s (clear of the 1.4 rad margin), d(t) = sin t on phi'',
    # uncompensated. The paper claims accuracy "of order 1e-2"; measured 9.5e-6 rad (alpha),
    # 1.7e-5 rad (phi).
    r = _run("table1", "smc", loads=[make_disturbance("sin")], switching="tanh")
    assert r.ok
    assert np.max(np.abs(r.errors()[:, 1])) < 1e-2
    assert np.max(np.abs(r.errors()[:, 0])) < 1e-2


def test_smc_tanh_with_drag_and_disturbance_uncompensated():
    # Eq. 60 drag at 3 m/s plus d(t), neither known to the controller: the switching term
    # (eta1 = 60 rad/s^2 >> |d| + drag/m_phi) rejects both. Same 1e-2 rad bound; measured 1.2e-5.
    p = load_params("table1")
    r = _run("table1", "smc", loads=[make_disturbance("sin"), make_drag("eq60", p)])
    assert np.max(np.abs(r.errors())) < 1e-2


def test_smc_disturbance_rejection_beats_fl():
    # FL's PD loop passes d(t) = sin t to the error through e'' + Kd e' + Kp e = -d: in
    # continuous time its peak is 1 / |Kp - 1 + j Kd| = 2.4938e-3 rad (closed form; measured
    # equal to 1e-9 relative, bound 1e-3 relative for the decayed start-up transient). SMC's
    # robust term keeps phi within the boundary layer: measured 1.7e-5 rad, bound 5 % of FL's.
    loads = [make_disturbance("sin")]
    e_fl = np.max(np.abs(_run("table1", "fl", loads=loads, hold="continuous").errors()[:, 0]))
    assert e_fl == pytest.approx(1.0 / abs(400.0 - 1.0 + 40.0j), rel=1e-3)
    e_smc = np.max(np.abs(_run("table1", "smc", loads=loads).errors()[:, 0]))
    assert e_smc < 0.05 * e_fl


def test_compensation_removes_the_known_disturbance():
    # With compensate=True and the exact disturbance model FL is exact again (continuous hold).
    r = _run("table1", "fl", loads=[make_disturbance("sin")], compensate=True, hold="continuous")
    assert np.max(np.abs(r.errors())) < 1e-9


@pytest.mark.parametrize("switching", ["sign", "sat"])
def test_other_switching_functions_also_track(switching):
    # sign chatters at the control rate; the 1e-2 rad claim still holds (measured 3.8e-4 rad
    # for sign, 1.7e-5 for sat).
    r = _run("table1", "smc", loads=[make_disturbance("sin")], switching=switching)
    assert np.max(np.abs(r.errors())) < 1e-2


# ---- LQR -------------------------------------------------------------------------------------
@pytest.mark.parametrize("table", TABLES)
@pytest.mark.parametrize("model", ["corrected", "paper"])
def test_computed_lqr_is_stable_at_its_operating_point(table, model):
    m = make_model(model, load_params(table))
    dc = design_lqr(m, method="continuous")
    assert np.all(dc.poles.real < 0)
    np.testing.assert_allclose(np.linalg.eigvals(dc.A - dc.B @ dc.K), dc.poles)
    dd = design_lqr(m, method="discrete", control_dt=1e-3)
    assert np.all(np.abs(dd.poles) < 1.0)


def test_linearisation_matches_the_model():
    # If A, B are the Jacobians, the first-order prediction of xdot at x + eps dx has a residual
    # of second order: halving eps must quarter it (ratio 4 within 10 %).
    m = make_model("corrected", load_params("table1"))
    x = np.array([0.0, 1.0, 0.2, 0.0])
    A, B, u_op = linearize(m, x)
    np.testing.assert_allclose(m.accel(x, u_op), 0.0, atol=1e-9)  # u_op holds the accelerations at 0
    dx = np.array([0.0, 1.0, -1.0, 1.0])
    du = np.array([1.0, 1e-5])

    def residual(eps):
        pred = m.xdot(x, u_op) + A @ (eps * dx) + B @ (eps * du)
        return np.linalg.norm(m.xdot(x + eps * dx, u_op + eps * du) - pred)

    assert residual(1e-3) / residual(5e-4) == pytest.approx(4.0, rel=0.1)


def test_table2_gains_are_as_printed_and_do_not_stabilise_the_corrected_model():
    # A finding, pinned: Table 2's K, applied at the default operating point of the corrected
    # Table 1 model, leaves a pair of unstable poles (measured +9.8 +- 28 i 1/s) and a pole
    # at -1.45e6 1/s (alpha' gain 0.0887 over 6.1e-8 kg m^2), beyond any 1 kHz loop.
    assert TABLE2_LQR.tolist() == [[2.2618, 0.0180, -10.6091, 0.0063], [3.0803, 0.0184, 0.7177, 0.0887]]
    c = LQRController(make_model("corrected", load_params("table1")), gains="table2")
    A, B, _ = linearize(c.model, (0.0, 1.0, 0.5, 0.0))
    poles = np.linalg.eigvals(A - B @ c.K)
    assert np.max(poles.real) > 0
    assert np.min(poles.real) < -1e6


@pytest.mark.parametrize("table", TABLES)
@pytest.mark.parametrize("gains", ["continuous", "discrete"])
def test_computed_lqr_tracks_eq61(table, gains):
    # Linear design on the nonlinear plant, inverse-dynamics feedforward, no disturbance:
    # measured <= 2.7e-4 rad; bound 2e-3 rad (the linearisation error grows with the distance
    # from the operating point, alpha 0.2 rad, while Eq. 61 goes to 1.0 rad).
    r = _run(table, "lqr", ref="eq61", gains=gains)
    assert r.ok
    assert np.max(np.abs(r.errors())) < 2e-3


# ---- interfaces ------------------------------------------------------------------------------
@pytest.mark.parametrize("name,opts", [("smc", {}), ("smc", {"switching": "sat"}), ("smc", {"switching": "sign"}),
                                       ("fl", {}), ("lqr", {}), ("lqr", {"feedforward": "none"}),
                                       ("steer", {}), ("steer", {"feedforward": True, "motor_torque": 0.3})])
@pytest.mark.parametrize("model", ["corrected", "paper"])
@pytest.mark.parametrize("compensate", [False, True])
def test_scalar_and_batched_paths_agree(name, opts, model, compensate):
    # One law (_law over ops) evaluated with math on floats and with numpy on arrays: the only
    # difference is libm against numpy's sin/cos/tan/tanh (<= 1 ulp each), so 1e-12 relative
    # holds; atol 1e-18 N m for entries that cancel to ~0 (T_s is ~1e-6 N m on Table 1).
    p = load_params("table1")
    loads = [make_disturbance("sin"), make_drag("eq60", p)]
    c = make_controller(name, model=make_model(model, p), loads=loads, compensate=compensate, **opts)
    rng = np.random.default_rng(3)
    x = rng.uniform([-1, -2, -1.2, -1], [1, 2, 1.2, 1], size=(64, 4))
    r = rng.uniform(-1, 1, size=(64, 6))
    ub = c(0.7, x, r)
    assert ub.shape == (64, 2)
    us = np.array([c.call_scalar(0.7, tuple(xi), tuple(ri)) for xi, ri in zip(x.tolist(), r.tolist())])
    assert all(type(v) is float for v in c.call_scalar(0.7, tuple(x[0].tolist()), tuple(r[0].tolist())))
    np.testing.assert_allclose(us, ub, rtol=1e-12, atol=1e-18)
    # one state against many reference samples (and the other way round) broadcasts
    assert c(0.7, x[0], r).shape == (64, 2) and c(0.7, x, r[0]).shape == (64, 2)
    np.testing.assert_allclose(c(0.7, x[0], r)[5], c(0.7, x[0], r[5]), rtol=1e-12, atol=1e-18)


def test_smc_is_eq40_term_by_term():
    m = make_model("corrected", load_params("table1"))
    c = SlidingModeController(m, boundary_layer=0.2)
    x = np.array([0.3, 0.9, 0.4, -0.1])
    r = np.array([0.31, 1.0, 0.7, 0.38, 0.05, 0.2])
    e = np.array([x[0] - r[0], x[2] - r[3]])
    ed = np.array([x[1] - r[1], x[3] - r[4]])
    s = np.array([80, 30]) * e + ed
    a_drift = -m.bias(x) / m.mass(x)
    u = m.mass(x) * (np.array([r[2], r[5]]) - np.array([80, 30]) * ed - a_drift - np.array([60, 20]) * np.tanh(s / 0.2))
    np.testing.assert_allclose(c(0.0, x, r), u, rtol=1e-12)
    np.testing.assert_allclose(c.sliding_variable(x, r), s, rtol=1e-12)


def test_open_loop_replay_zoh_and_linear(tmp_path):
    f = tmp_path / "u.csv"
    f.write_text("t,T_m,T_s\n0,1,10\n0.5,2,20\n1.0,4,40\n", encoding="utf-8")
    z = OpenLoopReplay.from_csv(f)
    assert z.call_scalar(0.0) == (1.0, 10.0)
    assert z.call_scalar(0.4999) == (1.0, 10.0)
    assert z.call_scalar(0.5) == (2.0, 20.0)
    assert z.call_scalar(3.0) == (4.0, 40.0)  # ZOH holds the last value
    lin = OpenLoopReplay.from_csv(f, interpolation="linear")
    assert lin.call_scalar(0.75) == pytest.approx((3.0, 30.0), abs=1e-12)
    with pytest.raises(ConfigError, match=r"end at t = 1 s, before t_end = 2 s"):
        lin.check_horizon(2.0)
    np.testing.assert_array_equal(z(0.6, np.zeros((3, 4)), None), [[2.0, 20.0]] * 3)


def test_bad_controller_options_are_refused(tmp_path):
    m = make_model("corrected", load_params("table1"))
    with pytest.raises(ConfigError, match="switching must be one of tanh, sat, sign, got 'cube'"):
        SlidingModeController(m, switching="cube")
    with pytest.raises(ConfigError, match=r"SlidingModeController\(eta=...\) must be positive and finite, got \(60, -1\)"):
        SlidingModeController(m, eta=(60, -1))
    with pytest.raises(ConfigError, match=r"shape \(2, 4\), got shape \(4,\)"):
        LQRController(m, gains=[1, 2, 3, 4])
    with pytest.raises(ConfigError, match="operating point alpha must satisfy"):
        design_lqr(m, operating_point=(0, 1, 1.6, 0))
    with pytest.raises(ConfigError, match="needs --inputs FILE.csv"):
        make_controller("none")
    with pytest.raises(ConfigError, match="controller must be one of smc, fl, lqr, steer, none, got 'pid'"):
        make_controller("pid", model=m)
    with pytest.raises(ConfigError, match=r"FeedbackLinearization\(kp=...\) must be a number or a pair"):
        FeedbackLinearization(m, kp=(1, 2, 3))
    bad = tmp_path / "u.csv"
    bad.write_text("t,T_m,T_s\n0.1,1,1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"must start at t <= 0 s, got first sample at t = 0.1 s"):
        OpenLoopReplay.from_csv(bad)


# ---- steering hold -----------------------------------------------------------------------
def test_steering_hold_is_its_law_term_by_term():
    m = make_model("corrected", load_params("table1"))
    x = np.array([0.3, 0.9, 0.4, -0.1])
    r = np.array([9.0, 9.0, 9.0, 0.38, 0.05, 0.2])   # phi entries must not matter
    w = 60.0
    h_alpha, m_alpha = m.bias(x)[1], m.mass(x)[1]
    u = SteeringHold(m, motor_torque=lambda t: 2.0 * t)(0.25, x, r)
    assert u[0] == 0.5
    np.testing.assert_allclose(u[1], h_alpha + m_alpha * (w * w * (0.38 - 0.4) - 2 * w * -0.1), rtol=1e-12)
    ff = SteeringHold(m, omega=w, feedforward=True)(0.0, x, r)
    np.testing.assert_allclose(ff[1], u[1] + m_alpha * (0.2 + 2 * w * 0.05), rtol=1e-12)


@pytest.mark.parametrize("table", TABLES)
def test_steering_hold_settles_alpha_as_a_double_pole(table):
    # alpha_d constant 0.3 rad from alpha(0) = 0.25 rad with the internal model equal to the
    # plant: e'' + 2 w e' + w^2 e = 0 sampled at 1 kHz (w dt = 0.06), so e(t) = e0 (1 + w t)
    # e^(-w t) to within the zero-order hold's delay of about dt / 2, i.e. w dt / 2 = 3 % of the
    # initial error (measured 1.1 % on both tables), and alpha stays put afterwards (measured 9.5e-13 rad). T_m = 0: the rotor is left to gravity
    # and friction, which the steering law's h_alpha absorbs.
    from pipesim.references import PolynomialReference

    p = load_params(table)
    plant = make_plant("analytic", p, pipe="horizontal", control_dt=1e-3)
    c = SteeringHold(make_model("corrected", p, pipe="horizontal"), motor_torque=0.0)
    hold = PolynomialReference(phi=(0.0,), alpha=(0.3,), name="alpha_d = 0.3")
    res = simulate(plant, c, hold, t_end=0.5, x0=[0.0, 1.0, 0.25, 0.0])
    assert res.ok
    e = res.x[:, 2] - 0.3
    w, t = 60.0, res.t
    expected = -0.05 * (1 + w * t) * np.exp(-w * t)
    assert np.max(np.abs(e - expected)) < 0.03 * 0.05
    assert abs(e[-1]) < 1e-6


def test_steer_by_name_and_its_option_checks():
    m = make_model("corrected", load_params("table1"))
    c = make_controller("steer", model=m, omega=100.0, motor_torque=0.1, feedforward=True)
    x, r = (0.0, 1.0, 0.3, 0.0), (0.0, 0.0, 0.0, 0.3, 0.0, 0.0)
    assert c.call_scalar(0.2, x, r)[0] == 0.1
    d = c.describe()
    assert (d["controller"], d["omega"], d["motor_torque"], d["feedforward"]) == ("steer", 100.0, 0.1, True)
    profile = SteeringHold(m, motor_torque=lambda t: 3.0 * t)   # a T_m profile, from Python
    assert profile.call_scalar(0.5, x, r)[0] == 1.5
    with pytest.raises(ConfigError, match="omega"):
        make_controller("steer", model=m, omega=-1.0)
    with pytest.raises(ConfigError, match="omega must be a finite number > 0 rad/s, got -1"):
        SteeringHold(m, omega=-1)
    with pytest.raises(ConfigError, match="motor_torque must be a finite number"):
        SteeringHold(m, motor_torque="a lot")
    with pytest.raises(ConfigError, match="feedforward must be true or false"):
        SteeringHold(m, feedforward="yes")
