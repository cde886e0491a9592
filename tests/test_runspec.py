"""RunSpec, the registries and the factories' argument checks: one description of a run, validated
key by key when it is made; misuse of the Python API named in one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pipesim.controllers import CONTROLLERS, make_controller, model_based
from pipesim.dynamics import MODELS, make_model
from pipesim.errors import ConfigError
from pipesim.loads import DRAGS, make_disturbance, make_drag
from pipesim.params import load_params
from pipesim.pipe import Pipe
from pipesim.plants import PLANTS, make_plant
from pipesim.references import REFERENCES
from pipesim.registry import Entry, Option, Registry
from pipesim.runs import RUN_DEFAULTS, RUN_KEYS, RunSpec, execute
from pipesim.runs.execute import BYTES_PER_STEP, MAX_STEPS, check_run_size

T1 = load_params("table1")
NF_LINE = "normal_force = 15.0"


# ---- RunSpec ---------------------------------------------------------------------------------

def test_defaults_and_keys():
    s = RunSpec()
    assert s.as_dict()["pipe"] == Pipe().as_dict()
    assert set(RUN_KEYS) == set(s.as_dict()) and RUN_KEYS[0] == "id"
    assert RUN_DEFAULTS["controller"] == "smc" and s.label == "run"  # an empty label is the id


def test_as_dict_is_json_and_round_trips():
    s = RunSpec(controller="lqr", controller_options={"gains": "table2"}, pipe={"inclination": 0.3},
                set={"normal_force": 20}, x0=(0.0, 0.1, 0.2, 0.0), torque_limits=[1, 2], tags=["a"])
    d = json.loads(json.dumps(s.as_dict()))
    assert RunSpec.from_mapping(d) == s
    assert d["set"] == {"normal_force": 20.0} and d["pipe"]["inclination"] == 0.3
    assert d["x0"] == [0.0, 0.1, 0.2, 0.0] and d["torque_limits"] == [1.0, 2.0]


def test_replace_validates_again():
    s = RunSpec()
    assert s.replace(t_end=1.0).t_end == 1.0
    with pytest.raises(ConfigError, match=r"run 'run': key 'controller' must be one of smc, fl, lqr, steer, none, got 'pid'"):
        s.replace(controller="pid")
    with pytest.raises(ConfigError, match=r"key 'plant_options': option 'integrator' does not apply to 'mujoco'"):
        s.replace(plant_options={"integrator": "rk4"}).replace(plant="mujoco")


def test_key_is_stable_and_follows_what_determines_the_result(tmp_path):
    a, b = RunSpec(t_end=1.0), RunSpec(t_end=1.0, id="other", label="x", tags=("t",))
    assert a.key() == b.key() == RunSpec.from_mapping(a.as_dict()).key()  # id, label, tags: not the result
    assert len(a.key()) == 64
    assert a.replace(t_end=2.0).key() != a.key()
    assert a.replace(set={"normal_force": 20.0}).key() != a.key()
    # the key covers the resolved parameter values: the same file name with another value changes it
    from importlib import resources

    text = (resources.files("pipesim") / "data/params/table1.toml").read_text(encoding="utf-8")
    f = tmp_path / "p.toml"
    f.write_text(text, encoding="utf-8")
    k1 = RunSpec(params=str(f)).key()
    f.write_text(text + "\n# a comment changes no value\n", encoding="utf-8")
    assert RunSpec(params=str(f)).key() == k1
    f.write_text(text.replace(NF_LINE, "normal_force = 21.0"), encoding="utf-8")
    assert RunSpec(params=str(f)).key() != k1



def _gains_file(path, scale=1.0):
    """An .npz with the LQR gain of the corrected model on Table 1, times ``scale``."""
    from pipesim.controllers.lqr import design_lqr

    np.savez(path, K=scale * design_lqr(make_model("corrected", T1)).K)
    return str(path)


def test_key_follows_the_contents_of_every_file_the_run_reads(tmp_path):
    # an option naming a file (the LQR's gains_from): the same name with other contents is another run
    g = _gains_file(tmp_path / "gains.npz")
    spec = RunSpec(controller="lqr", controller_options={"gains_from": g}, t_end=0.02)
    k1 = spec.key()
    assert RunSpec.from_mapping(spec.as_dict()).key() == k1
    _gains_file(tmp_path / "gains.npz", scale=1.1)
    assert spec.key() != k1
    # the reference CSV, and a pipe file through its resolved table (a comment is the same run)
    ref = tmp_path / "ref.csv"
    ref.write_text("t,phi,alpha\n0,0,0\n1,1,0.2\n", encoding="utf-8")
    kr = RunSpec(reference=str(ref)).key()
    ref.write_text("t,phi,alpha\n0,0,0\n1,2,0.2\n", encoding="utf-8")
    assert RunSpec(reference=str(ref)).key() != kr
    pf = tmp_path / "pipe.toml"
    pf.write_text("[pipe]\ninclination = 1.0\n", encoding="utf-8")
    kp = RunSpec(pipe=str(pf)).key()
    pf.write_text("# a comment\n[pipe]\ninclination = 1.0\n", encoding="utf-8")
    assert RunSpec(pipe=str(pf)).key() == kp
    pf.write_text("[pipe]\ninclination = 1.1\n", encoding="utf-8")
    assert RunSpec(pipe=str(pf)).key() != kp


def test_the_manifest_records_the_digest_of_every_file_the_run_read(tmp_path):
    import hashlib

    g = _gains_file(tmp_path / "gains.npz")
    pf = tmp_path / "pipe.toml"
    pf.write_text("[pipe]\ninclination = 'vertical'\n", encoding="utf-8")
    spec = RunSpec(controller="lqr", controller_options={"gains_from": g}, pipe=str(pf), t_end=0.02)
    res = execute(spec)
    sha = lambda p: hashlib.sha256(Path(p).read_bytes()).hexdigest()  # noqa: E731
    assert res.ok and res.manifest["files"] == {
        "controller_options.gains_from": {"path": g, "sha256": sha(g)},
        "pipe": {"path": str(pf), "sha256": sha(pf)}}
    assert execute(RunSpec(t_end=0.02)).manifest["files"] == {}     # built-in sets and references: no file
    with pytest.raises(ConfigError, match=r"key 'controller_options': gains_from must be a file path "
                                          r"\(a non-empty string\), got 3 \(int\)"):
        RunSpec(controller="lqr", controller_options={"gains_from": 3})

@pytest.mark.parametrize("keys, match", [
    ({"t_end": "long"}, r"key 't_end' must be a finite number, got 'long' \(str\)"),
    ({"t_end": -1.0}, r"key 't_end' must be > 0, got -1.0"),
    ({"gravity": "no"}, r"key 'gravity' must be true or false, got 'no' \(str\)"),
    ({"controller_options": {"switching": "cube"}}, r"key 'controller_options': switching must be one of tanh, sat, sign"),
    ({"controller": "fl", "controller_options": {"switching": "sat"}},
     r"option 'switching' does not apply to 'fl'; its options: kp, kd"),
    ({"plant_options": {"contact": {}}}, r"option 'contact' does not apply to 'analytic'"),
    ({"plant": "mujoco", "plant_options": {"contact": {}}}, r"option 'contact' of 'mujoco' can be set from Python only"),
    ({"set": {"normal_forse": 20}}, r"key 'set': parameter 'normal_forse' is unknown; parameters: name, description"),
    ({"set": {"normal_force": "x"}}, r"--set normal_force=... expects a number, got 'x'"),
    ({"set": {"rotor_mass": 0}}, r"parameter rotor_mass must be > 0, got 0.0"),
    ({"set": {"normal_force": [1]}}, r"key 'set': normal_force must be a finite number, got \[1\] \(list\)"),
    ({"hold": "continuous", "plant": "mujoco"}, r"'hold' = 'continuous' needs plant 'analytic'"),
    ({"controller": "none"}, r"run 'run': controller 'none' \(open-loop replay\) needs key 'inputs' FILE.csv"),
    ({"inputs": "u.csv"}, r"key 'inputs' is only used with controller 'none', got controller 'smc'"),
    ({"reference": "none"}, r"key 'reference' 'none' is for open loop"),
    ({"reference": "eq99"}, r"key 'reference' must be one of eq50, eq61, none \(open loop\) or a CSV file, got 'eq99'"),
    ({"pipe": "diagonal"}, r"key 'pipe' must be 'vertical', 'horizontal'"),
    ({"control_dt": 3e-4, "t_end": 1.0}, r"key 't_end' must be a whole number of control intervals of 0.0003 s"),
    ({"x0": [1, 2]}, r"key 'x0' must be a list of 4 finite numbers"),
    ({"torque_limits": [1, -1]}, r"key 'torque_limits' must be 2 numbers > 0"),
    ({"colour": 1}, r"key 'colour' is unknown; run keys are: id, label"),
])
def test_bad_keys_are_refused_naming_key_expected_found(keys, match):
    with pytest.raises(ConfigError, match=match):
        RunSpec.from_mapping(keys)


def test_flow_speed_belongs_to_the_drag():
    assert RunSpec(drag="eq60", flow_speed=4).flow_speed == 4.0
    assert RunSpec(drag="none", flow_speed=4).flow_speed is None  # no fluid speed without a drag law


def test_load_options_reach_the_loads():
    from pipesim.runs import build_run

    built = build_run(RunSpec(drag="eq60", flow_speed=2.0, drag_options={"half": True},
                              disturbance="sin", disturbance_options={"amplitude": 0.5, "omega": 2.0}))
    drag, dist = built.plant.loads
    assert drag.half and drag.spec.flow_speed == 2.0 and (dist.amplitude, dist.omega) == (0.5, 2.0)
    with pytest.raises(ConfigError, match=r"key 'drag_options': option 'half' does not apply to 'eq14'"):
        RunSpec(drag="eq14", drag_options={"half": True})
    with pytest.raises(ConfigError, match=r"key 'drag_options': the fluid speed is the run's key 'flow_speed'"):
        RunSpec(drag="eq60", drag_options={"flow_speed": 1.0})
    with pytest.raises(ConfigError, match=r"key 'disturbance_options': amplitude must be a finite number"):
        RunSpec(disturbance="sin", disturbance_options={"amplitude": "big"})


def test_numpy_scalars_are_numbers():
    s = RunSpec(t_end=np.float32(0.5), control_dt=np.float64(1e-3), x0=np.zeros(4, dtype=np.float32),
                gravity=np.bool_(True), controller_options={"boundary_layer": np.float32(0.2)})
    assert type(s.t_end) is float and s.t_end == 0.5 and s.controller_options["boundary_layer"] == pytest.approx(0.2)


def test_pipe_key_takes_every_spelling(tmp_path):
    f = tmp_path / "pipe.toml"
    f.write_text("[pipe]\ninclination = 0.25\n", encoding="utf-8")
    assert RunSpec(pipe="horizontal").pipe.inclination == 0.0
    assert RunSpec(pipe=0.5).pipe.inclination == 0.5
    assert RunSpec(pipe={"inclination": "vertical"}).pipe == Pipe()
    assert RunSpec(pipe=str(f)).pipe.inclination == 0.25


# ---- step limit ------------------------------------------------------------------------------

@pytest.mark.parametrize("keys", [{"t_end": 1e9}, {"control_dt": 1e-300}, {"control_dt": 5e-324}])
def test_a_run_beyond_the_step_limit_is_refused_before_it_is_built(keys, monkeypatch):
    import importlib

    ex = importlib.import_module("pipesim.runs.execute")  # the package's name `execute` is the function

    def no_build(*a, **k):  # pragma: no cover - must not be reached
        raise AssertionError("built")

    monkeypatch.setattr(ex, "build_run", no_build)
    spec = RunSpec(**keys)
    with pytest.raises(ConfigError, match=rf"beyond the limit of {MAX_STEPS} .*--max-steps N"):
        execute(spec)


def test_build_run_refuses_an_oversized_run_for_every_caller():
    from pipesim.runs import build_run

    with pytest.raises(ConfigError, match=r"has 1e\+12 control intervals"):
        build_run(RunSpec(plant="mujoco", t_end=1e9))  # e.g. pipesim video --t-end 1e9
    assert execute(RunSpec(t_end=0.5), max_steps=500).ok  # the raised limit reaches build_run


def test_the_step_limit_can_be_raised():
    spec = RunSpec(t_end=0.5)
    with pytest.raises(ConfigError, match=r"500 control intervals .* beyond the limit of 100"):
        check_run_size(spec, 100)
    assert check_run_size(spec, 500) == 500
    # the message states the memory estimate of the run's plant: 500 intervals at BYTES_PER_STEP each
    for plant in ("analytic", "mujoco"):
        per = BYTES_PER_STEP[plant]
        with pytest.raises(ConfigError, match=rf"about {500 * per / 1e3:.3g} kB of memory at {per} B each on "
                                              rf"plant {plant}"):
            check_run_size(spec.replace(plant=plant), 100)


def test_wall_limit_stops_a_run_and_keeps_its_rows():
    res = execute(RunSpec(model="paper", controller_model="paper", hold="continuous", t_end=0.5), wall_limit=0.0)
    assert not res.ok and res.failure_cause == "wall-time limit" and len(res.t) >= 1


def test_execute_records_the_resolved_spec():
    spec = RunSpec(t_end=0.05, drag="eq60", flow_speed=2.0)
    res = execute(spec, metadata={"scenario": "x"})
    assert res.ok and res.manifest["run"] == spec.as_dict() and res.manifest["run_key"] == spec.key()
    assert res.manifest["scenario"] == "x"


# ---- registries ------------------------------------------------------------------------------

def test_registries_hold_the_names():
    assert PLANTS.names == ("analytic", "mujoco")
    assert MODELS.names == ("corrected", "paper")
    assert CONTROLLERS.names[:5] == ("smc", "fl", "lqr", "steer", "none")
    assert DRAGS.names == ("none", "eq60", "eq14")
    assert REFERENCES.names == ("eq50", "eq61")
    assert CONTROLLERS.get("smc").option("switching").choices == ("tanh", "sat", "sign")


def test_a_registered_controller_is_usable_everywhere(monkeypatch):
    """One registry entry is all a new controller needs: RunSpec, make_controller and the CLI's choices see it."""
    from pipesim.controllers.fl import FeedbackLinearization

    entries = dict(CONTROLLERS.entries)
    try:
        CONTROLLERS.register(Entry("pd", model_based(FeedbackLinearization), "test controller",
                                   (Option("kp", "pair", 1.0, "gain", flag="--pd-kp"),)))
        spec = RunSpec(controller="pd", controller_options={"kp": 100.0}, t_end=0.05)
        assert execute(spec).ok
        from pipesim.cli.main import build_parser

        run = build_parser()._subparsers._group_actions[0].choices["run"]
        helps = {a.option_strings[0]: a.help for a in run._actions if a.option_strings}
        assert "pd" in helps["--controller"] and "--pd-kp" in helps
        with pytest.raises(ConfigError, match="controller pd is registered already|registered already"):
            CONTROLLERS.register(Entry("pd", None, ""))
    finally:
        CONTROLLERS.entries.clear()
        CONTROLLERS.entries.update(entries)


