"""The obstacle-bypass study on MuJoCo: the fixed pitch hits the deposits, the planned pitch keeps its clearance."""

from __future__ import annotations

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
    if fixed["deposits_in_plant"]:
        assert fixed["contacts"] >= 1
    else:   # the plant ran without the deposits: the recorded rotor paths cross their footprints
        assert {o["deposit"] for o in fixed["overlaps"] if o["wheel"].startswith("rotor")} == {0, 1, 2, 3, 4}
    for part in ("planned_smc", "planned_fl"):
        res = out[f"bypass_{part}"]
        b = res.manifest["bypass"]
        assert res.ok
        assert b["planned_clearance_rotor"] >= 0.003
        assert b["recorded_clearance_rotor"] >= 0.5 * b["planned_clearance_rotor"], part
        assert b["overlaps"] == [] and b["z_end"] >= 0.399   # at the goal: 0.4 m within 1 mm


def test_a_deposit_on_a_stator_line_is_climbed_not_avoided(bypass):
    _, out = bypass
    b = out["bypass_stator_planned_smc"].manifest["bypass"]
    assert b["recorded_clearance_rotor"] >= 0.5 * b["planned_clearance_rotor"] > 0
    assert [(o["wheel"], o["deposit"]) for o in b["overlaps"]] == [("stator_1", 5)]
    assert out["bypass_stator_planned_smc"].manifest["reference_plan"]["climbs"][0]["deposit"] == 5


def test_the_study_is_reproduced_and_draws_its_figures(bypass, tmp_path):
    from pipesim.study.figure_registry import figure_function

    sc, out = bypass
    assert "obstacle_bypass" in STUDY_SCENARIOS
    for kind in sc.figures:
        png = figure_function(kind)(sc, out, tmp_path)
        assert png.exists() and png.stat().st_size > 10_000
