"""Identities of the analytic models: energy, the screw constraint, the paper's reading, parameters."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pipesim import load_params, with_overrides
from pipesim.dynamics import CorrectedModel, PaperModel, make_model
from pipesim.errors import ConfigError, ParameterError


def _conservative(name):
    p = load_params(name)
    return with_overrides(p, {"axle_friction": 0.0, "rotor_damping": 0.0, "steer_damping": 0.0})


def _integrate(model, x0, t_end, u=(0.0, 0.0)):
    R = model.params.pipe_radius

    def rhs(t, y):
        xd = model.xdot(y[:4], np.asarray(u))
        return np.concatenate([xd, [R * math.tan(y[2]) * y[1]]])

    return solve_ivp(rhs, (0.0, t_end), np.concatenate([x0, [0.0]]), method="DOP853",
                     rtol=1e-12, atol=1e-14, dense_output=True)


# Unforced, the wheels' gyroscopic torque drives alpha away from 0 and gravity screws the robot
# down a vertical pipe, so each case runs only while |alpha| stays clear of pi/2 (measured).
ENERGY_CASES = [
    ("table1", "horizontal", (0.0, 1.0, 0.2, -0.6), 2.0),   # alpha swings 0.2 -> -1.12
    ("table3", "horizontal", (0.0, 0.5, 0.3, -0.8), 2.0),   # alpha swings 0.3 -> -1.25
    ("table1", "vertical", (0.0, 1.0, 0.2, -0.6), 0.14),    # phi_dot 1 -> -16 rad/s, falling
    ("table3", "vertical", (0.0, 1.0, 0.2, -0.6), 0.10),
]


@pytest.mark.parametrize("name,pipe,x0,t_end", ENERGY_CASES)
def test_corrected_model_conserves_energy_without_friction_or_input(name, pipe, x0, t_end):
    """With no friction, damping, drag or input, E = T + M g_ax z is constant.

    Tolerance 1e-8 relative to the largest kinetic energy on the path: DOP853 at rtol 1e-12 keeps
    the integration error near 1e-10; a missing or wrong velocity-product or gravity term changes
    E by percent (the paper's coefficient 2 does, see the next test).
    """
    model = CorrectedModel(_conservative(name), pipe=pipe)
    sol = _integrate(model, np.array(x0), t_end)
    assert sol.success
    assert np.ptp(sol.y[2]) > 0.3  # the steering really moved
    e = model.energy(sol.y[:4].T, sol.y[4])
    m = model.mass(sol.y[:4].T)
    kinetic = 0.5 * m[:, 0] * sol.y[1] ** 2 + 0.5 * m[:, 1] * sol.y[3] ** 2
    assert np.max(np.abs(e - e[0])) < 1e-8 * kinetic.max()


def test_paper_model_is_euler_lagrange_of_the_substituted_kinetic_energy():
    """Why the paper's equations are wrong, measured: with gravity and friction off they are exactly
    Lagrange's equations of T = m_phi(a) phid^2/2 + m_a ad^2/2 with the constraint substituted,
    i.e. h_phi = m_phi'(a) ad phid and h_alpha = -m_phi'(a) phid^2 / 2 (the Eq. 15 phid^2 term,
    a steering torque the wall cannot exert). They conserve that energy, so the error is not
    visible in an energy check; it is visible in the motion (compared in the errata).
    Tolerance 1e-7: m_phi' by central difference with step 1e-5 rad (error ~1e-10 relative).
    """
    p = _conservative("table3")
    model = PaperModel(p, gravity=False)
    rng = np.random.default_rng(5)
    for _ in range(10):
        x = np.array([0.0, rng.uniform(-5, 5), rng.uniform(-1.2, 1.2), rng.uniform(-3, 3)])
        h = 1e-5
        dm = (model.mass(x + [0, 0, h, 0])[0] - model.mass(x - [0, 0, h, 0])[0]) / (2 * h)
        bias = model.bias(x)
        assert bias[0] == pytest.approx(dm * x[3] * x[1], rel=1e-7)
        assert bias[1] == pytest.approx(-0.5 * dm * x[1] ** 2, rel=1e-7)


def test_screw_constraint_along_trajectory():
    """z(t) from the integrated constraint equals R tan(alpha) phi_dot integrated independently.

    Checked by Simpson quadrature of R tan(alpha(t)) phi_dot(t) on the dense solution (2001 points):
    quadrature error ~1e-9 m at these rates; tolerance 1e-7 m.
    """
    from scipy.integrate import simpson

    model = CorrectedModel(load_params("table1"), pipe="horizontal")
    x0 = np.array([0.0, 1.0, 0.2, -0.6])
    sol = _integrate(model, x0, 1.0, u=(0.05, 0.0))
    assert np.ptp(sol.y[2]) > 0.3
    t = np.linspace(0, 1.0, 2001)
    y = sol.sol(t)
    zdot = model.axial_velocity(y[:4].T)
    z_quad = simpson(zdot, x=t)
    assert y[4, -1] == pytest.approx(z_quad, abs=1e-7)
    np.testing.assert_allclose(zdot, model.params.pipe_radius * np.tan(y[2]) * y[1], rtol=1e-14)


def test_corrected_coriolis_is_half_the_paper_coefficient_in_the_rigid_limit():
    """Without wheel inertias, C(a) = M R^2 tan sec^2 (coefficient 1), the paper prints 2 alpha_M R^2 tan sec^2."""
    p = with_overrides(load_params("table1"), {"wheel_spin_inertia": 1e-30, "wheel_diametral_inertia": 1e-30,
                                               "stator_wheel_spin_inertia": 1e-30})
    m = CorrectedModel(p, gravity=False)
    a = 0.7
    expected = p.effective_translating_mass * p.pipe_radius**2 * math.tan(a) / math.cos(a) ** 2
    x = np.array([0.0, 1.0, a, 1.0])
    h = m.bias(x)  # phid = ad = 1 -> h_phi = C(a) + friction(0 here) + damping
    friction_damping = p.rotor_damping * 1.0 + p.axle_friction_torque_max * abs(math.sin(a)) * math.tanh(1.0 / m.friction_velocity)
    gravity = p.pipe_radius * math.tan(a) * p.translating_mass * 0.0
    assert h[0] - friction_damping - gravity == pytest.approx(expected, rel=1e-9)


def test_make_model_rejects_unknown_name():
    with pytest.raises(ConfigError, match="model must be one of corrected, paper, got 'exact'"):
        make_model("exact", load_params("table1"))


def test_pipe_inclination_rejected_out_of_range():
    with pytest.raises(ConfigError, match="pipe inclination must lie in"):
        CorrectedModel(load_params("table1"), pipe=2.0)
    with pytest.raises(ConfigError, match="pipe must be 'vertical', 'horizontal'"):
        CorrectedModel(load_params("table1"), pipe="sideways")


# --- parameter sets ------------------------------------------------------------------------
@pytest.mark.parametrize("key,value,message", [
    ("wheel_mass", 0.0, "parameter wheel_mass must be > 0, got 0.0"),
    ("rotor_polar_inertia", -1e-4, "parameter rotor_polar_inertia must be > 0"),
    ("normal_force", -1.0, "parameter normal_force must be >= 0, got -1.0"),
    ("axle_friction", -0.1, "parameter axle_friction must be >= 0"),
    ("wall_friction", float("nan"), "parameter wall_friction must be finite"),
    ("gravity", float("inf"), "parameter gravity must be finite"),
    ("n_wheels", 2.5, "parameter n_wheels must be an integer"),
])
def test_invalid_parameters_refused(key, value, message):
    with pytest.raises(ParameterError, match=message):
        with_overrides(load_params("table1"), {key: value})


def test_wheel_radius_must_be_below_pipe_radius():
    # r >= R = b + r can only happen with b <= 0, refused first as a non-positive leg length
    with pytest.raises(ParameterError, match="leg_length must be > 0"):
        with_overrides(load_params("table1"), {"leg_length": 0.0})


def test_unknown_key_in_file_refused(tmp_path):
    text = (load_params.__globals__["resources"].files("pipesim") / "data/params/table1.toml").read_text()
    f = tmp_path / "bad.toml"
    f.write_text(text + "\nwheel_colour = 3\n")
    with pytest.raises(ParameterError, match="unknown parameter\\(s\\) wheel_colour"):
        load_params(f)


def test_unknown_override_and_bad_value_refused():
    p = load_params("table1")
    with pytest.raises(ParameterError, match="unknown parameter 'mass'"):
        with_overrides(p, {"mass": "1"})
    with pytest.raises(ParameterError, match="--set normal_force=... expects a number, got 'heavy'"):
        with_overrides(p, {"normal_force": "heavy"})


def test_missing_file_refused():
    with pytest.raises(ParameterError, match="params must be one of table1, table1_tyre, table3, table3_actuated, table3_tyre or a TOML file, got 'nope.toml'"):
        load_params("nope.toml")


def test_derived_quantities_table1():
    p = load_params("table1")
    assert p.pipe_radius == pytest.approx(0.12)
    assert p.paper_lambda == pytest.approx(2.03)
    assert p.paper_alpha_M == pytest.approx(2.03 + 3 * 1e-8 / 0.02**2)
    assert p.paper_alpha_m == pytest.approx(0.01 + 1e-8 / 0.02**2)
    assert p.axle_friction_torque_max == pytest.approx(3 * 0.1 * 0.2 * 15)
