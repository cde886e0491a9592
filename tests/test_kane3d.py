"""The dynamic 3-D model (Kane's method): its limits and MuJoCo's linearisation."""

import math

import numpy as np
import pytest

from pipesim.dynamics.corrected import CorrectedModel
from pipesim.params import load_params
from pipesim.stability.kane3d import Kane3D, body_data
from pipesim.stability.rolling import RollingGeometry, creep_exponents, floquet_exponents

#: MuJoCo's lateral creep on Table 3 at alpha 0.3 (B / R of its friction rows, docs/stability_sweep.csv)
CREEP_T3 = [59447.6] * 3 + [22492.2] * 3


def test_body_data_are_the_parameter_sets():
    """Masses and inertias read off the compiled MJCF are the parameter set's (the one source)."""
    p = load_params("table1")
    bd = body_data(p)
    assert bd.rotor_wheel == (p.wheel_mass, p.wheel_spin_inertia, p.wheel_diametral_inertia)
    assert bd.rotor_leg == (p.leg_mass, p.leg_axial_inertia)
    assert bd.stator[0] == p.stator_mass and bd.rotor[0] == p.rotor_mass and bd.rotor[2] == p.rotor_polar_inertia
    assert bd.gear == (p.steer_input_mass, p.steer_input_inertia)
    assert bd.stator_wheel[:2] == (p.stator_wheel_mass, p.stator_wheel_spin_inertia)
    assert math.isclose(bd.total_mass(), p.translating_mass, rel_tol=1e-12)


