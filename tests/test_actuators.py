"""Motor armature, torque-speed limits and the wheels' contact-patch scrub: options of the
parameter sets, off by default, the same in the MuJoCo plant and the corrected model.

Every comparison states its tolerance and the reason beside it; "measured" values are at the
time of writing.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from pipesim.dynamics import CorrectedModel
from pipesim.dynamics.actuators import MotorLimits
from pipesim.errors import ParameterError
from pipesim.params import ACTUATOR_FIELDS, load_params, with_overrides
from pipesim.plants.analytic import AnalyticPlant
from pipesim.plants.mujoco_plant import MujocoPlant
from pipesim.study import validation as mv

T3 = load_params("table3")
ARMATURE = {"rotor_motor_inertia": 1e-6, "rotor_gear_ratio": 50.0, "steer_motor_inertia": 5e-8,
            "steer_gear_ratio": 100.0}
PATCH = {"contact_patch_radius": 1e-3}


# ---- parameters ------------------------------------------------------------------------------
def test_defaults_are_off_and_leave_the_model_as_it_was():
    """Table 3 has none of the options: zero armature, point contacts (condim 3, no torsional
    coefficient), unlimited motors, and its manifest dict (hence run keys) without the new keys."""
    assert T3.rotor_armature == T3.steer_armature == 0.0 and T3.scrub_torque_max == 0.0
    assert T3.torque_limits == (math.inf, math.inf) and not T3.has_motor_limits
    assert not set(ACTUATOR_FIELDS) & set(T3.as_dict())
    plant = MujocoPlant(T3, pipe="horizontal", gravity=False)
    m = plant.model
    assert m.dof_armature[plant.idx.rotor_dof] == 0.0 and m.dof_armature[plant.idx.input_dof] == 0.0
    wheels = [m.geom(f"{kind}_wheel_{k}_collision").id for kind in ("rotor", "stator") for k in range(3)]
    assert set(m.geom_condim[wheels]) == {3} and not m.geom_friction[wheels, 1].any()
    assert not m.actuator_forcelimited.any() and plant.scrub_velocity == math.inf


def test_actuated_set_values():
    """The shipped set: joint-side limits n T_stall, w_0 / n; armatures n^2 J_m; 0.015 N m of scrub per wheel."""
    p = load_params("table3_actuated")
    assert p.torque_limits == pytest.approx((5.0, 0.8)) and p.speed_limits == pytest.approx((20.0, 15.0))
    assert p.rotor_armature == pytest.approx(2.5e-3) and p.steer_armature == pytest.approx(5e-4)
    assert p.scrub_torque_max == pytest.approx(0.015)
    for key in ("rotor_motor_inertia", "contact_patch_radius"):
        assert key in p.as_dict()
    plant = MujocoPlant(p, pipe="horizontal", gravity=False)
    m = plant.model
    assert m.dof_armature[plant.idx.rotor_dof] == pytest.approx(2.5e-3)
    assert m.dof_armature[plant.idx.input_dof] == pytest.approx(5e-4)
    np.testing.assert_allclose(m.actuator_forcerange[:2], [[-5.0, 5.0], [-0.8, 0.8]])
    g = m.geom("rotor_wheel_0_collision").id
    assert m.geom_condim[g] == 4 and m.geom_friction[g, 1] == pytest.approx(1e-3)


def test_bad_options_are_refused():
    with pytest.raises(ParameterError, match="rotor_no_load_speed needs rotor_stall_torque > 0"):
        with_overrides(T3, {"rotor_no_load_speed": 100.0})
    with pytest.raises(ParameterError, match="contact_patch_radius 0.02 must be smaller than wheel_radius"):
        with_overrides(T3, {"contact_patch_radius": 0.02})
    with pytest.raises(ParameterError, match="steer_gear_ratio must be > 0"):
        with_overrides(T3, {"steer_gear_ratio": 0.0})


def test_torque_speed_band():
    """Box |T| <= n T_stall cut by the line T_max (1 - q_dot / q_dot_0): driving with the motion
    the torque falls to zero at the no-load speed, braking against it the full T_max is there."""
    lim = MotorLimits(load_params("table3_actuated"))
    assert lim.band_scalar(0.0, 0.0) == pytest.approx((-5.0, 5.0, -0.8, 0.8))
    lo, hi, lo_s, hi_s = lim.band_scalar(10.0, -7.5)     # half the no-load speeds
    assert (lo, hi) == pytest.approx((-5.0, 2.5)) and (lo_s, hi_s) == pytest.approx((-0.4, 0.8))
    assert lim.band_scalar(30.0, 0.0)[1] == pytest.approx(-2.5)   # beyond no-load: it must brake
    x = np.array([[0.0, 10.0, 0.3, -7.5], [0.0, 0.0, 0.3, 0.0]])
    np.testing.assert_allclose(lim.apply_array(x, np.array([[9.0, -9.0], [-9.0, 0.1]])),
                               [[2.5, -0.4], [-5.0, 0.1]])
    assert lim.apply_scalar(x[0], (9.0, -9.0)) == pytest.approx((2.5, -0.4))


# ---- MuJoCo against the corrected model ---------------------------------------------------
@pytest.mark.mujoco
@pytest.mark.parametrize("pipe, gravity", [("horizontal", False), ("vertical", True)])
def test_armature_against_corrected_model(pipe, gravity):
    """Both drives' reflected inertias (2.5e-3 on phi, 5e-4 on alpha): the validation scenario
    (T_m steps, alpha 0.3 -> 0.6) within the 3 % of the plain tests, as the armature is the same
    joint-space term in both. Measured: <= 0.09 %."""
    r = mv.dynamics_comparison(with_overrides(T3, ARMATURE), pipe, gravity=gravity)
    for key in ("phi_rrms", "phi_dot_rrms", "alpha_rrms", "z_rrms"):
        assert r[key] < 0.03, (key, r[key])


@pytest.mark.mujoco
def test_armature_open_loop_steering():
    """Open loop (the analytic run's T_s replayed): the armature slows the steering's growth
    (34 -> 2 1/s at 10 rad/s; the corrected model amplifies a 1e-6 rad change of alpha(0) 5.0-fold
    over the 2 s, against 13170-fold without it), so even Table 3 replays within 3 %. Measured:
    phi 0.04, phi_dot 0.07, alpha 0.10, z 0.02 %."""
    assert mv.open_loop_sensitivity(with_overrides(T3, ARMATURE), "horizontal", gravity=False) < 10
    r = mv.dynamics_comparison(with_overrides(T3, ARMATURE), "horizontal", gravity=False, steering="open")
    for key in ("phi_rrms", "phi_dot_rrms", "alpha_rrms", "z_rrms"):
        assert r[key] < 0.03, (key, r[key])


@pytest.mark.mujoco
def test_scrub_is_mujocos_creep_law():
    """Rotor at rest, constant T_s below the patches' bound 3 x 0.015 N m: MuJoCo's torsional
    friction creeps at alpha_dot = T_s / c with c the plant's own sum of B / R over the torsional
    rows (within 1 %: measured 0.01 %), and the corrected model with the plant's scrub_velocity
    gives the same rate (1 %)."""
    p = with_overrides(T3, PATCH)
    plant = MujocoPlant(p, pipe="horizontal", gravity=False)
    cm = CorrectedModel(p, pipe="horizontal", gravity=False, scrub_velocity=plant.scrub_velocity)
    ana = AnalyticPlant(cm, control_dt=plant.control_dt)
    for ts in (0.01, 0.03):
        plant.reset(np.array([0.0, 0.0, 0.3, 0.0]))
        ana.reset(np.array([0.0, 0.0, 0.3, 0.0]))
        for _ in range(200):
            plant.step((0.0, ts))
            ana.step((0.0, ts))
        assert plant.state[3] == pytest.approx(ts / plant.scrub_damping, rel=0.01)
        assert ana.state[3] == pytest.approx(plant.state[3], rel=0.01)


@pytest.mark.mujoco
def test_scrub_against_corrected_model_horizontal():
    """Contact patches on the bare steering (no armature), zero gravity: within 3 %. Measured
    phi 1.3 %, phi_dot 2.1 %, alpha 0.6 %: larger than without patches (0.6 %) because the
    scrub creep (rate 4e4 1/s against m_alpha = 1.8e-6) magnifies the plants' small differences
    in alpha_dot. Gravity is left out: in the vertical pipe this bare-steering case loses the
    wall at 1.57 s in MuJoCo (the stator's offset and tilt grow at 41 1/s)."""
    r = mv.dynamics_comparison(with_overrides(T3, PATCH), "horizontal", gravity=False)
    for key in ("phi_rrms", "phi_dot_rrms", "alpha_rrms", "z_rrms"):
        assert r[key] < 0.03, (key, r[key])


@pytest.mark.mujoco
def test_armature_and_scrub_against_corrected_model_vertical():
    """Armature and patches together, climbing (the axial load shares the elliptic cone with the
    torsional bound, which the model ignores; the creep below the bound is unaffected): within 3 %.
    Measured: <= 0.27 %."""
    r = mv.dynamics_comparison(with_overrides(T3, {**ARMATURE, **PATCH}), "vertical", gravity=True)
    for key in ("phi_rrms", "phi_dot_rrms", "alpha_rrms", "z_rrms"):
        assert r[key] < 0.03, (key, r[key])


@pytest.mark.parametrize("plant_name", ["analytic", pytest.param("mujoco", marks=pytest.mark.mujoco)])
def test_limits_are_applied_and_recorded(plant_name):
    """The plant and the runner apply the parameters' torque-speed band on either plant and records every
    clipped sample (nothing is clipped unrecorded): the applied u is the band at the sampled state
    applied to the demand, exactly; the manifest names the limits. SMC on Eq. 61 asks for more than
    a 0.1 N m rotor motor gives."""
    from pipesim.simulate import simulate
    from pipesim.controllers import make_controller
    from pipesim.dynamics import make_model
    from pipesim.references import make_reference

    p = with_overrides(load_params("table3_actuated"), {"rotor_stall_torque": 0.002})
    model = make_model("corrected", p)
    plant = (AnalyticPlant(model) if plant_name == "analytic" else MujocoPlant(p, pipe="vertical"))
    res = simulate(plant, make_controller("smc", model=model), make_reference("eq61"), t_end=0.05)
    demand = np.stack([res.channels["T_m_demand"], res.channels["T_s_demand"]], axis=1)
    lim = MotorLimits(p)
    np.testing.assert_array_equal(res.u, lim.apply_array(res.x, demand))
    assert res.channels["T_m_saturated"].sum() > 0
    np.testing.assert_array_equal(res.channels["T_m_saturated"], (res.u[:, 0] != demand[:, 0]).astype(float))
    assert res.manifest["motor_limits"] == {"torque_max": [0.1, 0.8], "no_load_speed": [20.0, 15.0]}
    # the plant applied the same band (idempotent) and counted the same intervals (the last row's u is not applied)
    assert plant.saturated == [int(res.channels["T_m_saturated"][:-1].sum()), int(res.channels["T_s_saturated"][:-1].sum())]
    assert res.manifest["plant"]["motor_limits"]["saturated_intervals"] == plant.saturated
    if plant_name == "mujoco":
        np.testing.assert_allclose(res.channels["motor_torque"], res.u[:, 0], rtol=0, atol=0)


@pytest.mark.mujoco
def test_plants_clip_inputs_given_directly():
    """Stepped without the runner (as the envelope's hold loop does), both plants clip to the band
    and count: 9 N m asked at rest gives the 5 N m of a 50:1 gear on a 0.1 N m motor."""
    p = load_params("table3_actuated")
    for plant in (MujocoPlant(p, pipe="horizontal", gravity=False),
                  AnalyticPlant(CorrectedModel(p, pipe="horizontal", gravity=False))):
        plant.reset(np.zeros(4))
        plant.step((9.0, 0.0))
        assert plant.saturated == [1, 0]
        if isinstance(plant, MujocoPlant):
            assert plant.data.ctrl[0] == 5.0
        else:   # phi_ddot = 5 N m / m_phi(0), less K_f phi_dot (0.16 % over the interval)
            assert plant.state[1] == pytest.approx(5.0 / plant.model.mass_phi(0.0) * plant.control_dt, rel=5e-3)


def _csv_rows(name):
    import csv
    from pathlib import Path

    with open(Path(__file__).resolve().parent.parent / "docs" / name) as f:
        return list(csv.DictReader(f))


def test_growth_table_sample():
    """docs/actuators_growth.csv (scripts/actuators_study.py): the corrected model's steering growth
    of two rows again, to the 4 digits written."""
    rows = {(r["variant"], r["omega"], r["alpha"]): r for r in _csv_rows("actuators_growth.csv")}
    from pipesim.study.actuators import steering_growth

    r = rows[("table3", "10", "0.3")]
    assert steering_growth(T3, 10.0, 0.3)["growth"] == pytest.approx(float(r["growth_model"]), rel=1e-3)
    r = rows[("table3_actuated", "10", "0.8")]
    p = load_params("table3_actuated")
    got = steering_growth(p, 10.0, 0.8)   # growth without scrub and breakaway do not depend on the creep
    assert got["growth_no_scrub"] == pytest.approx(float(r["growth_model_no_scrub"]), rel=1e-3)
    assert got["breakaway"] == pytest.approx(float(r["breakaway"]), rel=1e-3)


@pytest.mark.mujoco
def test_budget_table_sample():
    """docs/actuators_budget.csv: the ADAMS study's SMC on MuJoCo with table3_actuated again
    (peak and RMS T_s, phi error RMS to the 4 digits written; the run is deterministic)."""
    from pipesim.study.actuators import controller_budget

    r = next(r for r in _csv_rows("actuators_budget.csv") if r["variant"] == "table3_actuated" and r["controller"] == "smc")
    got = controller_budget(load_params("table3_actuated"), "smc")
    for key in ("Ts_peak", "Ts_rms", "phi_err_rms"):
        assert got[key] == pytest.approx(float(r[key]), rel=1e-3), key


@pytest.mark.mujoco
def test_run_builds_the_controller_model_with_the_plants_scrub_creep():
    """A run on MuJoCo with contact patches gives the controller's corrected model the plant's own
    creep rate (MuJoCo's soft torsional friction): with the model's near-dry default 0.05 rad/s the
    ADAMS study's SMC over-cancels the scrub at small alpha_dot and alpha drifts (measured: 0.36 rad
    in 1 s; docs/actuators.md)."""
    from pipesim.runs.execute import build_run
    from pipesim.runs.spec import RunSpec

    built = build_run(RunSpec(params="table3_actuated", plant="mujoco", controller="smc", reference="eq61",
                              t_end=0.01))
    assert built.controller.model.scrub_velocity == built.plant.scrub_velocity == pytest.approx(0.478, rel=1e-2)
    analytic = build_run(RunSpec(params="table3_actuated", plant="analytic", controller="smc", reference="eq61",
                                 t_end=0.01))
    assert analytic.controller.model.scrub_velocity == analytic.plant.model.scrub_velocity == 0.05
