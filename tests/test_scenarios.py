"""Scenarios: every shipped scenario validates and runs in its quick form; bad files are refused clearly."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from pipesim.errors import ConfigError
from pipesim.runs import build_run, execute
from pipesim.study.scenarios import builtin_scenarios, load_scenario

SHIPPED = ("adams_study", "fluid_vs_empty", "matlab_study")


def test_the_three_studies_are_shipped():
    assert set(SHIPPED) <= set(builtin_scenarios())


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("quick", [False, True])
def test_shipped_scenario_validates(name, quick):
    sc = load_scenario(name, quick=quick)
    assert sc.name == name and sc.runs and sc.figures
    assert len(set(sc.ids)) == len(sc.ids)
    for r in sc.runs:
        assert r.t_end > 0 and r.control_dt > 0
        # a whole number of control intervals, as the runner requires
        assert abs(round(r.t_end / r.control_dt) * r.control_dt - r.t_end) < 1e-9
    full = load_scenario(name)
    if quick:
        assert max(r.t_end for r in sc.runs) < min(r.t_end for r in full.runs)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenario_runs_in_quick_form(name):
    """Every run of the quick form executes through simulate and returns a Result with samples."""
    from pipesim.errors import PipesimError

    sc = load_scenario(name, quick=True)
    results = {}
    raised = {}
    for spec in sc.runs:
        if not spec.inputs_from:
            build_run(spec)  # every run builds: plant, controller, reference from the factories
        try:
            res = execute(spec, results=results, metadata={"scenario": name}, wall_limit=60)
        except PipesimError as exc:  # a plant must record a failure in the Result, not raise it
            raised[spec.id] = str(exc)
            continue
        results[spec.id] = res
        assert len(res.t) >= 2 or not res.ok
        assert res.ok or res.failure_cause, f"{spec.id} failed without a cause"
        assert res.manifest["run"] == spec.as_dict() and res.manifest["scenario"] == name
    assert not raised, raised
    # the corrected-model SMC runs of every study reach the end of the quick horizon
    smc = [s for s in sc.runs if s.controller == "smc" and s.plant == "analytic" and s.model == "corrected"]
    assert smc and all(results[s.id].ok and results[s.id].t[-1] == pytest.approx(s.t_end) for s in smc)


def test_quick_overrides_reach_every_run():
    sc = load_scenario("adams_study", quick=True)
    assert {r.t_end for r in sc.runs} == {0.2}
    assert load_scenario("adams_study").run("smc_corrected").t_end == 4.0


def test_replay_run_reuses_recorded_inputs():
    sc = load_scenario("adams_study", quick=True)
    src = execute(sc.run("smc_analytic_corrected").replace(hold="zoh"))
    spec = sc.run("replay_corrected").replace(inputs_from="smc_analytic_corrected", hold="zoh")
    rep = execute(spec, results={"smc_analytic_corrected": src})
    # same plant equations, same held inputs, same start: the replay is the closed-loop run (to rounding)
    n = min(len(rep.t), len(src.t))
    assert n == len(src.t)
    assert np.max(np.abs(rep.x[:n] - src.x[:n])) < 1e-9
    assert np.array_equal(rep.u[: n - 1], src.u[: n - 1])


def test_wall_clock_guard_stops_a_run_cleanly():
    sc = load_scenario("matlab_study", quick=True)
    res = execute(sc.run("smc_corrected"), wall_limit=0.0)
    assert not res.ok and res.failure_cause == "wall-time limit"
    assert len(res.t) >= 1


def _write(tmp_path, body: str):
    p = tmp_path / "s.toml"
    p.write_text(textwrap.dedent(body), encoding="utf-8")
    return p


GOOD = '''
name = "mine"
[defaults]
params = "table1"
t_end = 0.1
[[runs]]
id = "a"
controller = "smc"
'''


def test_a_user_file_loads(tmp_path):
    sc = load_scenario(_write(tmp_path, GOOD))
    assert sc.ids == ("a",) and sc.runs[0].t_end == 0.1


@pytest.mark.parametrize("body, match", [
    (GOOD.replace('controller = "smc"', 'controler = "smc"'), r"run 'a': key 'controler' is unknown"),
    (GOOD.replace('controller = "smc"', 'controller = "pid"'), r"key 'controller' must be one of smc, fl, lqr, steer, none, got 'pid'"),
    (GOOD.replace("t_end = 0.1", 't_end = "long"'), r"key 't_end' must be a finite number, got 'long' \(str\)"),
    (GOOD.replace("t_end = 0.1", "t_end = -1.0"), r"key 't_end' must be > 0, got -1.0"),
    (GOOD + '[[runs]]\nid = "a"\n', r"run id 'a' appears twice"),
    (GOOD + '[[runs]]\nid = "b"\ninputs_from = "zz"\n', r"key 'inputs_from' must name an earlier run, got 'zz'"),
    (GOOD.replace('name = "mine"', 'name = "mine"\ncolour = 1'), r"top-level key 'colour' is unknown"),
    (GOOD + '[outputs]\nfigures = ["pie"]\n', r"unknown figure 'pie'"),
    (GOOD.replace('controller = "smc"', 'x0 = [1, 2]'), r"key 'x0' must be a list of 4 finite numbers"),
    (GOOD.replace('controller = "smc"', 'plant = "mujoco"\nhold = "continuous"'), r"'hold' = 'continuous' needs plant 'analytic'"),
    ('name = "x"\n', r"key 'runs' must be a non-empty array"),
    (GOOD.replace('name = "mine"', 'name = "../../x"'), r"key 'name' must be a lower-case slug .*got '../../x'"),
    (GOOD.replace('name = "mine"', 'name = "/tmp/x"'), r"key 'name' must be a lower-case slug"),
    ('name = "x"\n[[runs]]\nlabel = "no id"\n', r"runs\[0\] needs key 'id'"),
    (GOOD + '[[sweeps]]\nid = "s"\nspec = "doa_matlab"\ncolour = 1\n',
     r"sweep 's': key 'colour' is unknown; expected one of id, spec, num"),
    (GOOD + '[[sweeps]]\nid = "s"\nspec = "doa_matlab"\nquick = { spec = "x" }\n',
     r"sweep 's': key 'quick' must be a table of num"),
    (GOOD + '[[sweeps]]\nid = "s"\nspec = "no_such_spec"\n', r"sweep 's': key 'spec' must be a shipped sweep spec .*"
     r"got 'no_such_spec' \(no such file\)"),
    (GOOD + '[[sweeps]]\nid = "s"\nspec = "doa_matlab"\nnum = 0\n', r"sweep 's': key 'num' must be an integer >= 1"),
    (GOOD + '[[sweeps]]\nid = "S!"\n', r"sweeps\[0\] key 'id' must be a lower-case slug, got 'S!'"),
])
def test_bad_scenarios_are_refused_with_key_expected_and_found(tmp_path, body, match):
    with pytest.raises(ConfigError, match=match):
        load_scenario(_write(tmp_path, body))


def test_unknown_scenario_name():
    with pytest.raises(ConfigError, match=r"scenario must be one of .*matlab_study.* got 'nope'"):
        load_scenario("nope")


# ---- scenario keys validated at load ---------------------------------------------------------

BASE = '''
name = "mine"
[defaults]
t_end = 0.1
[[runs]]
id = "a"
'''


@pytest.mark.parametrize("extra, match", [
    ('controller = "fl"\ncontroller_options = { switching = "sat" }', r"scenario 'mine', run 'a': key 'controller_options': "
                                                                     r"option 'switching' does not apply to 'fl'"),
    ('controller_options = { boundary_layer = "wide" }', r"run 'a': key 'controller_options': boundary_layer must be a "
                                                         r"finite number, got 'wide'"),
    ('plant_options = { integrator = "euler" }', r"run 'a': key 'plant_options': integrator must be one of rk4"),
    ('plant = "mujoco"\nplant_options = { integrator = "rk4" }', r"option 'integrator' does not apply to 'mujoco'"),
    ('set = { normal_forse = 20.0 }', r"run 'a': key 'set': parameter 'normal_forse' is unknown"),
    ('set = { normal_force = "strong" }', r"expects a number, got 'strong'"),
    ('set = { rotor_mass = -1.0 }', r"scenario 'mine', run 'a': parameter rotor_mass must be > 0"),
    ('pipe = { inclination = 3.0 }', r"run 'a': key 'pipe'.*inclination must lie in \[-pi/2, pi/2\]"),
])
def test_scenario_options_and_overrides_are_checked_at_load(tmp_path, extra, match):
    with pytest.raises(ConfigError, match=match):
        load_scenario(_write(tmp_path, BASE + extra + "\n"))


def test_scenario_pipe_tables(tmp_path):
    sc = load_scenario(_write(tmp_path, BASE.replace("t_end = 0.1", "t_end = 0.1\npipe = 0.5")
                             + '[[runs]]\nid = "b"\n[runs.pipe]\ninclination = "horizontal"\n'))
    assert sc.run("a").pipe.inclination == 0.5 and sc.run("b").pipe.inclination == 0.0
    sc = load_scenario(_write(tmp_path, BASE + '[defaults.pipe]\ninclination = 0.2\n'))
    assert sc.run("a").pipe.inclination == 0.2


def test_two_scenarios_of_one_name_are_refused_by_reproduce(tmp_path):
    from pipesim.study.reproduce import reproduce

    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text(GOOD, encoding="utf-8")
    b.write_text(GOOD, encoding="utf-8")
    with pytest.raises(ConfigError, match=r"have the same name 'mine'; their outputs would be merged"):
        reproduce(tmp_path / "out", scenarios=[str(a), str(b)], progress=False)
    assert not any((tmp_path / "out").iterdir())  # refused before any run


def test_video_run_may_name_a_validation_result_and_nothing_else(tmp_path):
    """outputs.video_run: a run id or a validation step's result id; anything else is refused with
    the ids it may be."""
    head = ('name = "v"\n[defaults]\nplant = "mujoco"\nt_end = 0.05\n[[runs]]\nid = "a"\n'
            '[[validation]]\nid = "cmp"\nstep = "steered_comparison"\nbase = "a"\nt_end = 0.05\n')
    ok = tmp_path / "ok.toml"
    ok.write_text(head + '[outputs]\nvideo_run = "cmp_mujoco"\n')
    sc = load_scenario(ok)
    assert sc.video_run == "cmp_mujoco" and sc.validation_of("cmp_mujoco").id == "cmp"
    bad = tmp_path / "bad.toml"
    bad.write_text(head + '[outputs]\nvideo_run = "b"\n')
    with pytest.raises(ConfigError, match=r"'outputs.video_run' must be a run id or a validation step's result id "
                                          r"\(a, cmp_mujoco, cmp_paper, cmp_corrected\), got 'b'"):
        load_scenario(bad)
