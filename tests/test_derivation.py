"""The hand-written corrected model against an independent symbolic derivation (Kane's method).

Tolerance 1e-10 relative: both are exact closed forms of the same equations evaluated in
float64; the only difference is rounding (seen: < 3e-14), so anything above 1e-10 is a
wrong term, not noise.
"""

import numpy as np
import pytest
import sympy as sp

from pipesim import load_params, with_overrides
from pipesim.dynamics import CorrectedModel
from pipesim.dynamics.derivation import SYMBOLS, derive, numeric_accel

RTOL = 1e-10


def _random_cases(rng, n):
    for _ in range(n):
        x = np.array([rng.uniform(-5, 5), rng.uniform(-8, 8), rng.uniform(-1.4, 1.4), rng.uniform(-4, 4)])
        u = np.array([rng.uniform(-2, 2), rng.uniform(-1e-5, 1e-5)])
        yield x, u, rng.uniform(-10, 10)


@pytest.mark.parametrize("name", ["table1", "table3"])
@pytest.mark.parametrize("pipe", ["vertical", "horizontal", 0.4])
def test_numeric_model_matches_kane_derivation(name, pipe):
    p = load_params(name)
    # switch on steering damping too, so every term of the model is exercised
    p = with_overrides(p, {"steer_damping": 1e-7})
    model = CorrectedModel(p, pipe=pipe)
    rng = np.random.default_rng(42)
    for x, u, force in _random_cases(rng, 40):
        q = model.axial_force_to_generalized(x, force)
        ours = model.accel(x, u, q)
        kane = numeric_accel(p, x, u, axial_force=force, axial_gravity=model.axial_gravity,
                             friction_velocity=model.friction_velocity,
                             spin_angles=rng.uniform(-np.pi, np.pi, 2 * p.n_wheels))
        np.testing.assert_allclose(ours, kane, rtol=RTOL, atol=1e-12 * np.abs(kane).max())


def test_scalar_path_matches_vector_path():
    p = load_params("table1")
    model = CorrectedModel(p)
    rng = np.random.default_rng(1)
    for x, u, _ in _random_cases(rng, 20):
        m_phi, m_alpha, h_phi, h_alpha = model.terms_scalar(float(x[1]), float(x[2]), float(x[3]))
        np.testing.assert_allclose([m_phi, m_alpha], model.mass(x), rtol=1e-14)
        np.testing.assert_allclose([h_phi, h_alpha], model.bias(x), rtol=1e-14, atol=1e-18)


def test_kane_kinetic_energy_is_the_models_quadratic_form():
    """The constrained kinetic energy of the 3-D multibody system is m_phi phid^2/2 + m_alpha ad^2/2."""
    d = derive(3)
    p = load_params("table3")
    model = CorrectedModel(p)
    values = dict(zip(d.params, [float(getattr(p, a)) for a in SYMBOLS.values()]))
    f = sp.lambdify((*d.state, *d.spins), d.kinetic_energy.subs(values), modules="numpy")
    rng = np.random.default_rng(3)
    for x, _, _ in _random_cases(rng, 10):
        m = model.mass(x)
        expected = 0.5 * m[0] * x[1] ** 2 + 0.5 * m[1] * x[3] ** 2
        got = f(x[1], x[2], x[3], *rng.uniform(-3, 3, 6))
        assert got == pytest.approx(expected, rel=RTOL)


def test_kane_constraint_is_equation_1():
    d = derive(3)
    phid, alpha, _ = d.state
    b, r = sp.Symbol("b", positive=True), sp.Symbol("r", positive=True)
    assert sp.simplify(d.zdot - (b + r) * sp.tan(alpha) * phid) == 0


@pytest.mark.parametrize("name", ["table1", "table3"])
@pytest.mark.parametrize("pipe", ["vertical", "horizontal"])
def test_actuator_options_match_kane_derivation(name, pipe):
    """Motor armatures and the contact patches' scrub torque, switched on: the hand-written terms
    (armature in m_phi and m_alpha, Gamma T_sc tanh(alpha_dot / omega_s)) against the Kane
    derivation's motor bodies and patch torques about the wall normals, to the same 1e-10."""
    p = with_overrides(load_params(name), {
        "rotor_motor_inertia": 2e-7, "rotor_gear_ratio": 50.0, "steer_motor_inertia": 5e-8,
        "steer_gear_ratio": 100.0, "contact_patch_radius": 1e-3, "steer_damping": 1e-7})
    model = CorrectedModel(p, pipe=pipe, scrub_velocity=0.05)
    assert model.mass(np.zeros(4))[1] == pytest.approx(p.steer_total_inertia + 100.0**2 * 5e-8, rel=1e-14)
    rng = np.random.default_rng(7)
    for x, u, force in _random_cases(rng, 30):
        x[3] = rng.uniform(-0.1, 0.1)        # both sides of the knee at 0.05 rad/s
        q = model.axial_force_to_generalized(x, force)
        ours = model.accel(x, u, q)
        kane = numeric_accel(p, x, u, axial_force=force, axial_gravity=model.axial_gravity,
                             friction_velocity=model.friction_velocity, scrub_velocity=0.05,
                             spin_angles=rng.uniform(-np.pi, np.pi, 2 * p.n_wheels))
        np.testing.assert_allclose(ours, kane, rtol=RTOL, atol=1e-12 * np.abs(kane).max())
