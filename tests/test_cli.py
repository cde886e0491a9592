"""`pipesim run`: smoke runs of every controller, bad input, overwrite protection, failed runs."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

from pipesim.cli.main import main
from pipesim.simulate import CSV_COLUMNS


def _run(capsys, *args):
    status = main(["run", *args])
    out = capsys.readouterr()
    return status, out.out, out.err


@pytest.mark.parametrize("controller", ["smc", "fl", "lqr"])
def test_run_each_controller(tmp_path, capsys, controller):
    out = tmp_path / controller
    status, stdout, stderr = _run(capsys, "--controller", controller, "--params", "table1", "--reference", "eq50",
                                  "--disturbance", "sin", "--drag", "eq60", "--t-end", "0.5", "--out", str(out))
    assert status == 0, stderr
    assert stdout.count("\n") == 1  # one summary line
    assert "phi err rms" in stdout and "alpha err rms" in stdout and "max|T_m|" in stdout and "max|T_s|" in stdout
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == CSV_COLUMNS and len(rows) == 502
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "ok" and man["options"]["controller"] == controller
    assert (out / "results.mat").is_file()


def test_run_open_loop_replay_and_options(tmp_path, capsys):
    inputs = tmp_path / "u.csv"
    inputs.write_text("t,T_m,T_s\n0,0.05,0\n0.1,0.0,1e-9\n", encoding="utf-8")
    status, stdout, stderr = _run(capsys, "--controller", "none", "--inputs", str(inputs), "--params", "table3",
                                  "--set", "normal_force=20", "--pipe", "horizontal", "--x0", "0,0,0.2,0",
                                  "--t-end", "0.2", "--control-dt", "5e-4", "--out", str(tmp_path / "ol"))
    assert status == 0, stderr
    assert "open loop" in stdout
    man = json.loads((tmp_path / "ol" / "manifest.json").read_text())
    assert man["parameters"]["normal_force"] == 20.0 and man["x0"] == [0.0, 0.0, 0.2, 0.0]
    assert man["control_dt"] == 5e-4 and man["controller"]["interpolation"] == "zoh"


def test_run_steering_hold_by_name_with_its_flags(tmp_path, capsys):
    status, stdout, stderr = _run(capsys, "--controller", "steer", "--motor-torque", "0.05", "--steer-omega", "80",
                                  "--reference", "eq61", "--t-end", "0.2", "--out", str(tmp_path / "s"))
    assert status == 0, stderr
    with open(tmp_path / "s" / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {float(r["T_m"]) for r in rows} == {0.05}
    man = json.loads((tmp_path / "s" / "manifest.json").read_text())
    assert man["controller"]["controller"] == "steer" and man["controller"]["omega"] == 80.0
    status, _, stderr = _run(capsys, "--controller", "smc", "--motor-torque", "0.05", "--out", str(tmp_path / "x"))
    assert status == 2 and "--motor-torque applies to --controller steer only, got --controller smc" in stderr


def test_run_paper_model_continuous_and_lqr_options(tmp_path, capsys):
    status, stdout, stderr = _run(capsys, "--model", "paper", "--controller-model", "paper", "--controller", "smc",
                                  "--hold", "continuous", "--integrator", "rk4", "--switching", "sat",
                                  "--t-end", "0.3", "--out", str(tmp_path / "p"))
    assert status == 0, stderr
    status, stdout, stderr = _run(capsys, "--controller", "lqr", "--lqr-gains", "discrete", "--feedforward", "none",
                                  "--reference", "eq61", "--torque-limit", "0.1,1", "--t-end", "0.3",
                                  "--out", str(tmp_path / "l"))
    assert status == 0, stderr
    assert "saturated samples" in stdout


@pytest.mark.parametrize("args,message", [
    (["--params", "table9"], r"params must be one of table1, table1_tyre, table3, table3_actuated, table3_tyre or a TOML file, got 'table9'"),
    (["--set", "normal_force"], r"--set expects KEY=VALUE, got 'normal_force'"),
    (["--set", "normal_force=abc"], r"--set normal_force=... expects a number, got 'abc'"),
    (["--set", "rotor_mass=0"], r"parameter rotor_mass must be > 0, got 0.0"),
    (["--controller", "pid"], r"--controller must be one of smc, fl, lqr, steer, none, got 'pid'"),
    (["--controller-model", "exact"], r"--controller-model must be one of corrected, paper, got 'exact'"),
    (["--reference", "eq99"], r"--reference must be one of eq50, eq61, none \(open loop\) or a CSV file, got 'eq99'"),
    (["--t-end", "4"], r"reaches \|alpha\| >= 1.4 rad .* at t = 3.742 s"),
    (["--t-end", "-1"], r"--t-end expects a finite number > 0, got '-1'"),
    (["--x0", "1,2,3"], r"--x0 expects 4 comma-separated finite numbers, got '1,2,3'"),
    (["--drag", "stokes"], r"--drag must be one of none, eq60, eq14, got 'stokes'"),
    (["--disturbance", "cos"], r"--disturbance must be one of none, sin, got 'cos'"),
    (["--pipe", "diagonal"], r"--pipe must be 'vertical', 'horizontal', an inclination in rad, a \[pipe\] table or a TOML file, got 'diagonal'"),
    (["--controller", "none"], r"needs --inputs FILE.csv"),
    (["--inputs", "u.csv"], r"--inputs applies to --controller none only, got --controller smc"),
    (["--switching", "cube"], r"--switching must be one of tanh, sat, sign, got 'cube'"),
    (["--lqr-gains", "magic", "--controller", "lqr"], r"--lqr-gains must be one of table2, continuous, discrete or a 2x4 matrix"),
    (["--hold", "foh"], r"--hold must be one of zoh, continuous, got 'foh'"),
    (["--no-such-option"], r"unrecognized arguments: --no-such-option"),
    (["--control-dt", "3e-4", "--t-end", "1"], r"--t-end must be a whole number of control intervals of 0.0003 s"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, args, message):
    import re

    status, stdout, stderr = _run(capsys, *args, "--out", str(tmp_path / "o"))
    assert status == 2
    assert stderr.startswith("pipesim: error: ") and stderr.count("\n") == 1
    assert re.search(message, stderr), stderr
    assert "Traceback" not in stderr
    assert not (tmp_path / "o").exists()


def test_existing_output_is_not_overwritten_without_force(tmp_path, capsys):
    out = tmp_path / "o"
    assert _run(capsys, "--t-end", "0.1", "--out", str(out))[0] == 0
    before = (out / "results.csv").read_text()
    status, _, stderr = _run(capsys, "--t-end", "0.2", "--out", str(out))
    assert status == 2 and "exists and is not empty; use --force" in stderr
    assert (out / "results.csv").read_text() == before
    assert _run(capsys, "--t-end", "0.2", "--out", str(out), "--force")[0] == 0
    assert (out / "results.csv").read_text() != before


def test_failed_run_saves_partial_results_and_exits_1(tmp_path, capsys):
    out = tmp_path / "f"
    status, stdout, stderr = _run(capsys, "--controller", "lqr", "--lqr-gains", "table2", "--t-end", "1",
                                  "--out", str(out))
    assert status == 1
    assert "FAILED at t =" in stdout and "partial results up to t =" in stderr
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "failed" and man["failure"]["cause"]
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert 2 < len(rows) < 1002


def test_console_script_exit_status(tmp_path):
    bad = subprocess.run([sys.executable, "-m", "pipesim.cli.main", "run", "--params", "nope"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "params must be one of" in bad.stderr
    ok = subprocess.run([sys.executable, "-m", "pipesim.cli.main", "run", "--t-end", "0.05", "--out", "o"],
                        capture_output=True, text=True, cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "o" / "results.csv").is_file()


# ---- one description of the run: typed flags always win -------------------------------------

def _manifest(path):
    return json.loads((path / "manifest.json").read_text())


@pytest.mark.parametrize("flags, key, value", [
    (["--scenario", "adams_study", "--plant", "analytic"], "plant", "analytic"),   # analytic is the default
    (["--scenario", "adams_study", "--drag", "none"], "drag", "none"),            # none is the default
    # zoh is the default; the paper model under zoh is slow (LSODA through its ringing): 20 ms only
    (["--scenario", "fluid_vs_empty", "--hold", "zoh", "--t-end", "0.02"], "hold", "zoh"),
    (["--scenario", "matlab_study", "--run", "lqr_table2_paper", "--controller", "smc"], "controller", "smc"),
    (["--scenario", "adams_study", "--no-compensate"], "compensate", False),
])
def test_a_typed_flag_equal_to_its_default_overrides_the_scenario(tmp_path, capsys, flags, key, value):
    from pipesim.study.scenarios import load_scenario

    sc = load_scenario(flags[1], quick=True)
    run_id = flags[flags.index("--run") + 1] if "--run" in flags else sc.runs[0].id
    status, stdout, stderr = _run(capsys, *flags, "--quick", "--out", str(tmp_path / "o"))
    assert status == 0, stderr
    man = _manifest(tmp_path / "o")
    assert man["run"][key] == value
    # everything not typed is the scenario's
    for k, v in sc.run(run_id).as_dict().items():
        if k not in (key, "controller_options", "flow_speed") and not (k == "t_end" and "--t-end" in flags):
            assert man["run"][k] == v, k
    assert man["scenario"] == flags[1]


def test_drag_none_removes_the_scenarios_drag_from_the_plant(tmp_path, capsys):
    assert _run(capsys, "--scenario", "adams_study", "--quick", "--plant", "analytic", "--drag", "none",
                "--out", str(tmp_path / "o"))[0] == 0
    man = _manifest(tmp_path / "o")
    assert man["run"]["drag"] == "none" and man["run"]["flow_speed"] is None
    with open(tmp_path / "o" / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert all(float(r["drag_force"]) == 0.0 for r in rows)  # no drag law acts


def test_manifest_holds_the_resolved_spec_and_the_typed_command(tmp_path, capsys):
    from pipesim.runs import RunSpec

    status, _, stderr = _run(capsys, "--controller", "smc", "--switching", "sat", "--t-end", "0.1",
                             "--pipe", "0.3", "--set", "normal_force=20", "--out", str(tmp_path / "o"))
    assert status == 0, stderr
    man = _manifest(tmp_path / "o")
    spec = RunSpec.from_mapping(man["run"])
    assert spec.as_dict() == man["run"] and man["run_key"] == spec.key()
    assert man["run"]["controller_options"] == {"switching": "sat"} and man["run"]["set"] == {"normal_force": 20.0}
    assert man["run"]["pipe"]["inclination"] == 0.3 and man["run"]["t_end"] == 0.1
    assert man["options"] == {"controller": "smc", "switching": "sat", "t_end": "0.1", "pipe": "0.3",
                              "set": ["normal_force=20"], "out": str(tmp_path / "o")}
    assert man["command"].startswith("pipesim run --controller smc")


def test_scenario_run_by_id_and_set_merged_onto_the_scenarios(tmp_path, capsys):
    status, _, stderr = _run(capsys, "--scenario", "fluid_vs_empty", "--run", "smc_water_corrected", "--quick",
                             "--set", "normal_force=20", "--out", str(tmp_path / "o"))
    assert status == 0, stderr
    assert _manifest(tmp_path / "o")["run"]["set"] == {"fluid_density": 1000.0, "normal_force": 20.0}


def test_pipe_flag_takes_a_file(tmp_path, capsys):
    f = tmp_path / "pipe.toml"
    f.write_text("[pipe]\ninclination = \"horizontal\"\n", encoding="utf-8")
    assert _run(capsys, "--pipe", str(f), "--t-end", "0.05", "--out", str(tmp_path / "o"))[0] == 0
    assert _manifest(tmp_path / "o")["run"]["pipe"]["inclination"] == 0.0


@pytest.mark.parametrize("args, message", [
    (["--controller", "fl", "--switching", "sat"], r"--switching applies to --controller smc only, got --controller fl"),
    (["--controller", "lqr", "--boundary-layer", "0.2"], r"--boundary-layer applies to --controller smc only"),
    (["--feedforward", "none"], r"--feedforward applies to --controller lqr only, got --controller smc"),
    (["--interpolation", "linear"], r"--interpolation applies to --controller none only, got --controller smc"),
    (["--flow-speed", "3"], r"--flow-speed applies to --drag eq60, eq14 only, got --drag none"),
    (["--plant", "mujoco", "--integrator", "rk4"], r"--integrator applies to --plant analytic only, got --plant mujoco"),
    (["--plant", "mujoco", "--model", "paper"], r"--model applies to --plant analytic only, got --plant mujoco"),
    (["--scenario", "adams_study", "--run", "fl_corrected", "--switching", "sat"],
     r"--switching applies to --controller smc only, got --controller fl"),
    (["--scenario", "adams_study", "--drag", "none", "--flow-speed", "2"], r"--flow-speed applies to --drag eq60, eq14"),
    (["--scenario", "adams_study", "--run", "replay_corrected"], r"replays the inputs of run 'smc_corrected'"),
    (["--scenario", "adams_study", "--run", "99"], r"--run must be an index 0\.\.12 or a run id"),
    (["--scenario", "adams_study", "--run", "nope"], r"scenario 'adams_study' has no run 'nope'"),
    (["--run", "1"], r"--run and --quick apply only with --scenario"),
    (["--boundary-layer", "-0.1"], r"--boundary-layer must be > 0, got -0.1"),
    (["--torque-limit", "-1,2"], r"--torque-limit must be 2 numbers > 0"),
    (["--control-dt", "-1e-3"], r"--control-dt expects a finite number > 0, got '-1e-3'"),
    (["--t-end", "1e9"], r"run 'run' has 1e\+12 control intervals .* beyond the limit of 2000000 .* --max-steps N"),
    (["--t-end", "1e6"], r"has 1e\+09 control intervals"),
    (["--control-dt", "1e-12"], r"has 3.5e\+12 control intervals"),
    (["--control-dt", "1e-300"], r"has 3.5e\+300 control intervals .* beyond the limit"),
    (["--t-end", "0.5", "--max-steps", "100"], r"500 control intervals .* beyond the limit of 100"),
    (["--max-steps", "0"], r"--max-steps expects an integer >= 1, got '0'"),
    (["--wall-limit", "soon"], r"--wall-limit expects a number > 0, got 'soon'"),
])
def test_refusals_are_one_line_exit_2(tmp_path, capsys, args, message):
    import re

    status, stdout, stderr = _run(capsys, *args, "--out", str(tmp_path / "o"))
    assert status == 2, stderr
    assert stderr.startswith("pipesim: error: ") and stderr.count("\n") == 1 and "Traceback" not in stderr
    assert re.search(message, stderr), stderr
    assert not (tmp_path / "o").exists()


def test_negative_values_after_flags_are_values(tmp_path, capsys):
    status, _, stderr = _run(capsys, "--x0", "-0.1,0,0,0", "--t-end", "0.05", "--drag", "eq60", "--flow-speed", "-2",
                             "--out", str(tmp_path / "o"))
    assert status == 0, stderr
    man = _manifest(tmp_path / "o")
    assert man["x0"] == [-0.1, 0.0, 0.0, 0.0] and man["run"]["flow_speed"] == -2.0  # -2: the fluid flows up


def test_max_steps_raises_the_limit(tmp_path, capsys):
    assert _run(capsys, "--t-end", "0.5", "--max-steps", "500", "--out", str(tmp_path / "o"))[0] == 0


def test_wall_limit_stops_the_run_keeps_rows_and_exits_1(tmp_path, capsys):
    status, stdout, stderr = _run(capsys, "--model", "paper", "--controller-model", "paper", "--hold", "continuous",
                                  "--t-end", "1", "--wall-limit", "1e-9", "--out", str(tmp_path / "o"))
    assert status == 1 and "wall-time limit" in stderr
    man = _manifest(tmp_path / "o")
    assert man["status"] == "failed" and man["failure"]["cause"] == "wall-time limit"


def test_progress_bar_on_request(tmp_path, capsys, monkeypatch):
    import importlib

    ex = importlib.import_module("pipesim.simulate")
    monkeypatch.setattr(ex, "PROGRESS_DELAY", 0)  # show at once (normally after 1 s of wall time)
    status, _, err = _run(capsys, "--t-end", "0.2", "--progress", "--out", str(tmp_path / "q"))
    assert status == 0 and "0.2/0.2 s simulated" in err
    status, _, err = _run(capsys, "--t-end", "0.2", "--no-progress", "--out", str(tmp_path / "r"))
    assert status == 0 and "simulated [" not in err


def test_registries_drive_the_choices_and_help(capsys):
    from pipesim.cli.main import build_parser
    from pipesim.controllers import CONTROLLERS
    from pipesim.loads import DRAGS
    from pipesim.plants import PLANTS
    from pipesim.plants.analytic import INTEGRATORS

    run = build_parser()._subparsers._group_actions[0].choices["run"]
    helps = {a.option_strings[0]: a.help for a in run._actions if a.option_strings}
    assert CONTROLLERS.choices_help() in helps["--controller"] and PLANTS.choices_help() in helps["--plant"]
    assert DRAGS.choices_help() in helps["--drag"]
    assert " | ".join(INTEGRATORS) in helps["--integrator"]
    for flag in ("--switching", "--boundary-layer", "--lqr-gains", "--feedforward", "--interpolation"):
        assert flag in helps
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = capsys.readouterr().out
    for reg in (CONTROLLERS, PLANTS, DRAGS):
        for e in reg:
            assert f"{e.name:10s} {e.help}" in text  # the help lists every entry with its line
    # every run flag defaults to "not typed"
    assert all(a.default is None for a in run._actions if a.option_strings and a.dest not in ("help", "force", "quick"))


def test_help_lists_every_shipped_parameter_set_and_views_own_plant_default():
    # --params of every command names each shipped set (table3_actuated was missing), and pipesim view's
    # --plant says mujoco, its default (it had inherited run's "default analytic")
    from pipesim.cli.main import build_parser
    from pipesim.params import builtin_param_sets

    sub = build_parser()._subparsers._group_actions[0].choices
    shipped = builtin_param_sets()
    assert "table3_actuated" in shipped
    for cmd in ("run", "view", "plan", "stability", "linearize"):
        helps = {a.option_strings[0]: a.help for a in sub[cmd]._actions if a.option_strings}
        assert helps["--params"].startswith(" | ".join(shipped) + " | FILE.toml"), (cmd, helps["--params"])
        if cmd in ("run", "view"):
            plant = helps["--plant"]
            assert plant.endswith("(default analytic)") if cmd == "run" else plant.startswith("mujoco (default;")


def test_generic_option_flags_reach_every_registry_option(tmp_path, capsys):
    status, _, stderr = _run(capsys, "--controller", "fl", "--controller-option", "kp=300", "--controller-option",
                             "kd=30,35", "--drag", "eq60", "--drag-option", "half=true", "--disturbance", "sin",
                             "--disturbance-option", "amplitude=0.5", "--t-end", "0.05", "--out", str(tmp_path / "o"))
    assert status == 0, stderr
    run = _manifest(tmp_path / "o")["run"]
    assert run["controller_options"] == {"kp": 300.0, "kd": [30.0, 35.0]}
    assert run["drag_options"] == {"half": True} and run["disturbance_options"] == {"amplitude": 0.5}


@pytest.mark.parametrize("args, message", [
    (["--controller", "fl", "--controller-option", "switching=sat"],
     r"--controller-option 'switching' does not apply to controller fl; its options: kp, kd"),
    (["--plant", "mujoco", "--plant-option", "contact=x"], r"--plant-option 'contact' of plant mujoco can be set from Python only"),
    (["--drag-option", "half=true"], r"--drag-option 'half' does not apply to drag none; its options: none"),
    (["--drag", "eq60", "--drag-option", "half=maybe"], r"--drag-option half expects true or false, got 'maybe'"),
    (["--plant-option", "substeps"], r"--plant-option expects KEY=VALUE, got 'substeps'"),
])
def test_generic_option_flags_refuse_what_does_not_apply(tmp_path, capsys, args, message):
    import re

    status, _, stderr = _run(capsys, *args, "--out", str(tmp_path / "o"))
    assert status == 2 and stderr.count("\n") == 1 and re.search(message, stderr), stderr


@pytest.mark.parametrize("controller, options, key", [
    ("smc", ["c=5", "eta=2,3"], "c"),
    ("smc", ["boundary_layer=0.02"], "boundary_layer"),
    ("fl", ["kp=100", "kd=20"], "kp"),
    ("lqr", ["Q=4e4,25,4e4,25"], "Q"),
    ("lqr", ["operating_point=0,5,0.2,0"], "operating_point"),
])
def test_a_gain_option_changes_the_result_and_the_manifest(tmp_path, capsys, controller, options, key):
    from pipesim.results import load_result

    base, tuned = tmp_path / "base", tmp_path / "tuned"
    assert _run(capsys, "--controller", controller, "--t-end", "0.5", "--out", str(base))[0] == 0
    flags = [a for o in options for a in ("--controller-option", o)]
    assert _run(capsys, "--controller", controller, *flags, "--t-end", "0.5", "--out", str(tuned))[0] == 0
    mb, mt = _manifest(base), _manifest(tuned)
    assert key not in mb["run"]["controller_options"] and key in mt["run"]["controller_options"]
    assert mb["run_key"] != mt["run_key"]
    # the inputs differ by more than rounding: the gain reached the law
    ub, ut = load_result(base).u, load_result(tuned).u
    assert abs(ub - ut).max() > 1e-6 * abs(ub).max()


def test_view_without_a_display_says_so_in_one_line(capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    status = main(["view", "--params", "table3", "--reference", "eq61"])
    err = capsys.readouterr().err
    assert status == 3 and err.count("\n") == 1 and "needs a display" in err
    assert main(["view", "--plant", "analytic"]) == 2       # the viewer shows the MuJoCo plant only
    assert "shows the MuJoCo plant" in capsys.readouterr().err


def _xvfb_gl() -> str:
    """Why a window cannot be opened under Xvfb here ('' if it can): no xvfb-run, or no GLFW/OpenGL window."""
    import shutil

    if shutil.which("xvfb-run") is None:
        return "xvfb-run is not installed (apt-get install xvfb)"
    probe = ("import glfw, sys; ok = glfw.init(); w = ok and glfw.create_window(64, 64, 'probe', None, None); "
             "sys.exit(0 if w else 1)")
    try:
        r = subprocess.run(["xvfb-run", "-a", sys.executable, "-c", probe], capture_output=True, timeout=60)
    except subprocess.TimeoutExpired:
        return "xvfb-run did not answer in 60 s"
    return "" if r.returncode == 0 else f"no GLFW window under Xvfb: {r.stderr.decode(errors='replace')[-200:]}"


def test_view_opens_the_viewer_under_xvfb_and_closes_at_the_runs_end(tmp_path):
    # the viewer on a short run: the window closes by itself at t_end and the command exits 0, cleanly
    # (no crash at exit: it waits for the viewer's thread to end before the model is freed)
    why = _xvfb_gl()
    if why:
        pytest.skip(why)
    import os

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    r = subprocess.run(["xvfb-run", "-a", sys.executable, "-m", "pipesim", "view", "--controller", "smc",
                        "--t-end", "0.3", "--speed", "2"], capture_output=True, timeout=240, env=env, cwd=tmp_path)
    out = r.stdout.decode()
    assert r.returncode == 0, (r.returncode, out[-300:], r.stderr.decode()[-500:])
    assert "ok, 0.3 s simulated" in out
