"""Stability of steady screw motion: the independent rolling model and MuJoCo's linearisation."""

import math

import numpy as np
import pytest

from pipesim.dynamics.corrected import CorrectedModel
from pipesim.params import load_params
from pipesim.stability.held import OperatingPoint
from pipesim.stability.rolling import RollingGeometry, axis_velocities, floquet_exponents, transverse_rates


@pytest.mark.parametrize("table", ["table1", "table3"])
@pytest.mark.parametrize("alpha", [0.0, 0.3, 0.8, 1.2])
def test_rolling_model_on_the_axis_has_the_corrected_models_constraints(table, alpha):
    """Stator on the axis, no tilt: the six rolling constraints give the corrected model's screw
    kinematics (z_dot = R tan(alpha) phi_dot, axle rate c(alpha) phi_dot) and no transverse motion.
    1e-10: the constraints are solved by one 6x6 linear solve, rounding only."""
    p = load_params(table)
    geo = RollingGeometry.from_params(p)
    cm = CorrectedModel(p, pipe="horizontal", gravity=False)
    w = 7.0
    for phi in (0.0, 0.4, 2.0):
        v = axis_velocities(geo, alpha, phi_dot=w, phi=phi)
        x = np.array([phi, w, alpha, 0.0])
        assert abs(v["V"][2] - cm.axial_velocity(x)) < 1e-10 * max(1.0, abs(cm.axial_velocity(x)))
        np.testing.assert_allclose(v["V"][:2], 0.0, atol=1e-10)
        np.testing.assert_allclose(v["Omega"], 0.0, atol=1e-10)
        # spin relative to the fork plus the fork's own rate about the axle, phi_dot cos(alpha)
        axle_rate = v["spins"] + w * math.cos(alpha)
        np.testing.assert_allclose(axle_rate, cm.axle_rate_factor(alpha) * w, rtol=1e-10)
        np.testing.assert_allclose(transverse_rates(geo, np.zeros(5), phi, alpha), 0.0, atol=1e-12)


def test_rolling_model_growth_reverses_with_the_screw_direction():
    """Kinematic growth: the exponents per radian of rotor angle at alpha and at -alpha (the
    robot screwing the other way for the same rotor sense) are mirror images, and alpha = 0
    (no axial motion, the rotor spins in place) is neutral. 1e-8: RK4 and the differences."""
    geo = RollingGeometry.from_params(load_params("table3"))
    plus = floquet_exponents(geo, 0.3).kappa
    minus = floquet_exponents(geo, -0.3).kappa
    np.testing.assert_allclose(np.sort(plus.real), np.sort(-minus.real), atol=1e-8)
    assert np.abs(floquet_exponents(geo, 0.0).kappa.real).max() < 1e-8


@pytest.fixture(scope="module")
def table3_10():
    from pipesim.stability.mujoco_linear import floquet

    p = load_params("table3")
    return p, floquet(p, OperatingPoint(10.0, 0.3))


def test_mujoco_linearisation_predicts_the_measured_growth(table3_10):
    """The Floquet exponent of MuJoCo's own linearisation against the growth of a 10 um stator
    offset in a MuJoCo run (same plant, same hold). 3 %: the fit window starts 0.6 s after the
    kick, when the next mode (-1.9 1/s) still carries about 2 % of the amplitude."""
    from pipesim.stability.measured import measure_growth

    p, fl = table3_10
    top = fl.physical()[0]
    assert fl.kinds[top] in ("leg", "offset/tilt")
    g = measure_growth(p, OperatingPoint(fl.omega, 0.3))
    assert g.rate > 1.0                       # unstable: the offset grows
    assert abs(g.rate / fl.rates[top].real - 1.0) < 0.03