@pytest.mark.parametrize("table", ["table1", "table3", "table3_actuated"])
def test_on_the_axis_kanes_equations_are_the_corrected_models(table):
    """Stator on the axis, no tilt, rolling without slip, phi and alpha free, vertical pipe with
    gravity: the mass matrix is diag(m_phi, m_alpha) and the forcing (T_m - h_phi, T_s - h_alpha)
    of the corrected 4-state model, to 1e-10 (measured 1e-12: the velocity-product terms come
    from Richardson-extrapolated differences); table3_actuated adds the motors' reflected
    inertias and the contact patches' scrub (linear at alpha_dot 0.4, saturated at 2 rad/s)."""
    p = load_params(table)
    k3 = Kane3D(p, contact="rolling", pipe="vertical", gravity=True)
    cm = CorrectedModel(p, pipe="vertical", gravity=True)
    for phid, a, ad, phi in [(7.0, 0.3, 0.4, 0.2), (20.0, 0.8, -1.0, 1.3), (3.0, -0.5, 2.0, 0.0), (0.5, 1.2, 0.0, 0.5)]:
        M, f, w, _ = k3.equations(np.array([0.0, 0.0, 0.3]), np.eye(3), phi, a, np.array([phid, ad]),
                                  T_m=0.5, T_s=0.01)
        x = np.array([phi, phid, a, ad])
        m = cm.mass(x)
        np.testing.assert_allclose(M, np.diag(m), rtol=0, atol=1e-10 * m.max())
        np.testing.assert_allclose(f, np.array([0.5, 0.01]) - cm.bias(x), rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(w[[0, 1, 3, 4, 5]], 0.0, atol=1e-12)       # nothing moves across
        assert math.isclose(w[2], cm.axial_velocity(x), rel_tol=1e-12)


@pytest.mark.parametrize("table, alpha, omega, pipe, gravity", [
    ("table3", 0.3, 10.0, "horizontal", False),
    ("table1", 0.8, 20.0, "horizontal", True),
    ("table3", -0.3, 5.0, "vertical", True),
])
def test_rolling_transverse_exponents_are_phi_dot_times_eig_A(table, alpha, omega, pipe, gravity):
    """With inertia, springs, gravity and the speed servo, rolling without slip leaves the stator's
    offset and tilt no velocities of their own: the linearisation is block-triangular and the
    transverse exponents are phi_dot * eig(A) of the kinematic model (docs/stability.md), to 1e-6
    (finite differences of the state equations, step 1e-6). The speed servo's mode is the only other."""
    p = load_params(table)
    lin = Kane3D(p, contact="rolling", pipe=pipe, gravity=gravity).screw(omega, alpha)
    kin = floquet_exponents(RollingGeometry.from_params(p), alpha).kappa * omega
    tr = np.sort_complex(lin.transverse())
    ref = np.sort_complex(kin[np.abs(kin) > 1e-9])
    np.testing.assert_allclose(tr, ref, rtol=1e-6)
    assert sorted(lin.kinds) == ["neutral", "offset/tilt", "offset/tilt", "offset/tilt", "offset/tilt", "speed"]
    assert np.abs(lin.steady["offset"]).max() < 1e-12        # rolling: on the axis even under gravity


def test_creep_variant_without_inertia_is_the_creep_model():
    """Lateral creep with every mass and inertia scaled by 1e-4 and the leg dampers off: the
    exponents of the offset and tilt are those of rolling.creep_matrix (springs and creep, no
    inertia) to 1e-6 (measured 1e-8); with the real masses and dampers they move by 6e-4 at
    10 rad/s (inertia 1.6e-4, leg damping 4.7e-4)."""
    from dataclasses import replace

    p = load_params("table3")
    ref = creep_exponents(RollingGeometry.from_params(p), 0.3, 10.0, p.spring_stiffness, p.normal_force, CREEP_T3)
    k3 = Kane3D(p, contact="creep", creep=CREEP_T3)
    real = k3.screw(10.0, 0.3).transverse()
    bd = k3.bd
    scale = lambda t: tuple(v * 1e-4 for v in t)  # noqa: E731
    k3.bd = replace(bd, stator=scale(bd.stator), rotor=scale(bd.rotor), gear=scale(bd.gear),
                    rotor_leg=scale(bd.rotor_leg), rotor_wheel=scale(bd.rotor_wheel),
                    stator_leg=scale(bd.stator_leg), stator_wheel=scale(bd.stator_wheel), leg_damping=(0.0, 0.0))
    light = k3.screw(10.0, 0.3, speed_bandwidth=math.inf).transverse()[:4]   # the whirls: the slips relax at -1e8
    np.testing.assert_allclose(np.sort_complex(light), np.sort_complex(ref), rtol=1e-6)
    assert 1e-5 < abs(real[0] / ref[0] - 1.0) < 3e-3


def test_cli_stability_kane_prints_steady_motion_mode_and_verdict(capsys):
    from pipesim.cli.main import main

    assert main(["stability", "--params", "table3", "--speed", "10", "--alpha", "0.3", "--plant", "kane"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("plant kane (3-D dynamics, no slip)")
    assert lines[1].startswith("steady motion: stator offset (0.0000, 0.0000) mm")
    assert lines[-3].startswith("mode of the largest growth") and "L theta_x 1 mm" in lines[-3]
    assert lines[-2].startswith("largest growth rate: 4.84")
    assert lines[-1] == "unstable"


@pytest.mark.parametrize("table, omega, alpha", [("table3", 10.0, 0.3), ("table1", 5.0, 0.8), ("table3", 10.0, -0.3)])
def test_kane_creep_model_matches_mujocos_linearisation(table, omega, alpha):
    """Leading exponent of the dynamic model with MuJoCo's lateral creep (B / R read at the
    operating point, nothing fitted) against MuJoCo's Floquet exponent, at three operating
    points (the third screws the other way: another mode grows). 1.5 % of the eigenvalue's
    magnitude: MuJoCo's soft friction constraint lowers the growth by about 0.65 omega tau and
    raises the whirl frequency by about 2.5 omega tau (tau = 1 ms its contact time constant;
    0.6-0.7 % and 2 % at 10 rad/s; the difference halves with tau, docs/stability.md), which
    the creep law B / R does not describe; inertia itself moves the exponent by 2e-4."""
    from pipesim.stability.held import HeldScrew, OperatingPoint
    from pipesim.stability.mujoco_linear import floquet

    p = load_params(table)
    fl = floquet(p, OperatingPoint(omega, alpha))
    top = fl.physical()[0]
    held = HeldScrew(p, OperatingPoint(fl.omega, alpha))
    held.start(0.1)
    lin = Kane3D(p, contact="creep", creep=held.creep_coefficients()).screw(fl.omega, alpha)
    s = lin.rates[0]
    assert lin.kinds[0] == "offset/tilt" and s.real > 1.0
    mj = complex(fl.rates[top].real, abs(fl.rates[top].imag))
    model = complex(s.real, abs(s.imag))
    print(table, omega, alpha, mj, model, abs(mj - model) / abs(model))
    assert abs(mj - model) < 0.015 * abs(model)


def test_committed_sweep_sample_is_reproduced():
    """docs/kane3d_sweep.csv (scripts/kane3d_study.py): one row recomputed from its own creep
    coefficients (the 3-D model is deterministic: 1e-6), and the claims docs/stability.md makes
    of the whole table: MuJoCo's leading eigenvalue within 1.5 % of the 3-D creep model's up to
    10 rad/s (2.5 % at 2 rad/s with gravity across the pipe) and 4 % at 20-40 rad/s, its growth
    the lower from 5 rad/s up, by at most 1.8 omega tau (tau = 1 ms), and where gravity acts
    across the pipe the steady sag of MuJoCo's orbit (offset and tilt) within 4 % of the model's."""
    import csv
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "docs" / "kane3d_sweep.csv"
    with open(path, newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if not r.get("mujoco_error")]
    assert len(rows) >= 50
    one = next(r for r in rows if r["table"] == "table3" and r["alpha"] == "0.3" and r["pipe"] == "horizontal"
               and r["gravity"] == "0" and abs(float(r["speed"]) - 10.0) < 0.1)
    p = load_params("table3")
    c = [float(one["creep_rotor_wheel"])] * 3 + [float(one["creep_stator_wheel"])] * 3
    s = Kane3D(p, contact="creep", creep=c).screw(float(one["speed"]), 0.3).rates[0]
    assert abs(s.real / float(one["kane_creep_growth"]) - 1.0) < 1e-6
    for r in rows:
        w, err = float(r["speed"]), float(r["eig_error_mujoco_kane_creep"])
        across = r["gravity"] == "1" and r["pipe"] == "horizontal"
        assert err < (0.04 if w > 15 else 0.025 if (across and w < 3) else 0.015), r
        if w > 4:
            deficit = 1.0 - float(r["ratio_mujoco_kane_creep"])
            assert 0.0 < deficit < 1.8 * w * 1e-3, r
        if r["gravity"] == "1" and r["pipe"] == "horizontal":
            mj = np.hypot(float(r["mujoco_offset_x"]), float(r["mujoco_offset_y"]))
            k3 = np.hypot(float(r["kane_offset_x"]), float(r["kane_offset_y"]))
            assert abs(mj / k3 - 1.0) < 0.04, r
            mt = np.hypot(float(r["mujoco_tilt_x"]), float(r["mujoco_tilt_y"]))
            kt = np.hypot(float(r["kane_tilt_x"]), float(r["kane_tilt_y"]))
            assert abs(mt / kt - 1.0) < 0.04, r


def test_kalker_creep_brings_a_critical_speed():
    """A creep force that falls with the rolling speed (c_i = C / v_i) with k / C twice the
    quasi-static threshold: the creep model without inertia decays at every speed, the 3-D model
    decays at 100 rad/s and grows at 160 (critical speed 128 rad/s, docs/kane3d_kalker.csv; the
    values there reproduced to 1e-6)."""
    import csv
    from pathlib import Path

    from pipesim.stability.rolling import rolling_speed_creep_threshold

    p = load_params("table3")
    geo = RollingGeometry.from_params(p)
    thr = rolling_speed_creep_threshold(geo, 0.3, p.normal_force / p.spring_stiffness)
    C = p.spring_stiffness / (2.0 * thr)
    v = np.array([geo.R / math.cos(0.3)] * 3 + [geo.R * math.tan(0.3)] * 3)
    path = Path(__file__).resolve().parents[1] / "docs" / "kane3d_kalker.csv"
    with open(path, newline="") as fh:
        table = {float(r["speed"]): float(r["kane_growth"]) for r in csv.DictReader(fh)
                 if r["alpha"] == "0.3" and abs(float(r["k_over_C"]) / (2.0 * thr) - 1.0) < 1e-9}
    for w, sign in ((100.0, -1.0), (160.0, 1.0)):
        c = C / (v * w)
        s = Kane3D(p, contact="creep", creep=c).screw(w, 0.3).largest_growth()
        assert sign * s > 1.0
        assert abs(s / table[w] - 1.0) < 1e-6
        assert creep_exponents(geo, 0.3, w, p.spring_stiffness, p.normal_force, c)[0].real < -20.0
