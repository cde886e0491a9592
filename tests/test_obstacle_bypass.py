"""The obstacle-bypass study on MuJoCo: the fixed pitch hits the deposits, the planned pitch keeps its clearance."""

from __future__ import annotations

import numpy as np
import pytest

from pipesim.study.reproduce import STUDY_SCENARIOS
from pipesim.study.scenarios import load_scenario
from pipesim.study.steps import run_step


@pytest.fixture(scope="module")
def bypass():
    sc = load_scenario("obstacle_bypass")
    out = {}
    for v in sc.validation:
        out.update(run_step(v, sc))
    return sc, out


def test_fixed_pitch_hits_and_planned_pitch_keeps_half_its_clearance(bypass):
    _, out = bypass
    fixed = out["bypass_fixed_smc"].manifest["bypass"]
    assert fixed["deposits_in_plant"]
    assert fixed["contacts"] >= 1 and fixed["contact_list"][0]["wheel"].startswith("rotor")
    assert fixed["contact_list"][0]["deposit"] in range(5) and fixed["peak_contact_force"] > 0
    for part in ("planned_smc", "planned_fl"):
        res = out[f"bypass_{part}"]
        b = res.manifest["bypass"]
        assert res.ok
        assert b["planned_clearance_rotor"] >= 0.003
        assert b["recorded_clearance_rotor"] >= 0.5 * b["planned_clearance_rotor"], part
        assert b["contacts"] == 0 and b["overlaps"] == [] and b["z_end"] >= 0.399   # at the goal within 1 mm


def test_the_contact_happens_where_the_kinematics_say(bypass):
    """The fixed pitch's first contact (rotor wheel 0 on the cap, deposit 0) starts between the time
    the reference's wheel path comes within the wheel's reach of the footprint (the planner's
    conservative prism: the cap's full height over its base) and the time the contact point enters
    the footprint (a cap is lower at its rim, so the sphere touches it later than the prism)."""
    from pipesim import load_params
    from pipesim.planning.geometry import WheelLayout, deposit_distance, wheel_reach
    from pipesim.study.bypass import bypass_pipe, bypass_references

    _, out = bypass
    first = out["bypass_fixed_smc"].manifest["bypass"]["contact_list"][0]
    assert (first["wheel"], first["deposit"]) == ("rotor_0", 0)
    p, pipe = load_params("table3"), bypass_pipe("obstacle_bypass")
    fixed, _ = bypass_references(p, pipe)
    lay = WheelLayout.of(p, pipe)
    dep = pipe.deposits[0]
    zr, th = lay.rotor_paths(fixed.check.z, fixed.check.phi)
    dist = deposit_distance(dep, zr[:, 0], th[:, 0], lay.radius)
    t_reach = fixed.check.t[np.argmax(dist < wheel_reach(lay.wheel_radius, dep.height))]
    t_enter = fixed.check.t[np.argmax(dist < 0)]
    assert t_reach <= first["t"] <= t_enter


def test_a_deposit_on_a_stator_line_is_climbed_not_avoided(bypass):
    _, out = bypass
    b = out["bypass_stator_planned_smc"].manifest["bypass"]
    assert b["recorded_clearance_rotor"] >= 0.5 * b["planned_clearance_rotor"] > 0
    assert [(o["wheel"], o["deposit"]) for o in b["overlaps"]] == [("stator_1", 5)]
    assert {(c["wheel"], c["deposit"]) for c in b["contact_list"]} == {("stator_1", 5)}
    assert b["climbs"] >= 1                                                               # the leg climbs it
    assert out["bypass_stator_planned_smc"].manifest["reference_plan"]["climbs"][0]["deposit"] == 5


def test_the_study_is_reproduced_and_draws_its_figures(bypass, tmp_path):
    from pipesim.study.figure_registry import figure_function

    sc, out = bypass
    assert "obstacle_bypass" in STUDY_SCENARIOS
    for kind in sc.figures:
        png = figure_function(kind)(sc, out, tmp_path)
        assert png.exists() and png.stat().st_size > 10_000
