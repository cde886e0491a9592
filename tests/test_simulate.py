"""Analytic plant accuracy, batch/scalar agreement, load evaluation, runner, results files, failures."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
import scipy.io
from scipy.integrate import solve_ivp

from pipesim import load_params
from pipesim.controllers import make_controller
from pipesim.loads.laws import Eq14Drag, Eq60Drag, SinDisturbance, make_disturbance, make_drag
from pipesim.dynamics import make_model
from pipesim.errors import ConfigError, SimulationFailure
from pipesim.loads.evaluate import load_terms, scalar_load_fn
from pipesim.plants import AnalyticPlant, make_plant
from pipesim.references import eq50_reference, eq61_reference
from pipesim.simulate import CSV_COLUMNS, simulate, simulate_batch


def _reference_solution(model, loads, x0, u, t_end):
    """Open-loop solution by DOP853 at rtol 1e-12 (the yardstick for the plant's integrators)."""
    def fun(t, y):
        x = y[:4]
        q, _ = load_terms(loads, model, t, x)
        a = model.accel(x, u, q)
        return [y[1], a[0], y[3], a[1], model.params.pipe_radius * math.tan(y[2]) * y[1]]
    sol = solve_ivp(fun, (0.0, t_end), [*x0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14)
    return sol.y[:, -1]


@pytest.mark.parametrize("table", ["table1", "table3"])
def test_rk4_plant_matches_a_tight_reference_solution(table):
    # Corrected model, vertical pipe, drag and d(t), constant input over 0.5 s (500 intervals):
    # fixed-step RK4 with the default substeps (7 on Table 1, 6 on Table 3) against DOP853 at rtol
    # 1e-12. Bound 1e-7 (rad, rad/s, m): measured 1.1e-10 (Table 1), 9.3e-9 (Table 3) at 4 substeps;
    # 1e-7 still catches a wrong stage (errors ~1e-3).
    p = load_params(table)
    m = make_model("corrected", p)
    loads = [make_drag("eq60", p), make_disturbance("sin")]
    x0 = np.array([0.1, 1.0, 0.4, 0.1])
    u = m.inverse_dynamics(x0, np.array([0.5, 0.2]))  # open loop: the corrected model is unstable here
    plant = AnalyticPlant(m, loads=loads, control_dt=1e-3)
    plant.reset(x0)
    for _ in range(500):
        plant.step(u)
    ref = _reference_solution(m, loads, x0, u, 0.5)
    assert abs(ref[0] - x0[0]) > 0.1 and abs(ref[2] - x0[2]) > 0.02  # the state really moved
    got = np.array([*plant.state, plant.channels()["z"]])
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-7)
    assert plant.t == pytest.approx(0.5, abs=1e-12)


def test_lsoda_plant_matches_on_the_paper_model():
    # The stiff paper model, 10 ms open loop (its phi'/alpha' coupling rings at ~1.3e5 rad/s):
    # LSODA at rtol 1e-9 against DOP853 at 1e-12. Measured max difference 2.4e-7 (alpha');
    # bound 1e-6 (tolerance times the ringing amplitude's scale).
    p = load_params("table1")
    m = make_model("paper", p)
    x0 = np.array([0.0, 0.5, 0.3, 0.0])
    u = m.inverse_dynamics(x0, np.array([0.5, 0.2]))
    plant = AnalyticPlant(m, control_dt=1e-3)
    assert plant.integrator == "LSODA"
    plant.reset(x0)
    for _ in range(10):
        plant.step(u)
    ref = _reference_solution(m, [], x0, u, 0.01)
    assert abs(ref[3]) > 1e-5  # alpha' really moved
    np.testing.assert_allclose([*plant.state, plant.channels()["z"]], ref, rtol=0, atol=1e-6)


def test_z_follows_the_screw_kinematics():
    # Closed loop (SMC, Eqs. 50-51): the z_dot channel is R tan(alpha) phi_dot at every sample, and
    # z is its integral: re-integrating the recorded ZOH inputs interval by interval with DOP853
    # (rtol 1e-12) reproduces z and the state. Measured 1.5e-13 m (z), 7.6e-11 (state) over 1 s;
    # bound 1e-8 m and 1e-7 (RK4 global error, see the test above).
    p = load_params("table1")
    m = make_model("corrected", p)
    r = simulate(make_plant("analytic", p), make_controller("smc", model=m), eq50_reference(), t_end=1.0)
    R = p.pipe_radius
    np.testing.assert_allclose(r.channels["z_dot"], R * np.tan(r.x[:, 2]) * r.x[:, 1], rtol=1e-14, atol=1e-15)
    y = np.array([*r.x[0], 0.0])
    z_err = 0.0
    for k in range(len(r.t) - 1):
        u = r.u[k]

        def fun(t, y, u=u):
            mp, ma, hp, ha = m.terms_scalar(y[1], y[2], y[3])
            return [y[1], (u[0] - hp) / mp, y[3], (u[1] - ha) / ma, R * math.tan(y[2]) * y[1]]

        y = solve_ivp(fun, (r.t[k], r.t[k + 1]), y, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        z_err = max(z_err, abs(y[4] - r.channels["z"][k + 1]))
    assert r.channels["z"][-1] > 1e-3  # it climbed
    assert z_err < 1e-8
    np.testing.assert_allclose(y[:4], r.x[-1], rtol=0, atol=1e-7)


@pytest.mark.parametrize("load_name", ["eq60", "eq14", "sin", "eq60+sin"])
@pytest.mark.parametrize("model_name", ["corrected", "paper"])
def test_scalar_loads_equal_numpy_loads(load_name, model_name):
    p = load_params("table3")
    m = make_model(model_name, p)
    loads = {"eq60": [Eq60Drag(p, flow_speed=4.0)], "eq14": [Eq14Drag(p)], "sin": [SinDisturbance()],
             "eq60+sin": [Eq60Drag(p, half=True), SinDisturbance(amplitude=2.0, omega=3.0)]}[load_name]
    fn = scalar_load_fn(loads, m)
    rng = np.random.default_rng(0)
    for x in rng.uniform([-1, -30, -1.3, -2], [1, 30, 1.3, 2], size=(20, 4)):
        q, f = load_terms(loads, m, 0.83, x)
        qs = fn(0.83, x[1], x[2], x[3], m.mass(x)[0])
        np.testing.assert_allclose(qs, [q[0], q[1], f], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("load_name", ["eq60", "eq14", "sin"])
def test_load_float_methods_equal_numpy_methods(load_name):
    """``axial_force_scalar`` / ``generalized_force_scalar`` (the MuJoCo plugin's path) are the
    numpy methods on one state, to the last bit."""
    p = load_params("table3")
    m = make_model("corrected", p)
    load = {"eq60": Eq60Drag(p, flow_speed=4.0), "eq14": Eq14Drag(p), "sin": SinDisturbance()}[load_name]
    rng = np.random.default_rng(1)
    for x in rng.uniform([-1, -30, -1.3, -2], [1, 30, 1.3, 2], size=(20, 4)):
        z_dot = float(rng.uniform(-2, 2))
        xt = tuple(x.tolist())
        assert load.axial_force_scalar(0.83, xt, z_dot) == float(load.axial_force(0.83, x, np.float64(z_dot)))
        q = load.generalized_force(0.83, x, np.float64(z_dot), m)
        assert load.generalized_force_scalar(0.83, xt, z_dot, m) == (float(q[0]), float(q[1]))


def test_analytic_plant_sample_is_state_and_channels():
    p = load_params("table1")
    plant = AnalyticPlant(make_model("corrected", p), loads=[Eq60Drag(p)])
    plant.reset(np.array([0.1, 2.0, 0.3, 0.0]), z0=0.2)
    plant.step((0.1, 0.0))
    x, z, z_dot, drag = plant.sample()
    ch = plant.channels()
    assert x == plant.state_tuple() == tuple(plant.state.tolist())
    assert (z, z_dot, drag) == (ch["z"], ch["z_dot"], ch["drag_force"]) and drag != 0.0


def test_batch_equals_separate_runs():
    # Same physics, numpy batch vs float path: rounding only (bound 1e-9 after 1 s).
    p = load_params("table1")
    loads = [make_drag("eq60", p), make_disturbance("sin")]
    x0 = np.array([[0.0, 0.0, 0.0, 0.0], [0.05, 0.1, 0.05, -0.1], [-0.02, 0.3, 0.1, 0.2]])
    mk = lambda: make_controller("smc", model=make_model("corrected", p))  # noqa: E731
    b = simulate_batch(make_plant("analytic", p, loads=loads), mk(), eq50_reference(), t_end=1.0, x0=x0)
    assert b.x.shape == (1001, 3, 4) and b.u.shape == (1001, 3, 2)
    for i in range(3):
        r = simulate(make_plant("analytic", p, loads=loads), mk(), eq50_reference(), t_end=1.0, x0=x0[i])
        np.testing.assert_allclose(b.x[:, i], r.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(b.u[:, i], r.u, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(b.channels["drag_force"][:, i], r.channels["drag_force"], rtol=1e-9, atol=1e-12)


def _smc_run(t_end=0.5, **kw):
    p = load_params("table1")
    return simulate(make_plant("analytic", p, loads=[make_disturbance("sin"), make_drag("eq60", p)]),
                    make_controller("smc", model=make_model("corrected", p)), eq50_reference(), t_end=t_end, **kw)


def test_result_files(tmp_path):
    r = _smc_run(metadata={"options": {"note": "test"}})
    r.save(tmp_path / "out")
    with open(tmp_path / "out" / "results.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert len(rows) == 1 + 501
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(table, r.csv_table())  # %.17g round-trips doubles exactly
    assert table[:, CSV_COLUMNS.index("drag_force")].min() < 0  # downward flow pushes down
    mat = scipy.io.loadmat(tmp_path / "out" / "results.mat")
    np.testing.assert_array_equal(mat["alpha"].ravel(), r.x[:, 2])
    np.testing.assert_array_equal(mat["x"], r.x)
    man = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert man["status"] == "ok" and man["failure"] is None
    assert man["parameters"]["name"] == "table1" and man["options"] == {"note": "test"}
    for key in ("numpy", "scipy", "pipesim", "python"):
        assert man["versions"][key]
    assert "git_revision" in man and man["wall_time_s"] > 0
    assert man["controller"]["switching"] == "tanh" and man["plant"]["integrator"] == "rk4"
    with pytest.raises(ConfigError, match=r"exists and is not empty; use Result.save\(\.\.\., overwrite=True\)"):
        r.save(tmp_path / "out")
    r.save(tmp_path / "out", overwrite=True)


def test_a_failing_run_keeps_its_partial_results(tmp_path):
    # Table 2's LQR gains at 1 kHz blow up alpha within a few ms (see test_controllers).
    p = load_params("table1")
    r = simulate(make_plant("analytic", p), make_controller("lqr", model=make_model("corrected", p), gains="table2"),
                 eq50_reference(), t_end=1.0)
    assert r.status == "failed"
    assert 0 < r.failure_time < 0.1 and "alpha" in r.failure_cause
    assert len(r.t) >= 2 and r.t[-1] < 1.0 and np.all(np.isfinite(r.x))
    r.save(tmp_path / "f")
    man = json.loads((tmp_path / "f" / "manifest.json").read_text())
    assert man["status"] == "failed" and man["failure"]["time"] == pytest.approx(r.failure_time)
    assert "FAILED at t =" in r.summary_line()


def test_torque_limits_are_recorded_not_hidden():
    r = _smc_run(t_end=1.0, torque_limits=(0.05, 1.0))
    s = r.summary()
    assert np.max(np.abs(r.u[:, 0])) <= 0.05
    assert s["T_m_saturated_samples"] > 0 and s["T_s_saturated_samples"] == 0
    sat = r.channels["T_m_saturated"] > 0
    np.testing.assert_array_equal(sat, np.abs(r.channels["T_m_demand"]) > 0.05)
    assert "saturated samples" in r.summary_line()


def test_runner_refuses_bad_options():
    p = load_params("table1")
    c = make_controller("smc", model=make_model("corrected", p))
    with pytest.raises(ConfigError, match="whole number of control intervals of 0.001 s, got t_end = 0.0005"):
        simulate(make_plant("analytic", p), c, eq50_reference(), t_end=0.0005)
    with pytest.raises(ConfigError, match="hold must be one of zoh, continuous, got 'foh'"):
        simulate(make_plant("analytic", p), c, eq50_reference(), t_end=0.1, hold="foh")
    with pytest.raises(ConfigError, match=r"simulate\(torque_limits=...\) must be two numbers > 0 \(T_m_max, T_s_max\)"):
        simulate(make_plant("analytic", p), c, eq50_reference(), t_end=0.1, torque_limits=(1.0, -1.0))
    with pytest.raises(ConfigError, match=r"x0 alpha must satisfy \|alpha\| < 1.5698 rad"):
        simulate(make_plant("analytic", p), c, eq50_reference(), t_end=0.1, x0=(0, 0, 1.6, 0))
    with pytest.raises(ConfigError, match="integrator must be one of rk4"):
        make_plant("analytic", p, integrator="euler")
    with pytest.raises(ConfigError, match="plant must be one of analytic, mujoco, got 'adams'"):
        make_plant("adams", p)


def test_plant_reports_divergence_as_a_failure():
    # The paper model cannot be stepped by RK4 at 0.25 ms: its phi'/alpha' coupling has rates of
    # 1e5 1/s. The plant must say so as a SimulationFailure, not return garbage.
    p = load_params("table1")
    plant = AnalyticPlant(make_model("paper", p), integrator="rk4")
    plant.reset(np.array([0.0, 1.0, 0.5, 0.0]))
    with pytest.raises(SimulationFailure) as info:
        for _ in range(100):
            plant.step(np.zeros(2))
    assert info.value.time is not None and "non-finite" in info.value.cause


def test_default_substeps_resolve_a_stiffer_axle_friction():
    """The default RK4 substeps keep h lambda <= 2 for the axle friction's creep near phi' = 0:
    with omega_f = 1e-3 rad/s (rate 1.07e5 1/s on Table 3) 54 substeps, and SMC on the ADAMS
    study tracks as on a finely resolved plant. Tolerance 2 %: 54 and 128 substeps agree to 1e-4
    relative; the former fixed 4 substeps (h lambda 27) gave 1.4e-4 rad RMS against 9.3e-3 over 4 s."""
    import dataclasses

    from pipesim.dynamics.corrected import CorrectedModel
    from pipesim.runs.execute import build_loads, build_params, build_run
    from pipesim.study.scenarios import load_scenario

    spec = dataclasses.replace(load_scenario("adams_study").run("smc_corrected"), plant="analytic", t_end=1.0)
    built, p = build_run(spec), build_params(spec)
    model = CorrectedModel(p, pipe=spec.pipe, gravity=spec.gravity, friction_velocity=1e-3)
    assert model.friction_rate == pytest.approx(1.068e5, rel=1e-3)
    rms = {}
    for n in (None, 128):
        plant = AnalyticPlant(model, loads=build_loads(spec, p), control_dt=spec.control_dt, substeps=n)
        rms[plant.substeps] = simulate(plant, built.controller, built.reference, t_end=spec.t_end).summary()["phi_err_rms"]
    assert sorted(rms) == [54, 128]
    assert rms[54] == pytest.approx(rms[128], rel=0.02) and rms[128] > 5e-3, rms