def test_option_parse_from_text():
    o = CONTROLLERS.get("lqr").option("gains")
    assert o.parse("table2", "--lqr-gains") == "table2"
    assert np.array_equal(o.parse("1,2,3,4,5,6,7,8", "--lqr-gains"), [[1, 2, 3, 4], [5, 6, 7, 8]])
    with pytest.raises(ConfigError, match=r"--lqr-gains expects .* \(8 comma-separated numbers, row by row\)"):
        o.parse("1,2", "--lqr-gains")
    assert CONTROLLERS.get("smc").option("boundary_layer").parse("0.1,0.2", "--boundary-layer") == (0.1, 0.2)
    with pytest.raises(ConfigError, match=r"--boundary-layer must be > 0, got -0.1"):
        CONTROLLERS.get("smc").option("boundary_layer").parse("-0.1", "--boundary-layer")


def test_registry_refuses_unknown_names():
    reg = Registry.of("thing", [Entry("a", None, "")])
    with pytest.raises(ConfigError, match=r"thing must be one of a, got 'b'"):
        reg.get("b")


# ---- the factories' argument checks -----------------------------------------------------------

@pytest.mark.parametrize("call, match", [
    (lambda: make_plant("analytic", "table3"), r"make_plant\(params=...\) must be a RobotParams .*got 'table3' \(str\)"),
    (lambda: make_plant("analytic", T1, gravity="no"), r"make_plant\(gravity=...\) must be true or false, got 'no'"),
    (lambda: make_plant("analytic", T1, loads="eq60"), r"make_plant\(loads=...\) must be a list of Load objects .*'eq60'"),
    (lambda: make_plant("analytic", T1, loads=[make_drag("eq60", T1), "sin"]), r"got 'sin' \(str\) at index 1"),
    (lambda: make_plant("analytic", T1, control_dt="1e-3"), r"make_plant\(control_dt=...\) must be a finite number"),
    (lambda: make_plant("analytic", T1, integrator="euler"), r"make_plant\('analytic'\): integrator must be one of rk4"),
    (lambda: make_plant("analytic", T1, timestep=1e-4), r"option 'timestep' does not apply to 'analytic'"),
    (lambda: make_plant("analytic", T1, model="exact"), r"model must be one of corrected, paper, got 'exact'"),
    (lambda: make_controller("smc", model=T1), r"make_controller\(model=...\) must be an analytic model .*RobotParams"),
    (lambda: make_controller("smc"), r"controller 'smc' needs an internal model"),
    (lambda: make_controller("smc", model=make_model("corrected", T1), boundary_layer="0.1"),
     r"make_controller\('smc'\): boundary_layer must be a finite number, got '0.1' \(str\)"),
    (lambda: make_controller("fl", model=make_model("corrected", T1), switching="sat"),
     r"option 'switching' does not apply to 'fl'"),
    (lambda: make_controller("smc", model=make_model("corrected", T1), compensate="yes"),
     r"make_controller\(compensate=...\) must be true or false"),
    (lambda: make_model("corrected", "table1"), r"make_model\(params=...\) must be a RobotParams"),
    (lambda: make_model("corrected", T1, gravity="no"), r"make_model\(gravity=...\) must be true or false"),
    (lambda: make_drag("eq60", "table1"), r"make_drag\(params=...\) must be a RobotParams"),
    (lambda: make_drag("eq60", T1, half="no"), r"make_drag\('eq60'\): half must be true or false"),
    (lambda: make_disturbance("sin", amplitude="1"), r"make_disturbance\('sin'\): amplitude must be a finite number"),
])
def test_api_misuse_names_argument_expected_and_found(call, match):
    with pytest.raises(ConfigError, match=match):
        call()


def test_numpy_scalars_are_accepted_by_the_factories():
    m = make_model("corrected", T1, gravity=np.bool_(True))
    plant = make_plant("analytic", T1, control_dt=np.float32(1e-3), gravity=np.bool_(True))
    c = make_controller("smc", model=m, boundary_layer=np.float32(0.1), c=np.array([80.0, 30.0], dtype=np.float32))
    assert plant.control_dt == 1e-3 * 1.0 or abs(plant.control_dt - 1e-3) < 1e-10  # float32(1e-3) = 1e-3 to 5e-11
    assert c.boundary_layer[0] == pytest.approx(0.1, rel=1e-7)  # float32 rounding
