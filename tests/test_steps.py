"""Validation steps: declared in a scenario, refused clearly when wrong, executed into Results."""

from __future__ import annotations

import numpy as np
import pytest

from pipesim.errors import ConfigError
from pipesim.study.scenarios import load_scenario, scenario_from_mapping
from pipesim.study.steps import STEPS, _function, run_step

BASE = {"name": "mine", "defaults": {"params": "table1", "t_end": 0.2, "reference": "eq50"},
        "runs": [{"id": "a", "controller": "smc"}]}


def _with(validation, runs=None):
    d = dict(BASE, validation=validation)
    if runs is not None:
        d["runs"] = runs
    return d


def test_a_step_is_parsed_with_its_quick_horizon():
    v = [{"id": "inv", "step": "inverse_dynamics", "base": "a", "t_end": 0.1, "quick": {"t_end": 0.05}}]
    assert scenario_from_mapping(_with(v)).validation[0].t_end == 0.1
    sc = scenario_from_mapping(_with(v), quick=True)
    assert sc.validation[0].t_end == 0.05
    assert sc.validation[0].result_ids == ("inv_paper", "inv_corrected")
    # without t_end the step takes its base run's horizon
    v0 = [{"id": "inv", "step": "inverse_dynamics", "base": "a"}]
    assert scenario_from_mapping(_with(v0)).validation[0].t_end == 0.2


@pytest.mark.parametrize("validation, match", [
    ([{"id": "v", "step": "nope", "base": "a"}], r"validation 'v': key 'step' must be one of steered_comparison, "
                                                 r"inverse_dynamics, obstacle_bypass, obstacle_bypass_stator, got 'nope'"),
    ([{"id": "v", "step": "inverse_dynamics", "base": "zz"}], r"validation 'v': key 'base' must name a run, got 'zz'"),
    ([{"id": "v", "step": "inverse_dynamics", "base": "a", "colour": 1}], r"validation 'v': key 'colour' is unknown"),
    ([{"id": "V!", "step": "inverse_dynamics", "base": "a"}], r"validation\[0\] key 'id' must be a lower-case slug"),
    ([{"id": "v", "step": "inverse_dynamics", "base": "a", "t_end": -1.0}], r"key 't_end' must be > 0, got -1.0"),
    ([{"id": "v", "step": "inverse_dynamics", "base": "a", "quick": {"offsets": [1]}}],
     r"key 'quick' must be a table of t_end"),
    ({"id": "v"}, r"key 'validation' must be an array of tables"),
])
def test_bad_steps_are_refused_by_key(validation, match):
    with pytest.raises(ConfigError, match=match):
        scenario_from_mapping(_with(validation))


def test_a_result_id_taken_by_a_run_is_refused():
    runs = [{"id": "a", "controller": "smc"}, {"id": "inv_paper", "controller": "smc"}]
    with pytest.raises(ConfigError, match=r"result id 'inv_paper' is already taken"):
        scenario_from_mapping(_with([{"id": "inv", "step": "inverse_dynamics", "base": "a"}], runs))


@pytest.mark.parametrize("name", sorted(STEPS))
def test_every_step_names_a_function(name):
    assert callable(_function(name))


def test_inverse_dynamics_step_follows_the_reference_exactly():
    sc = scenario_from_mapping(_with([{"id": "inv", "step": "inverse_dynamics", "base": "a"}]))
    res = run_step(sc.validation[0], sc)
    assert list(res) == ["inv_paper", "inv_corrected"]
    for r in res.values():
        assert r.ok and r.t.shape == (701,) and r.t[-1] == pytest.approx(0.2)
        assert np.max(np.abs(r.errors())) == 0.0  # x is the reference itself
        assert np.all(np.isfinite(r.u))
        assert r.manifest["validation"]["step"] == "inverse_dynamics"


def test_shipped_studies_declare_the_steps_the_claims_read():
    assert [v.step for v in load_scenario("adams_study").validation] == ["steered_comparison"]
    assert [v.step for v in load_scenario("matlab_study").validation] == ["inverse_dynamics"]


def test_steered_step_is_the_dynamics_comparison_recorded_as_runs():
    """Same T_m profile, steering law, plants and x0 as validation.dynamics_comparison: the same states."""
    from pipesim.study.scenarios import build_params
    from pipesim.study.validation import dynamics_comparison

    sc = load_scenario("adams_study", quick=True)
    vspec = sc.validation[0].__class__(id="steered", step="steered_comparison", base="smc_corrected", t_end=0.1)
    res = run_step(vspec, sc)
    ref = dynamics_comparison(build_params(sc.run("smc_corrected")), "vertical", t_end=0.1, against="corrected")
    # identical arithmetic on both paths; 1e-12 leaves room only for floating-point reordering
    np.testing.assert_allclose(res["steered_mujoco"].x, ref["series"]["x_mujoco"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res["steered_corrected"].x, ref["series"]["x_model"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res["steered_corrected"].channels["z"], ref["series"]["z_model"], rtol=0, atol=1e-12)
    assert res["steered_paper"].ok
    # the MuJoCo part records the plant it ran on (no loads, default options): pipesim video films it
    from pipesim.runs import RunSpec
    from pipesim.runs.execute import build_plant

    spec = RunSpec.from_mapping(res["steered_mujoco"].manifest["plant_run"])
    assert (spec.plant, spec.drag, spec.disturbance, dict(spec.plant_options)) == ("mujoco", "none", "none", {})
    plant = build_plant(spec)
    plant.reset(res["steered_mujoco"].x[0])
    for u in res["steered_mujoco"].u[:20]:
        plant.step(u)
    np.testing.assert_array_equal(plant.state, res["steered_mujoco"].x[20])   # MuJoCo retraces it exactly
