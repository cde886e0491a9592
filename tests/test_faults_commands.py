"""Faults and bad input of the commands besides ``pipesim run`` (plan, stability, linearize,
robustness, sweep, video) and of their Python entry points: one line naming the argument, exit 2;
outputs that are never written through a symbolic link, never silently replaced, never left
half-written; rows kept on Ctrl-C."""

from __future__ import annotations

import os

import numpy as np
import pytest

from pipesim.cli.main import main
from pipesim.errors import ConfigError, PipesimError

from _cli_errors import one_line_error, refused  # noqa: E402


# ---- pipesim plan ------------------------------------------------------------------------------

PLAN = ["plan", "--params", "table3", "--pipe", "vertical", "--from", "0", "--to", "0.05"]


def test_plan_force_replaces_a_symlink_and_never_writes_through_it(tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    link = tmp_path / "ref.csv"
    link.symlink_to(victim)
    assert main(PLAN + ["--out", str(link)]) == 2
    one_line_error(capsys, "exists", "--force")
    assert main(PLAN + ["--out", str(link), "--force"]) == 0
    assert victim.read_text() == "precious\n"
    assert not link.is_symlink() and link.read_text().startswith("t,phi,alpha,z\n")
    assert oct(link.stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ref.csv", "victim.txt"]   # no temporary file left


def _umask():
    m = os.umask(0o022)
    os.umask(m)
    return m


@pytest.mark.parametrize("to, needle", [("1e9", "at most 100 m"), ("-1e12", "at most 100 m")])
def test_plan_of_a_huge_distance_is_one_line(tmp_path, capsys, to, needle):
    argv = [a if a != "0.05" else to for a in PLAN]
    assert main(argv + ["--out", str(tmp_path / "r.csv")]) == 2
    one_line_error(capsys, needle, "z_goal - z_start")


def test_plan_out_under_a_file_or_a_folder_is_named(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("")
    assert main(PLAN + ["--out", str(f / "r.csv")]) == 2
    one_line_error(capsys, "is a file, not a folder")
    d = tmp_path / "d.csv"
    d.mkdir()
    assert main(PLAN + ["--out", str(d), "--force"]) == 2
    one_line_error(capsys, "is a folder")


# ---- pipesim stability and pipesim.stability ---------------------------------------------------

@pytest.mark.parametrize("argv, needle", [
    (["--alpha", "2", "--plant", "model"], "--alpha expects a steering angle in (-pi/2, pi/2) rad"),
    (["--alpha", "1.5707963", "--plant", "model"], "--alpha expects"),
    (["--creep", "1", "--plant", "mujoco"], "--creep applies to --plant model or kane"),
    (["--plant", "model", "--out", "somewhere"], "--out applies only with --sweep-speed"),
    (["--plant", "model", "--force"], "--force applies only with --sweep-speed"),
    (["--plant", "model", "--pipe", "sideways"], "--pipe must be 'vertical', 'horizontal'"),
    (["--plant", "model", "--pipe", "5"], "--pipe: pipe inclination must lie in [-pi/2, pi/2]"),
    (["--sweep-speed", "1:5:1000000000"], "N <= 1000"),
])
def test_stability_cli_bad_input_is_one_line_exit_2(capsys, argv, needle):
    assert main(["stability", *argv]) == 2
    one_line_error(capsys, needle)


def _fake_sweep(calls, interrupt_at=None):
    def sweep_speed(params, speeds, alpha, *, plants, creep=None, **kw):
        calls.append(speeds[0])
        if interrupt_at is not None and len(calls) > interrupt_at:
            raise KeyboardInterrupt
        return [{"speed": speeds[0], "mujoco_speed": speeds[0], "mujoco_growth": 0.1 * speeds[0],
                 "mujoco_frequency": 0.0, "mujoco_verdict": "unstable", "model_growth": 0.1 * speeds[0],
                 "model_frequency": 0.0, "model_verdict": "unstable"}]
    return sweep_speed


def test_stability_sweep_refuses_to_replace_its_table_without_force_and_never_writes_through_links(
        tmp_path, capsys, monkeypatch):
    import pipesim.stability.analysis as analysis

    monkeypatch.setattr(analysis, "sweep_speed", _fake_sweep([]))
    out = tmp_path / "stab"
    argv = ["stability", "--sweep-speed", "2:4:3", "--out", str(out)]
    assert main(argv) == 0
    assert (out / "stability.csv").read_text().count("\n") == 4 and (out / "stability.png").is_file()
    capsys.readouterr()
    assert main(argv) == 2
    one_line_error(capsys, "already holds stability.csv, stability.png", "--force")
    victim = tmp_path / "victim.csv"
    victim.write_text("precious\n")
    (out / "stability.csv").unlink()
    (out / "stability.csv").symlink_to(victim)
    assert main(argv + ["--force"]) == 0
    assert victim.read_text() == "precious\n" and not (out / "stability.csv").is_symlink()
    link = tmp_path / "link"
    link.symlink_to(out)
    assert main(["stability", "--sweep-speed", "2:4:3", "--out", str(link), "--force"]) == 2
    one_line_error(capsys, "is a symbolic link")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "stab", "victim.csv"]


def test_stability_sweep_interrupted_keeps_the_rows_computed_exit_130(tmp_path, capsys, monkeypatch):
    import pipesim.stability.analysis as analysis

    calls = []
    monkeypatch.setattr(analysis, "sweep_speed", _fake_sweep(calls, interrupt_at=2))
    out = tmp_path / "stab"
    assert main(["stability", "--sweep-speed", "2:6:5", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "interrupted after 2 of 5 speeds" in err
    assert sorted(p.name for p in out.iterdir()) == ["stability.partial.csv"]    # no table that looks complete
    lines = (out / "stability.partial.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[1].startswith("2.0,") and lines[2].startswith("3.0,")


def _stability_calls():
    from pipesim.params import load_params
    from pipesim.stability.analysis import stability, sweep_speed
    from pipesim.stability.linearize import linearize

    P = load_params("table3")
    m = {"plant": "model"}
    return [
        ("params as a name", lambda: stability("table3", 10, 0.3, **m), ["stability(params=...)", "'table3' (str)"]),
        ("omega as text", lambda: stability(P, "10", 0.3, **m), ["stability(omega=...)", "'10' (str)"]),
        ("alpha None", lambda: stability(P, 10, None, **m), ["stability(alpha=...)", "None (NoneType)"]),
        ("horizon as text", lambda: stability(P, 10, 0.3, horizon="5", **m), ["stability(horizon=...)"]),
        ("pipe unknown", lambda: stability(P, 10, 0.3, pipe="sideways", **m), ["stability(pipe=...)", "sideways"]),
        ("gravity 'no'", lambda: stability(P, 10, 0.3, gravity="no", **m), ["stability(gravity=...)", "'no'"]),
        ("creep a list", lambda: stability(P, 10, 0.3, creep=[1, 2], **m), ["stability(creep=...)", "(list)"]),
        ("creep True", lambda: stability(P, 10, 0.3, creep=True, **m), ["stability(creep=...)", "(bool)"]),
        ("creep on MuJoCo", lambda: stability(P, 10, 0.3, plant="mujoco", creep=1.0),
         ["stability(creep=...) applies to plant model or kane"]),
        ("option on the model", lambda: stability(P, 10, 0.3, foo=1, **m), ["foo", "plant 'model'", "none"]),
        ("option on kane", lambda: stability(P, 10, 0.3, plant="kane", foo=1), ["foo", "speed_bandwidth"]),
        ("option on MuJoCo", lambda: stability(P, 10, 0.3, plant="mujoco", foo=1), ["foo", "eps"]),
        ("sweep speeds as text", lambda: sweep_speed(P, "1,2", 0.3, plants=("model",)), ["sweep_speed(speeds=...)"]),
        ("sweep speed NaN", lambda: sweep_speed(P, [float("nan")], 0.3, plants=("model",)),
         ["sweep_speed(speeds=...)[0]", "nan"]),
        ("sweep no speeds", lambda: sweep_speed(P, [], 0.3, plants=("model",)), ["non-empty"]),
        ("sweep plants a string", lambda: sweep_speed(P, [1], 0.3, plants="model"), ["sweep_speed(plants=...)"]),
        ("sweep plant unknown", lambda: sweep_speed(P, [1], 0.3, plants=("foo",)), ["sweep_speed(plants=...)", "foo"]),
        ("linearize speed as text", lambda: linearize(P, "1", 0.2, plant="model"), ["linearize(speed=...)", "'1'"]),
        ("linearize params as a name", lambda: linearize("table3", 1, 0.2, plant="model"), ["linearize(params=...)"]),
        ("linearize gravity 'no'", lambda: linearize(P, 1, 0.2, plant="model", gravity="no"),
         ["linearize(gravity=...)"]),
    ]


@pytest.mark.parametrize("k", range(len(_stability_calls())), ids=[c[0] for c in _stability_calls()])
def test_stability_api_misuse_is_a_clear_error(k):
    _name, call, words = _stability_calls()[k]
    with pytest.raises(ConfigError) as err:
        call()
    msg = str(err.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


def test_stability_api_takes_numpy_scalars():
    from pipesim.params import load_params
    from pipesim.stability.analysis import stability

    r = stability(load_params("table3"), np.float32(10), np.float64(0.3), plant="model")
    assert r.omega == 10.0 and r.verdict == "unstable"


# ---- pipesim linearize --out -------------------------------------------------------------------

def test_linearize_out_is_not_replaced_without_force_nor_written_through_links(tmp_path, capsys):
    out = tmp_path / "lin"
    argv = ["linearize", "--plant", "model", "--out", str(out)]
    assert main(argv) == 0
    first = (out / "A_r.csv").read_text()
    assert sorted(p.name for p in out.iterdir()) == ["A_r.csv", "B_r.csv", "linearize.json", "linearize.npz"]
    capsys.readouterr()
    assert main(argv + ["--speed", "3"]) == 2
    one_line_error(capsys, "already holds A_r.csv, B_r.csv, linearize.json, linearize.npz", "--force")
    assert (out / "A_r.csv").read_text() == first
    victim = tmp_path / "victim.csv"
    victim.write_text("precious\n")
    (out / "A_r.csv").unlink()
    (out / "A_r.csv").symlink_to(victim)
    (out / "A.csv").write_text("a MuJoCo linearisation's full A, from an earlier run\n")
    assert main(argv + ["--speed", "3", "--force"]) == 0
    assert victim.read_text() == "precious\n" and not (out / "A_r.csv").is_symlink()
    assert (out / "A_r.csv").read_text() != first
    # no file of the earlier linearisation stays beside the new ones
    assert sorted(p.name for p in out.iterdir()) == ["A_r.csv", "B_r.csv", "linearize.json", "linearize.npz"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    link = tmp_path / "link"
    link.symlink_to(out)
    capsys.readouterr()
    assert main(["linearize", "--plant", "model", "--out", str(link), "--force"]) == 2
    one_line_error(capsys, "is a symbolic link")
    assert main(["linearize", "--plant", "model", "--force"]) == 2
    one_line_error(capsys, "--force applies only with --out")


# ---- pipesim robustness ------------------------------------------------------------------------

MC = os.path.join(os.path.dirname(__file__), "..", "src", "pipesim", "data", "robustness", "montecarlo_adams.csv")


def _mc_variant(tmp_path, name, edit):
    import csv

    with open(MC, newline="") as fh:
        rows = list(csv.reader(fh))
    edit(rows)
    p = tmp_path / f"{name}.csv"
    with open(p, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    return p


@pytest.mark.parametrize("name, edit, needle", [
    ("short_rows", lambda rows: rows.__setitem__(slice(1, None), [r[:-3] for r in rows[1:]]),
     "line 2: 25 cells, the header has 28"),
    ("text_metric", lambda rows: rows[3].__setitem__(rows[0].index("phi_err_rms"), "abc"),
     "line 4: column phi_err_rms is 'abc', expected a number"),
    ("unknown_outcome", lambda rows: rows[2].__setitem__(rows[0].index("outcome"), "great"),
     "line 3: column outcome is 'great'"),
])
def test_robustness_refuses_a_malformed_summary_by_line(tmp_path, capsys, name, edit, needle):
    p = _mc_variant(tmp_path, name, edit)
    assert main(["robustness", str(p), "--out", str(tmp_path / "o")]) == 2
    one_line_error(capsys, needle, f"{name}.csv")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("data, needle", [
    ("t,phi\n".encode("utf-16"), "is UTF-16 text"),
    (bytes(range(1, 256)) * 4 + b"\x00", "is a binary file"),
])
def test_robustness_refuses_utf16_and_binary_summaries(tmp_path, capsys, data, needle):
    p = tmp_path / "summary.csv"
    p.write_bytes(data)
    assert main(["robustness", str(p)]) == 2
    one_line_error(capsys, needle, "sweep summary")


def test_robustness_outputs_not_replaced_without_force_nor_written_through_links(tmp_path, capsys):
    out = tmp_path / "rob"
    assert main(["robustness", MC, "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert "robustness_stats.csv" in names
    capsys.readouterr()
    assert main(["robustness", MC, "--out", str(out)]) == 2
    one_line_error(capsys, "already holds robustness_distributions.png", "--force")
    victim = tmp_path / "victim.csv"
    victim.write_text("precious\n")
    (out / "robustness_stats.csv").unlink()
    (out / "robustness_stats.csv").symlink_to(victim)
    assert main(["robustness", MC, "--out", str(out), "--force"]) == 0
    assert victim.read_text() == "precious\n" and not (out / "robustness_stats.csv").is_symlink()
    assert sorted(p.name for p in out.iterdir()) == names
    link = tmp_path / "link"
    link.symlink_to(out)
    capsys.readouterr()
    assert main(["robustness", MC, "--out", str(link), "--force"]) == 2
    one_line_error(capsys, "is a symbolic link")
    afile = tmp_path / "afile"
    afile.write_text("")
    assert main(["robustness", MC, "--out", str(afile)]) == 2
    one_line_error(capsys, "--out", "exists and is not a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "link", "rob", "victim.csv"]


# ---- scenario files ----------------------------------------------------------------------------

SC_HEAD = 'name = "s"\ntitle = "t"\n[[runs]]\nid = "a"\ncontroller = "smc"\nt_end = 0.05\n'


@pytest.mark.parametrize("tail, needle", [
    ('[[sweeps]]\nid = "g"\nspec = "doa_matlab"\n[[sweeps]]\nid = "g"\nspec = "doa_paper"\n', "sweep id 'g' appears twice"),
    ('[[validation]]\nid = "v"\nstep = "inverse_dynamics"\nbase = "a"\n'
     '[[validation]]\nid = "v"\nstep = "inverse_dynamics"\nbase = "a"\n', "validation id 'v' appears twice"),
    ('[[runs]]\nid = "b"\ncontroller = "fl"\ninputs_from = "a"\nt_end = 0.05\n',
     "run 'b': key 'controller' = 'fl' and key 'inputs_from' contradict each other"),
])
def test_scenario_contradictions_and_duplicate_ids_refused_at_load(tmp_path, tail, needle):
    from pipesim.study.scenarios import load_scenario

    f = tmp_path / "s.toml"
    f.write_text(SC_HEAD + tail)
    with pytest.raises(ConfigError) as err:
        load_scenario(f)
    assert needle in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("text, field, expected", [
    # a replay under a default controller still loads (the replay's controller is 'none')
    ('[defaults]\ncontroller = "smc"\nt_end = 0.05\n[[runs]]\nid = "a"\n[[runs]]\nid = "b"\ninputs_from = "a"\n',
     "controller", ["smc", "none"]),
    # defaults may hold keys some runs do not use (model off the analytic plant, flow_speed without a drag)
    ('[defaults]\nflow_speed = 4.0\nmodel = "corrected"\nt_end = 0.05\n'
     '[[runs]]\nid = "a"\nplant = "mujoco"\n[[runs]]\nid = "b"\ndrag = "eq60"\n',
     "plant", ["mujoco", "analytic"]),
], ids=["replay-under-default-controller", "defaults-with-keys-some-runs-do-not-use"])
def test_scenario_defaults_that_some_runs_do_not_use_still_load(tmp_path, text, field, expected):
    from pipesim.study.scenarios import load_scenario

    f = tmp_path / "s.toml"
    f.write_text('name = "s"\n' + text)
    assert [getattr(r, field) for r in load_scenario(f).runs] == expected


@pytest.mark.parametrize("call, needle", [
    (lambda: __import__("pipesim.study.scenarios", fromlist=["x"]).load_scenario("adams_study", quick="yes"),
     "load_scenario(quick=...) must be true or false, got 'yes' (str)"),
    (lambda: __import__("pipesim.study.scenarios", fromlist=["x"]).load_scenario(None),
     "load_scenario(name_or_file=...)"),
])
def test_load_scenario_checks_its_arguments(call, needle):
    with pytest.raises(ConfigError) as err:
        call()
    assert needle in str(err.value)


# ---- pipe files --------------------------------------------------------------------------------

DEP = "z = 0.2\nangle = 1\nheight = 0.003\nlength = 0.015\nshape = 'cap'\n"


@pytest.mark.parametrize("text, needle", [
    ("[pipe]\ntransition = 0.01\n", "key 'transition' rounds the corners of 'radius_profile'"),
    ("[pipe]\n[[pipe.deposits]]\n" + DEP + "width = 7\n", "deposits[0]: key 'width' must be at most 2 pi"),
    ("[pipe]\n[[pipe.friction_zones]]\nz = 0.2\nlength = 0.1\nwall_friction = 0.3\nangle = 1\n",
     "friction_zones[0]: key 'angle' places a patch of 'width' rad, and 'width' is missing"),
    ("[pipe]\ninclination = 'vertical'\n[other]\nx = 1\n", "top-level key 'other' is unknown"),
])
def test_pipe_file_irrelevant_or_impossible_keys_refused_naming_file_and_key(tmp_path, capsys, text, needle):
    from pipesim.pipe import Pipe

    f = tmp_path / "p.toml"
    f.write_text(text)
    with pytest.raises(ConfigError) as err:
        Pipe.parse(str(f))
    assert needle in str(err.value) and "p.toml" in str(err.value)
    assert main(["run", "--pipe", str(f), "--t-end", "0.01", "--out", str(tmp_path / "r")]) == 2
    one_line_error(capsys, needle)
    assert not (tmp_path / "r").exists()


# ---- reference and inputs CSVs -----------------------------------------------------------------

@pytest.mark.parametrize("flag, text, needle", [
    ("--reference", "t,phi,alpha,t\n0,0,0,5\n0.1,0,0,5\n0.2,1,0,5\n0.3,1,0,5\n",
     "column t appears 2 times in the header"),
    ("--inputs", "t,T_m,T_s,T_m\n0,0,0,1\n0.1,0,0,1\n", "column T_m appears 2 times in the header"),
    ("--reference", "t,phi,alpha\n0,0,0\n1e-300,0,0\n2e-300,1,0\n3e-300,1,0\n", "its cubic spline overflows"),
])
def test_ambiguous_or_degenerate_csv_is_one_line(tmp_path, capsys, flag, text, needle):
    f = tmp_path / "x.csv"
    f.write_text(text)
    extra = ["--controller", "none"] if flag == "--inputs" else []
    assert main(["run", "--t-end", "0.05", *extra, flag, str(f), "--out", str(tmp_path / "r")]) == 2
    one_line_error(capsys, needle, "x.csv")


# ---- video sizes -------------------------------------------------------------------------------

def test_video_larger_than_the_framebuffer_is_refused_up_front(tmp_path, capsys):
    assert main(["video", "--scenario", "adams_study", "--quick", "--out", str(tmp_path / "v.mp4"),
                 "--width", "100000"]) == 2
    one_line_error(capsys, "video width must be an even integer of 32 to 8192 pixels", "100000")


@pytest.mark.parametrize("argv, needle", [
    (["--videos", "--width", "100000"], "video width must be an even integer of 32 to 8192 pixels"),
    (["--width", "320"], "--width applies only with --videos"),
    (["--fps", "10"], "--fps applies only with --videos"),
])
def test_reproduce_video_options_checked_before_any_run(tmp_path, capsys, argv, needle):
    out = tmp_path / "rep"
    assert main(["reproduce", "--quick", "--out", str(out), "--workers", "1", "--no-progress", *argv]) == 2
    one_line_error(capsys, needle)
    assert not out.exists() or not any(out.iterdir())


# ---- worker counts -----------------------------------------------------------------------------

def test_local_workers_beyond_eight_per_core_refused_before_any_process_starts():
    from pipesim.sweeps.executors import MAX_WORKERS_PER_CORE, default_workers, open_executor

    limit = MAX_WORKERS_PER_CORE * default_workers()
    with pytest.raises(ConfigError, match=rf"--workers must be at most {limit} on this machine.*got 100000"):
        open_executor(100000)
    with pytest.raises(ConfigError, match="--workers must be at most"):
        open_executor(limit + 1, "local")
    with open_executor(1) as ex:
        assert ex.workers == 1


def test_sweep_with_a_huge_worker_count_is_one_line(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text('name = "s"\n[base]\nt_end = 0.01\n[[axes]]\nkey = "t_end"\nvalues = [0.01, 0.02]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "100000", "--no-progress"]) == 2
    one_line_error(capsys, "--workers must be at most")


@pytest.mark.parametrize("argv", [
    ["run", "--t-end", "0.01"], ["linearize", "--plant", "model"], ["stability", "--sweep-speed", "1:2:2"],
    ["robustness", MC], ["sweep", "doa_matlab"], ["reproduce"], ["plan", "--pipe", "vertical", "--from", "0",
                                                                     "--to", "0.1"],
])
def test_an_empty_out_is_refused_not_taken_for_the_default_or_no_output(tmp_path, capsys, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--out", ""]) == 2
    one_line_error(capsys, "--out must name a path, got ''")
    assert list(tmp_path.iterdir()) == []


# ---- your own controller: SystemExit and describe() --------------------------------------------

USER_CASES = {
    "exit_in_init": ("class C:\n    def __init__(self):\n        raise SystemExit(0)\n"
                     "    def __call__(self, t, x, r):\n        return (0.0, 0.0)\n", 2, "C() raised SystemExit: 0"),
    "describe_not_json": ("class C:\n    def __call__(self, t, x, r):\n        return (0.0, 0.0)\n"
                          "    def describe(self):\n        return {'x': object()}\n", 2,
                          "describe() must return a dict of JSON values"),
    "describe_not_dict": ("class C:\n    def __call__(self, t, x, r):\n        return (0.0, 0.0)\n"
                          "    def describe(self):\n        return 5\n", 2, "got int 5"),
}


@pytest.mark.parametrize("case", sorted(USER_CASES))
def test_user_controller_exit_or_unstorable_describe_refused_before_the_run(tmp_path, capsys, case):
    src, code, needle = USER_CASES[case]
    f = tmp_path / "ctl.py"
    f.write_text(src)
    out = tmp_path / "run"
    assert main(["run", "--controller", f"{f}:C", "--t-end", "0.02", "--out", str(out)]) == code
    one_line_error(capsys, needle)
    assert not out.exists()


def test_user_controller_calling_sys_exit_midway_fails_the_run_with_its_rows(tmp_path, capsys):
    import json

    f = tmp_path / "ctl.py"
    f.write_text("import sys\nclass C:\n    def __call__(self, t, x, r):\n        if t > 0.005:\n"
                 "            sys.exit(3)\n        return (0.0, 0.0)\n")
    out = tmp_path / "run"
    assert main(["run", "--controller", f"{f}:C", "--t-end", "0.02", "--out", str(out)]) == 1
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "failed" and "SystemExit: 3" in man["failure"]["message"]
    assert man["failure"]["time"] == pytest.approx(0.006)


def test_reproduce_into_a_file_says_it_is_a_file(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    for extra in ([], ["--force"], ["--resume"]):
        assert main(["reproduce", "--scenario", "adams_study", "--out", str(f), *extra]) == 2
        one_line_error(capsys, "exists and is not a folder")
    assert f.read_text() == "x"


# ---- saved run folders -------------------------------------------------------------------------

def test_load_result_checks_its_argument_and_a_truncated_csv_is_one_line(tmp_path, capsys):
    from pipesim.results import load_result, read_manifest

    for f in (load_result, read_manifest):
        with pytest.raises(ConfigError, match=rf"{f.__name__}\(run_dir=...\) must be the path of a run folder, "
                                               r"got 5 \(int\)"):
            f(5)
    run = tmp_path / "run"
    assert main(["run", "--t-end", "0.02", "--out", str(run)]) == 0
    text = (run / "results.csv").read_text()
    (run / "results.csv").write_text(text.splitlines()[0] + "\n")       # the header only
    capsys.readouterr()
    with _no_warnings():
        with pytest.raises(ConfigError, match="has 0 rows, the manifest says 21: the folder is incomplete"):
            load_result(run)


class _no_warnings:
    def __enter__(self):
        import warnings

        self._w = warnings.catch_warnings(record=True)
        self.caught = self._w.__enter__()
        warnings.simplefilter("always")
        return self

    def __exit__(self, *exc):
        self._w.__exit__(*exc)
        assert not [w for w in self.caught if issubclass(w.category, UserWarning)], [str(w.message) for w in self.caught]
        return False


@pytest.mark.parametrize("argv, needle", [
    (["reproduce", "--scenario", "adams_study", "--out", "/proc/pipesim-no-such/x"],
     "output folder '/proc/pipesim-no-such/x' cannot be created"),
    (["video", "--scenario", "adams_study", "--quick", "--out", "/proc/pipesim-no-such/v.mp4"],
     "--out '/proc/pipesim-no-such/v.mp4': '/proc/pipesim-no-such' does not exist"),
])
def test_uncreatable_outputs_are_named_before_any_work(capsys, argv, needle):
    assert main(argv) == 2
    one_line_error(capsys, needle)


# ---- sweep members whose robot cannot sit in the pipe ------------------------------------------

@pytest.mark.parametrize("pipe, axes, needle", [
    ("[pipe]\nradius_profile = [[0, 0.1325], [1, 0.1315]]\n", 'key = "offset.phi"\nvalues = [0, 0.1]\n',
     "member 0 (offset.phi = 0): pipe: radius_profile point 0 (z = 0 m): radius 0.1325 m extends every leg"),
    ("[pipe]\n[[pipe.deposits]]\nz = 0.3\nangle = 0\nheight = 0.002\nlength = 0.02\nwidth = 0.2\n",
     'key = "offset.phi"\nvalues = [0, 0.1]\n', "member 0 (offset.phi = 0): the analytic plant represents"),
    ("[pipe]\nradius_profile = [[0, 0.12], [0.001, 0.116]]\n", 'key = "set.leg_travel"\nvalues = [0.01, 0.0001]\n',
     "member 1 (set.leg_travel = 0.0001): pipe: radius_profile point 1 (z = 0.001 m): radius 0.116 m needs every "
     "leg compressed by 4 mm"),
])
def test_sweep_member_whose_robot_cannot_sit_in_its_pipe_is_refused_before_anything_runs(tmp_path, capsys, pipe,
                                                                                          axes, needle):
    p = tmp_path / "p.toml"
    p.write_text(pipe)
    spec = tmp_path / "s.toml"
    spec.write_text(f'name = "s"\n[base]\nt_end = 0.05\npipe = "{p}"\n[[axes]]\n{axes}')
    out = tmp_path / "o"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress"]) == 2
    one_line_error(capsys, needle)
    assert not out.exists()


@pytest.mark.parametrize("argv, needle", [
    (["run", "--t-en", "0.02"], "unrecognized arguments: --t-en 0.02"),
    (["sweep", "doa_matlab", "--out", "x", "--work", "1"], "unrecognized arguments: --work 1"),
    (["reproduce", "--out", "x", "--quic"], "unrecognized arguments: --quic"),
])
def test_an_abbreviated_flag_is_refused_not_taken_for_the_full_one(tmp_path, capsys, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    one_line_error(capsys, needle)
    assert list(tmp_path.iterdir()) == []


# ---- execute and run_sweep arguments -----------------------------------------------------------

def _exec_calls(tmp_path):
    from pipesim.runs import RunSpec, execute
    from pipesim.sweeps import load_sweep, run_sweep

    S = RunSpec(t_end=0.02)
    spec_file = tmp_path / "s.toml"
    spec_file.write_text('name = "s"\n[base]\nt_end = 0.01\n[[axes]]\nkey = "t_end"\nvalues = [0.01]\n')
    sp = load_sweep(str(spec_file))
    return [
        (lambda: execute(S, max_steps="10"), "execute(max_steps=...) must be an integer, got '10' (str)"),
        (lambda: execute(S, progress="yes"), "execute(progress=...) must be true or false, got 'yes' (str)"),
        (lambda: execute(S, metadata=[1]), "execute(metadata=...) must be a table, got [1] (list)"),
        (lambda: run_sweep("doa_matlab", tmp_path / "o"), "run_sweep(spec=...) must be a SweepSpec"),
        (lambda: run_sweep(sp, 5), "run_sweep(out=...) must be the path of a folder, got 5 (int)"),
        (lambda: run_sweep(sp, tmp_path / "o", resume="yes"), "run_sweep(resume=...) must be true or false"),
        (lambda: run_sweep(sp, tmp_path / "o", keep_series="no"), "run_sweep(keep_series=...) must be true or false"),
    ]


@pytest.mark.parametrize("k", range(7))
def test_execute_and_run_sweep_check_their_arguments(tmp_path, k):
    call, needle = _exec_calls(tmp_path)[k]
    with pytest.raises(ConfigError) as err:
        call()
    assert needle in str(err.value)
    assert not (tmp_path / "o").exists()


def test_robustness_refuses_the_summary_of_an_unfinished_sweep(tmp_path, capsys):
    import json
    import shutil

    d = tmp_path / "mc"
    d.mkdir()
    shutil.copyfile(MC, d / "summary.csv")
    (d / "manifest.json").write_text(json.dumps({"sweep": "montecarlo_adams", "source": "montecarlo_adams",
                                                 "members": 1500, "finished": 22, "complete": False,
                                                 "interrupted": True}))
    for arg in (d, d / "summary.csv"):
        assert main(["robustness", str(arg), "--out", str(tmp_path / "o")]) == 2
        one_line_error(capsys, "holds an unfinished sweep (22 of 1500 members, interrupted)",
                       "pipesim sweep montecarlo_adams --out", "--resume")
    assert not (tmp_path / "o").exists()
    (d / "manifest.json").write_text(json.dumps({"members": 1500, "finished": 1500, "complete": True}))
    assert main(["robustness", str(d), "--out", str(tmp_path / "o")]) == 0


def test_sweep_resume_recomputes_a_member_file_that_is_not_a_record(tmp_path, capsys):
    import json

    spec = tmp_path / "s.toml"
    spec.write_text('name = "s"\n[base]\nt_end = 0.02\n[[axes]]\nkey = "offset.phi"\nvalues = [0, 0.1, 0.2]\n')
    out = tmp_path / "o"
    argv = ["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress"]
    assert main(argv) == 0
    files = sorted((out / "members").iterdir())
    before = (out / "summary.csv").read_text()
    files[0].write_text("[1, 2]\n")                       # valid JSON, not a record
    files[1].write_text(json.dumps({"metrics": 5}))        # a record without its metrics
    capsys.readouterr()
    assert main(argv + ["--resume"]) == 0
    assert "(2 now" in capsys.readouterr().out
    assert (out / "summary.csv").read_text() == before


@pytest.mark.parametrize("value, off", [("1", True), ("yes", True), ("0", False), ("false", False), ("", False),
                                        (" Off ", False)])
def test_pipesim_no_native_zero_means_native_on(monkeypatch, value, off):
    from pipesim.multibody.native_walls import no_native_requested

    monkeypatch.setenv("PIPESIM_NO_NATIVE", value)
    assert no_native_requested() is off


@pytest.mark.parametrize("run, needle", [
    ('plant = "mujoco"\nmodel = "paper"\n', "key 'model' does not apply to plant 'mujoco'"),
    ('flow_speed = 3.0\n', "key 'flow_speed' does not apply to drag 'none'"),
    ('controller = "none"\ninputs = "X"\ncontroller_model = "paper"\n', "key 'controller_model' does not apply"),
])
def test_scenario_run_key_that_does_not_apply_is_refused_like_the_flag(tmp_path, run, needle):
    from pipesim.study.scenarios import load_scenario

    (tmp_path / "x.csv").write_text("t,T_m,T_s\n0,0,0\n1,0,0\n")
    f = tmp_path / "s.toml"
    f.write_text(f'name = "s"\n[[runs]]\nid = "a"\nt_end = 0.05\n{run}'.replace('"X"', f'"{tmp_path / "x.csv"}"'))
    with pytest.raises(ConfigError) as err:
        load_scenario(f)
    assert needle in str(err.value) and "run 'a'" in str(err.value)


@pytest.mark.parametrize("base, axis, needle", [
    ("", 'key = "flow_speed"\nvalues = [1, 2]\n', "member 0 (flow_speed = 1): key 'flow_speed' does not apply to drag 'none'"),
    ('plant = "mujoco"\n', 'key = "model"\nvalues = ["paper", "corrected"]\n',
     "key 'model' does not apply to plant 'mujoco'"),
    ("", 'key = "variant"\nvalues = [{ name = "a", drag = "eq60", flow_speed = 2 }, { name = "b", flow_speed = 3 }]\n',
     "member 1 (variant = 'b'): key 'flow_speed' does not apply to drag 'none'"),
])
def test_sweep_axis_over_a_key_the_member_ignores_is_refused(tmp_path, capsys, base, axis, needle):
    spec = tmp_path / "s.toml"
    spec.write_text(f'name = "s"\n[base]\nt_end = 0.05\n{base}[[axes]]\n{axis}')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "1", "--no-progress"]) == 2
    one_line_error(capsys, needle)


@pytest.mark.parametrize("kind, text, needle", [
    ("scenario", 'name = "s"\n[[runs]]\nid = "a"\nfoo = 1\n', "scenario 's', run 'a': key 'foo' is unknown"),
    ("sweep", 'name = "s"\n[base]\nt_end = 0.05\n[[axes]]\nkey = "offset.phi"\nstart = 0\nstop = 1\nnum = 0\n',
     "key 'num' must be an integer >= 1, got 0"),
])
def test_scenario_and_sweep_file_errors_name_the_file_as_well_as_the_key(tmp_path, capsys, kind, text, needle):
    f = tmp_path / "mine.toml"
    f.write_text(text)
    argv = ["run", "--scenario", str(f), "--t-end", "0.01"] if kind == "scenario" else ["sweep", str(f)]
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    one_line_error(capsys, needle, f"(in {f})")


@pytest.mark.parametrize("option, needle", [
    ("stop_on=5", "MujocoPlant(stop_on=...) must list event kinds among"),
    ("lost_wall_fraction=2", "MujocoPlant(lost_wall_fraction=...) must be <= 1"),
    ("settle_time=1e9", "MujocoPlant(settle_time=...) must be <= 1"),
])
def test_mujoco_plant_options_out_of_their_sense_are_one_line(tmp_path, capsys, option, needle):
    out = tmp_path / "r"
    refused(capsys, ["run", "--plant", "mujoco", "--t-end", "0.01", "--plant-option", option, "--out", str(out)],
            needle, out=out)


def test_analytic_plant_substeps_beyond_the_limit_is_one_line(tmp_path, capsys):
    assert main(["run", "--t-end", "0.01", "--plant-option", "substeps=1000000000", "--out", str(tmp_path / "r")]) == 2
    one_line_error(capsys, "substeps must be at most 100000 RK4 steps per control interval")


def test_mujoco_timestep_of_more_than_1e5_steps_per_interval_is_one_line(tmp_path, capsys):
    assert main(["run", "--plant", "mujoco", "--t-end", "0.01", "--plant-option", "timestep=1e-9",
                 "--out", str(tmp_path / "r")]) == 2
    one_line_error(capsys, "gives 1000000 physics steps per control interval of 0.001 s, more than 100000")