@pytest.mark.parametrize("table, omega, alpha", [("table3", 10.0, 0.3), ("table1", 5.0, 0.8), ("table3", 10.0, -0.3)])
def test_independent_model_matches_mujoco(table, omega, alpha, table3_10):
    """Leading exponent (growth rate and whirl frequency) of the rolling model, which has no
    contact model at all, against MuJoCo's linearisation at three operating points (the third
    screws the other way: a different mode, the model's second, becomes the growing one).
    10 % of the eigenvalue's magnitude (growth and frequency together; the reversed mode's
    frequency is small, 0.16 rad/s against a growth of 1.8 1/s): MuJoCo's soft friction lets the
    wheels creep, which lowers the growth by 3-8 % at 5-20 rad/s (measured; the creep model
    below accounts for it)."""
    from pipesim.stability.mujoco_linear import floquet

    if (table, omega, alpha) == ("table3", 10.0, 0.3):
        p, fl = table3_10
    else:
        p = load_params(table)
        fl = floquet(p, OperatingPoint(omega, alpha))
    top = fl.physical()[0]
    kin = floquet_exponents(RollingGeometry.from_params(p), alpha)
    s = kin.kappa[0] * fl.omega
    assert fl.rates[top].real > 1.0
    mj = complex(fl.rates[top].real, abs(fl.rates[top].imag))
    model = complex(s.real, abs(s.imag))
    assert abs(mj - model) < 0.10 * abs(model)


def test_creep_model_with_mujocos_friction_softness_matches_mujoco(table3_10):
    """The rolling model plus a viscous lateral creep per wheel (c = B/R of MuJoCo's friction
    rows, read at the steady state, nothing fitted) and the leg springs: MuJoCo's growth at
    10 rad/s to 2 % (measured 0.8 %; 0.2-0.5 % at 0.5-2 rad/s, where the neglected inertia
    matters less), where the creep-free model is 5 % high."""
    from pipesim.stability.held import HeldScrew
    from pipesim.stability.rolling import creep_exponents

    p, fl = table3_10
    held = HeldScrew(p, OperatingPoint(fl.omega, 0.3))
    held.start(0.1)
    c = held.creep_coefficients()
    assert np.all(np.isfinite(c)) and np.all(c > 1e3)
    s = creep_exponents(RollingGeometry.from_params(p), 0.3, fl.omega, p.spring_stiffness, p.normal_force, c)[0]
    top = fl.physical()[0]
    assert abs(s.real / fl.rates[top].real - 1.0) < 0.02


def test_cli_stability_prints_the_verdict_last(capsys):
    """`pipesim stability --plant model`: exponents, the largest growth rate, then the verdict."""
    from pipesim.cli.main import main

    assert main(["stability", "--params", "table3", "--pipe", "horizontal", "--speed", "10", "--alpha", "0.3",
                 "--plant", "model"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1] == "unstable"
    assert lines[-2].startswith("largest growth rate: 4.84")
    # alpha = 0: the rotor spins in place, nothing grows
    assert main(["stability", "--speed", "10", "--alpha", "0", "--plant", "model"]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1] == "stable"


@pytest.mark.parametrize("argv, fragment", [
    (["--speed", "-1"], "--speed expects a finite number > 0"),
    (["--sweep-speed", "1:2"], "--sweep-speed expects A:B:N"),
    (["--plant", "drake"], "--plant expects one of mujoco, model"),
    (["--creep", "soft", "--plant", "model"], "--creep expects a number"),
])
def test_cli_stability_bad_input_is_one_line_exit_2(argv, fragment, capsys):
    from pipesim.cli.main import main

    assert main(["stability", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1


def test_leg_spring_stiffness_has_the_true_cylinders_geometric_term():
    """Centring stiffness of the stator offset: per ring 3/2 k from the springs plus 3/2 F_N / rho
    from the preload (the wall's normal forces point at the pipe axis, not along the legs,
    once the robot is off it; rho the wheel centre's radius). 1e-6: second differences with a
    10 um step on a smooth energy."""
    from pipesim.stability.rolling import spring_stiffness_matrix

    p = load_params("table1")
    geo = RollingGeometry.from_params(p)
    k, fn = 3000.0, 15.0
    K = spring_stiffness_matrix(geo, k, fn, 0.3)
    expect = 3.0 * k + 1.5 * fn / (geo.R - geo.r_rotor) + 1.5 * fn / (geo.R - geo.r_stator)
    assert abs(K[0, 0] / expect - 1.0) < 1e-6
    assert abs(K[0, 0] - K[1, 1]) < 1e-6 * expect
    np.testing.assert_allclose(K[4], 0.0, atol=1e-6 * expect)   # the roll stretches no spring
