"""Bad input and faults, second round: parameter sets and pipes MuJoCo cannot build, pipe features
made in Python, and the commands and entry points of stability, linearize, plan, sweep and
robustness. One line naming the argument, exit 2, no traceback; nothing silently ignored."""

from __future__ import annotations

import math

import pytest

from pipesim.cli.main import main
from pipesim.errors import ConfigError, PipesimError

from _cli_errors import one_line_error, refused  # noqa: E402


# ---- parameter sets and pipes the MuJoCo compiler refuses ----------------------------------------

def test_a_parameter_set_mujoco_cannot_compile_is_one_line(tmp_path, capsys):
    from importlib import resources

    text = (resources.files("pipesim") / "data/params/table3.toml").read_text()
    f = tmp_path / "tiny.toml"
    f.write_text(text.replace("wheel_mass = 0.012", "wheel_mass = 1e-300"))
    assert main(["run", "--params", str(f), "--plant", "mujoco", "--t-end", "0.05",
                 "--out", str(tmp_path / "r")]) == 2
    one_line_error(capsys, "MuJoCo cannot build", str(f), "mjMINVAL", "rotor_wheel_0")
    assert not (tmp_path / "r").exists()


def test_no_leg_travel_on_mujoco_is_one_line(tmp_path, capsys):
    refused(capsys, ["run", "--set", "leg_travel=0", "--plant", "mujoco", "--t-end", "0.05", "--out",
                     str(tmp_path / "r")], "leg_travel must be > 0 on the MuJoCo plant", "got 0.0", out=tmp_path / "r")


@pytest.mark.parametrize("table, key", [
    ("[[pipe.friction_zones]]\nz = 0.2\nlength = 1e300\nwall_friction = 0.3", "length"),
    ("[[pipe.deposits]]\nz = 1e11\nangle = 0.0\nheight = 0.003\nlength = 0.02\nwidth = 0.3", "z"),
    ("[[pipe.weld_beads]]\nz = -1e20\nheight = 0.001\nwidth = 0.004", "z"),
])
def test_a_pipe_feature_beyond_mujocos_largest_coordinate_is_one_line(tmp_path, capsys, table, key):
    f = tmp_path / "far.toml"
    f.write_text("[pipe]\n" + table + "\n")
    rc = main(["run", "--plant", "mujoco", "--pipe", str(f), "--t-end", "0.05", "--out", str(tmp_path / "r")])
    assert rc == 2
    one_line_error(capsys, "far.toml", f"key {key!r} must be at most 1e+10 m")


def test_pipe_features_made_in_python_are_checked_by_name():
    from pipesim.pipe import Deposit, FrictionZone, Pipe, WeldBead

    with pytest.raises(ConfigError, match=r"Deposit: key 'z' must be a finite number"):
        Deposit(z=math.nan, angle=0.0, height=0.003, length=0.01, width=0.3)
    with pytest.raises(ConfigError, match=r"Deposit: key 'shape' must be one of"):
        Deposit(z=0.2, angle=0.0, height=0.003, length=0.01, width=0.3, shape="blob")
    with pytest.raises(ConfigError, match=r"WeldBead: key 'height' must be a finite number > 0"):
        WeldBead(z=0.2, height=-1.0, width=0.01)
    with pytest.raises(ConfigError, match=r"FrictionZone: key 'wall_friction' must be >= 0"):
        FrictionZone(z=0.2, length=0.1, wall_friction=-3.0)
    with pytest.raises(ConfigError, match=r"FrictionZone: key 'length' must be a finite number > 0"):
        FrictionZone(z=0.2, length="0.1", wall_friction=0.3)
    with pytest.raises(ConfigError, match=r"radius_profile point 1 must be \[z, radius\], got 5"):
        Pipe(radius_profile=[[0.0, 0.11], 5])
    with pytest.raises(ConfigError, match=r"radius_profile must be a list of \[z, radius\] pairs"):
        Pipe(radius_profile="ab")
    # made whole, they are the ones a file gives
    d = Deposit(z=0.2, angle=1, height=0.003, length=0.02, width=0.3)
    assert isinstance(d.angle, float) and Pipe(deposits=(d,)).deposits == (d,)


# ---- pipesim linearize and pipesim.stability.linearize ----------------------------------------

def test_linearize_of_a_pipe_the_model_cannot_hold_is_exit_2_before_any_work(tmp_path, capsys):
    f = tmp_path / "wet.toml"
    f.write_text("[pipe]\ninclination = 'vertical'\n[[pipe.friction_zones]]\nz = 0.3\nlength = 0.1\n"
                 "wall_friction = 0.3\n")
    for plant in ("model", "mujoco"):       # was exit 1 ("pipesim: linearize: ..."), after MuJoCo's settle
        assert main(["linearize", "--plant", plant, "--pipe", str(f)]) == 2
        one_line_error(capsys, "1 friction zone", str(f))


def test_linearize_at_a_speed_that_overflows_is_one_line(capsys):
    assert main(["linearize", "--plant", "model", "--speed", "1e300"]) == 2     # LinAlgError traceback before
    one_line_error(capsys, "speed 1e+300 rad/s", "not finite")


@pytest.fixture(scope="module")
def table3():
    from pipesim.params import load_params

    return load_params("table3")


def _calls_lin(P):
    from pipesim.stability.linearize import compare, design_lqr_pair, linearize, model_at

    lin = linearize(P, 1.0, 0.2, plant="model")
    return [
        (lambda: linearize(P, 1.0, 0.2, plant="model", eps=0), ["linearize(eps=...)", "> 0"]),
        (lambda: linearize(P, 1.0, 0.2, plant="model", tolerance="x"), ["linearize(tolerance=...)", "'x' (str)"]),
        (lambda: linearize(P, 1.0, 0.2, plant="mujoco", settle=-1), ["linearize(settle=...)", "> 0"]),
        (lambda: linearize(P, 1.0, 0.2, plant="mujoco", plant_options=[1]), ["linearize(plant_options=...)",
                                                                              "(list)"]),
        (lambda: linearize(P, 1.0, 0.2, plant="model", plant_options={"timestep": 1e-3}),
         ["linearize(plant_options=...) applies to plant 'mujoco'"]),
        (lambda: linearize(P, 1.0, 0.2, plant="model", settle=0.1), ["linearize(settle=...) applies to plant"]),
        (lambda: model_at(P, "lin.npz"), ["model_at(lin=...)", "a Linearization", "(str)"]),
        (lambda: compare(lin, None), ["compare(model_lin=...)", "(NoneType)"]),
        (lambda: design_lqr_pair(P, None), ["design_lqr_pair(lin=...)", "(NoneType)"]),
    ]


def test_linearize_entry_points_check_their_arguments_by_name(table3):
    for call, needles in _calls_lin(table3):
        with pytest.raises(ConfigError) as exc:
            call()
        for n in needles:
            assert n in str(exc.value), (n, str(exc.value))


# ---- pipesim stability and pipesim.stability.analysis -------------------------------------------

def _pipe_file(tmp_path, text):
    f = tmp_path / "p.toml"
    f.write_text("[pipe]\ninclination = 'horizontal'\n" + text)
    return str(f)


@pytest.mark.parametrize("plant", ["model", "kane", "mujoco"])
def test_stability_refuses_pipe_features_it_would_ignore(tmp_path, capsys, plant):
    f = _pipe_file(tmp_path, "[[pipe.deposits]]\nz = 0.3\nangle = 0.0\nheight = 0.003\nlength = 0.02\nwidth = 0.3\n")
    assert main(["stability", "--plant", plant, "--pipe", f]) == 2     # exit 0, the deposit unused, before
    one_line_error(capsys, "--pipe", "straight pipe of one radius", "1 deposit", f)


@pytest.mark.parametrize("argv", [["--plant", "model"], ["--plant", "kane"], ["--sweep-speed", "1:2:2"]])
def test_stability_refuses_a_radius_the_model_plants_would_ignore(tmp_path, capsys, argv):
    f = _pipe_file(tmp_path, "radius = 0.105\n")
    out = ["--out", str(tmp_path / "s")] if "--sweep-speed" in argv else []
    assert main(["stability", "--pipe", f] + argv + out) == 2       # the model plants ran at R = 0.11 m
    one_line_error(capsys, "--pipe", "own radius R = b + r = 0.11 m", "got radius 0.105 m")
    assert not (tmp_path / "s").exists()


def test_stability_at_the_robots_own_radius_is_the_default_pipe(tmp_path, table3):
    from pipesim.stability.analysis import stability

    f = _pipe_file(tmp_path, "radius = 0.11\n")
    a, b = stability(table3, 10.0, 0.3, plant="model", pipe=f), stability(table3, 10.0, 0.3, plant="model")
    assert a.largest_growth == b.largest_growth


def test_sweep_speed_refuses_bad_arguments_instead_of_recording_them_in_every_row(table3):
    from pipesim.stability.analysis import sweep_speed

    for kw, needles in [
        (dict(params="table3"), ["sweep_speed(params=...)", "(str)"]),     # each row's model_error before
        (dict(alpha="0.3"), ["sweep_speed(alpha=...)", "(str)"]),
        (dict(alpha=2.0), ["sweep_speed(alpha=...)", "(-pi/2, pi/2)"]),
        (dict(bogus=1), ["sweep_speed: option(s) bogus", "plant 'model'"]),
        (dict(creep=0.0), ["sweep_speed(creep=...)", "> 0"]),
        (dict(horizon=-1.0), ["sweep_speed(horizon=...)"]),
    ]:
        args = dict(params=table3, speeds=[5.0, 10.0], alpha=0.3, plants=("model",))
        args.update(kw)
        with pytest.raises(ConfigError) as exc:
            sweep_speed(**args)
        for n in needles:
            assert n in str(exc.value), (n, str(exc.value))


def test_held_screw_checks_its_arguments_by_name(table3):
    from pipesim.stability.held import HeldScrew, OperatingPoint

    for kw, needle in [(dict(point=None), "HeldScrew(point=...)"), (dict(params="table3"), "HeldScrew(params=...)"),
                       (dict(speed_bandwidth=-1.0), "HeldScrew(speed_bandwidth=...)"),
                       (dict(plant_options=[1]), "HeldScrew(plant_options=...)"),
                       (dict(model_edit=5), "HeldScrew(model_edit=...)")]:
        args = dict(params=table3, point=OperatingPoint(10.0, 0.3))
        args.update(kw)
        with pytest.raises(ConfigError, match=needle.replace("(", r"\(").replace(")", r"\)")):
            HeldScrew(**args)


# ---- pipesim robustness --------------------------------------------------------------------------

def test_robustness_of_two_monte_carlo_sweeps_into_one_folder_is_refused_before_drawing(tmp_path, capsys):
    import os
    import shutil

    mc = os.path.join(os.path.dirname(__file__), "..", "src", "pipesim", "data", "robustness", "montecarlo_adams.csv")
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    shutil.copy(mc, a)
    shutil.copy(mc, b)
    out = tmp_path / "o"
    # the first was drawn into o, then the second refused ("already holds"), or with --force replaced it
    for extra in ([], ["--force"]):
        assert main(["robustness", str(a), str(b), "--out", str(out)] + extra) == 2
        one_line_error(capsys, "a.csv'", "b.csv'", "same folder", "one pipesim robustness each")
        assert not out.exists()
    assert main(["robustness", str(a), str(a)]) == 2          # the same DIR twice: its default folder twice
    one_line_error(capsys, "same folder")
    assert not (tmp_path / "robustness").exists()


# ---- pipesim.planning -----------------------------------------------------------------------------

BYPASS = "src/pipesim/data/pipes/obstacle_bypass.toml"


def test_planning_entry_points_check_their_arguments_by_name(table3):
    import os

    from pipesim.planning import WheelLayout, check_reference, recorded_clearance
    from pipesim.planning.planner import fixed_pitch_reference, plan_pitch
    from pipesim.references import make_reference

    pipe = os.path.join(os.path.dirname(__file__), "..", BYPASS)
    ref = make_reference("eq61")
    for call, needles in [
        # raw AttributeError, ZeroDivisionError, TypeError, ValueError or KeyError before
        (lambda: fixed_pitch_reference("table3", pipe, 0.0, 0.1, 0.5), ["fixed_pitch_reference(params=...)", "(str)"]),
        (lambda: fixed_pitch_reference(table3, pipe, 0.0, 0.1, -1.0), ["fixed_pitch_reference(alpha=...)",
                                                                       "in (0, 1.4]"]),   # "> 0 in [-inf, 1.4]"
        (lambda: plan_pitch(table3, pipe, 0.0, 0.1, alpha_min=-0.2), ["plan_pitch(alpha_min=...)", "in (0, 1.4]"]),
        (lambda: plan_pitch(table3, pipe, 0.0, 0.1, hold=-1.0), ["plan_pitch(hold=...)", ">= 0, got -1.0"]),
        (lambda: check_reference(None, table3, pipe, t_end=0.1), ["check_reference(reference=...)", "(NoneType)"]),
        (lambda: check_reference(ref, "table3", pipe, t_end=0.1), ["check_reference(params=...)", "(str)"]),
        (lambda: check_reference(ref, table3, pipe, t_end=0.1, dt=0), ["check_reference(dt=...)", "> 0"]),
        (lambda: check_reference(ref, table3, pipe, t_end=math.nan), ["check_reference(t_end=...)"]),
        (lambda: check_reference(ref, table3, pipe, t_end=-1.0), ["check_reference(t_end=...)", "> 0"]),
        (lambda: check_reference(ref, table3, pipe, t_end=1e9), ["check_reference: t_end / dt", "at most"]),
        (lambda: check_reference(ref, table3, pipe, t_end=0.1, z_start="0"), ["check_reference(z_start=...)"]),
        (lambda: check_reference(ref, table3, pipe), ["check_reference(t_end=...) is needed"]),
        (lambda: recorded_clearance(None, table3, pipe), ["recorded_clearance(result=...)", "(NoneType)"]),
        (lambda: WheelLayout.of("table3", pipe), ["WheelLayout.of(params=...)", "(str)"]),
    ]:
        with pytest.raises(ConfigError) as exc:
            call()
        for n in needles:
            assert n in str(exc.value), (n, str(exc.value))
    assert check_reference(ref, table3, pipe, t_end=0.1).z.shape == (401,)


# ---- pipesim sweep ---------------------------------------------------------------------------------

SPEC = 'name = "tiny"\n{top}[base]\nplant = "analytic"\nt_end = 0.05\n[[axes]]\nkey = "set.normal_force"\n{axis}\n'


@pytest.mark.parametrize("top, axis, needles", [
    ('title = 5\n', "values = [10.0]", ["key 'title' must be a string", "5 (int)"]),             # kept as '5'
    ('description = ["x"]\n', "values = [10.0]", ["key 'description' must be a string", "(list)"]),
    ("", "start = -1e308\nstop = 1e308\nnum = 3", ["start = -1e+308 to stop = 1e+308", "wider than a float"]),
])
def test_sweep_spec_metadata_and_an_overflowing_range_are_one_line(tmp_path, capsys, top, axis, needles):
    f = tmp_path / "tiny.toml"
    f.write_text(SPEC.format(top=top, axis=axis))
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--workers", "1"]) == 2
    one_line_error(capsys, "tiny.toml", *needles)      # the range: two numpy RuntimeWarnings first, before
    assert not (tmp_path / "o").exists()


def _finished_sweep(tmp_path, capsys):
    """``(spec file, out)`` of a finished two-member sweep (its output read off)."""
    f = tmp_path / "tiny.toml"
    f.write_text(SPEC.format(top="", axis="values = [10.0, 12.0]"))
    out = tmp_path / "o"
    assert main(["sweep", str(f), "--out", str(out), "--workers", "1"]) == 0
    capsys.readouterr()
    return f, out


def test_sweep_never_writes_its_members_through_a_symbolic_link(tmp_path, capsys):
    f, out = _finished_sweep(tmp_path, capsys)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for p in (out / "members").iterdir():
        p.unlink()
    (out / "members").rmdir()
    (out / "members").symlink_to(elsewhere)
    assert main(["sweep", str(f), "--out", str(out), "--workers", "1", "--resume"]) == 2
    one_line_error(capsys, "members/ is a symbolic link")
    assert list(elsewhere.iterdir()) == []          # both member records had been written into it


# ---- --set and the option flags ---------------------------------------------------------------------

@pytest.mark.parametrize("argv, needles", [
    (["run", "--set", "wall_friction=1", "--set", "wall_friction=2"], ["--set expects each KEY once",
                                                                       "'wall_friction' twice"]),
    (["run", "--plant-option", "substeps=2", "--plant-option", "substeps=3"], ["--plant-option", "'substeps' twice"]),
    (["run", "--controller", "smc", "--switching", "sign", "--controller-option", "switching=tanh"],
     ["--controller-option 'switching=tanh'", "--switching 'sign'", "give one"]),
    (["stability", "--plant", "model", "--set", "normal_force=10", "--set", "normal_force=20"], ["twice"]),
])
def test_a_key_given_twice_is_refused_not_taken_last(tmp_path, capsys, argv, needles):
    out = ["--t-end", "0.05", "--out", str(tmp_path / "r")] if argv[0] == "run" else []
    assert main(argv + out) == 2          # the last one had silently won
    one_line_error(capsys, *needles)
    assert not (tmp_path / "r").exists()


def test_plan_refuses_a_radius_profile_it_would_ignore(tmp_path, capsys):
    f = tmp_path / "prof.toml"
    f.write_text("[pipe]\nradius_profile = [[0.0, 0.11], [0.3, 0.105]]\n[[pipe.deposits]]\nz = 0.25\nangle = 1.0\n"
                 "height = 0.002\nlength = 0.02\nwidth = 0.3\n")
    out = tmp_path / "ref.csv"
    # planned at R = 0.11 m throughout (alpha 0.691 rad where 0.105 m needs 0.714), exit 0
    assert main(["plan", "--params", "table3", "--pipe", str(f), "--from", "0", "--to", "0.3", "--out", str(out)]) == 2
    one_line_error(capsys, "the planner represents a pipe of one radius", "radius profile of 2 points", str(f))
    assert not out.exists()


def test_stability_speed_with_a_sweep_is_refused_not_ignored(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["stability", "--plant", "model", "--speed", "5", "--sweep-speed", "1:2:2", "--out", str(out)]) == 2
    one_line_error(capsys, "--speed applies only without --sweep-speed", "'5'")
    assert not out.exists()


@pytest.mark.parametrize("flag, value, needle", [("--hold", "1e9", "1e+09 s hold"),
                                                 ("--phi-rate-max", "1e-9", "3.94e+08 s to the goal"),
                                                 ("--phi-acc-max", "1e-12", "to the goal")])
def test_plan_of_a_reference_too_long_to_sample_is_one_line(tmp_path, capsys, flag, value, needle):
    out = tmp_path / "r.csv"        # MemoryError tracebacks before (1.46 TiB for hold 1e9 s)
    assert main(["plan", "--pipe", "vertical", "--from", "0", "--to", "0.05", flag, value, "--out", str(out)]) == 2
    one_line_error(capsys, "plan_pitch: the reference would last", needle, "beyond 2000 s")
    assert not out.exists()


def test_fixed_pitch_reference_too_long_is_refused_by_name(table3):
    from pipesim.planning.planner import fixed_pitch_reference

    with pytest.raises(ConfigError, match=r"fixed_pitch_reference: the reference would last .* beyond 2000 s"):
        fixed_pitch_reference(table3, "vertical", 0.0, 0.05, 0.5, hold=1e9)


@pytest.mark.parametrize("argv", [["--plant", "model", "--gravity"], ["--gravity", "--sweep-speed", "1:2:2"]])
def test_stability_gravity_on_the_rolling_model_is_refused_not_ignored(tmp_path, capsys, argv):
    out = ["--out", str(tmp_path / "s")] if "--sweep-speed" in argv else []
    assert main(["stability"] + argv + out) == 2      # printed 'gravity on' over the gravity-free exponents
    one_line_error(capsys, "--gravity does not apply to the rolling model", "--plant kane")
    assert not (tmp_path / "s").exists()


def test_stability_api_gravity_on_the_rolling_model_is_refused(table3):
    from pipesim.stability.analysis import stability

    with pytest.raises(ConfigError, match=r"stability\(gravity=True\) does not apply to plant 'model'"):
        stability(table3, 10.0, 0.3, plant="model", pipe="vertical", gravity=True)


def test_a_pipe_file_whose_suffix_is_upper_case_is_read(tmp_path, capsys):
    f = tmp_path / "NARROW.TOML"
    f.write_text("[pipe]\nradius = 0.05\n")
    # refused as "must be 'vertical', 'horizontal', ... or a TOML file, got 'NARROW.TOML'" before
    assert main(["run", "--pipe", str(f), "--t-end", "0.05", "--out", str(tmp_path / "r")]) == 2
    one_line_error(capsys, "NARROW.TOML", "radius 0.05 m needs every leg compressed")


def test_sweeps_entry_points_check_their_arguments_by_name():
    from pipesim.sweeps import load_sweep, read_summary, sweep_from_mapping
    from pipesim.sweeps import robustness as rb

    spec = {"name": "x", "base": {"t_end": 0.05}, "axes": [{"key": "t_end", "values": [0.05]}]}
    for call, needles in [
        (lambda: sweep_from_mapping(spec, quick="no"), ["sweep_from_mapping(quick=...)", "'no' (str)"]),  # was true
        (lambda: load_sweep("doa_matlab", quick="yes"), ["load_sweep(quick=...)"]),
        (lambda: load_sweep(None), ["load_sweep(name_or_file=...)", "None (NoneType)"]),     # 'None' as a name
        (lambda: load_sweep("sensitivity_wall_friction", scenario_run=5), ["load_sweep(scenario_run=...)"]),
        (lambda: read_summary(None), ["read_summary(path=...)"]),                            # TypeError before
        (lambda: rb.read_table(None), ["read_table(path=...)"]),
        (lambda: rb.success_stats([1, 2]), ["success_stats(t=...)", "a Table", "(list)"]),    # AttributeError
        (lambda: rb.is_montecarlo(None), ["is_montecarlo(t=...)"]),
        (lambda: rb.rank_sensitivity("x"), ["rank_sensitivity(t=...)"]),
        (lambda: rb.draw_montecarlo(None, "o"), ["draw_montecarlo(t=...)"]),
        (lambda: rb.one_at_a_time({}), ["one_at_a_time(t=...)"]),
    ]:
        with pytest.raises(ConfigError) as exc:
            call()
        for n in needles:
            assert n in str(exc.value), (n, str(exc.value))
    assert sweep_from_mapping(spec, quick=False).members


@pytest.mark.parametrize("argv, needle", [
    (["stability", "--plant", "model"], "three wheels per ring"),                  # ran as three, exit 0
    (["plan", "--pipe", "vertical", "--from", "0", "--to", "0.05"], "plan_pitch: the planner's robot has 3 wheels"),
])
def test_four_wheels_where_the_analysis_has_three_is_refused(tmp_path, capsys, argv, needle):
    out = ["--out", str(tmp_path / "r.csv")] if argv[0] == "plan" else []
    assert main(argv + ["--set", "n_wheels=4"] + out) == 2
    one_line_error(capsys, needle, "n_wheels 4")
    assert not (tmp_path / "r.csv").exists()


def test_sweep_keep_series_on_a_resume_says_which_members_have_none(tmp_path, capsys):
    f, out = _finished_sweep(tmp_path, capsys)
    assert main(["sweep", str(f), "--out", str(out), "--workers", "1", "--resume", "--keep-series"]) == 0
    assert "note: 2 finished member(s) have no run folder" in capsys.readouterr().out   # nothing said before
    assert not (out / "series").exists()


# ---- LQR weights the Riccati solver cannot take ----------------------------------------------------

def test_lqr_weights_without_a_riccati_solution_are_one_line(tmp_path, capsys):
    argv = ["run", "--controller", "lqr", "--controller-option", "Q=1e300,1e300,1e300,1e300", "--t-end", "0.05",
            "--out", str(tmp_path / "r")]
    assert main(argv) == 2          # a LinAlgError traceback, exit 1, before
    one_line_error(capsys, "LQR: no continuous gain for Q = diag(1e+300", "no finite solution")
    assert not (tmp_path / "r").exists()


def test_linearize_lqr_failure_leaves_no_earlier_gain_beside_the_new_linearisation(tmp_path, capsys):
    out = tmp_path / "lin"
    out.mkdir()
    (out / "lqr.npz").write_text("an earlier design\n")
    argv = ["linearize", "--lqr", "--Q", "1e300,1e300,1e300,1e300", "--t-end", "0.05", "--out", str(out), "--force"]
    assert main(argv) == 2
    one_line_error(capsys, "no finite solution")
    names = sorted(p.name for p in out.iterdir())
    assert "linearize.npz" in names and "lqr.npz" not in names, names   # the old lqr.npz had stayed


def test_kane3d_and_floquet_check_their_arguments_by_name(table3, tmp_path):
    from pipesim.stability.kane3d import Kane3D
    from pipesim.stability.mujoco_linear import floquet

    f = _pipe_file(tmp_path, "radius = 0.105\n")
    for call, needles in [
        (lambda: Kane3D("table3"), ["Kane3D(params=...)", "(str)"]),                       # AttributeError
        (lambda: Kane3D(table3, pipe=f), ["Kane3D(pipe=...)", "own radius", "0.105"]),     # ran at R = 0.11 m
        (lambda: Kane3D(table3, gravity="no"), ["Kane3D(gravity=...)"]),
        (lambda: Kane3D(table3, friction_velocity=0), ["Kane3D(friction_velocity=...)"]),
        (lambda: Kane3D(table3).screw(1.0, "0.3"), ["Kane3D.screw(alpha=...)", "(str)"]),  # TypeError
        (lambda: floquet(table3, None), ["floquet(point=...)", "(NoneType)"]),             # AttributeError
    ]:
        with pytest.raises(ConfigError) as exc:
            call()
        for n in needles:
            assert n in str(exc.value), (n, str(exc.value))


@pytest.mark.parametrize("axis, needle", [("set.n_wheels", "values = [3, 4]"), ("set.leg_travel", "values = [0.01, 0.0]")])
def test_sweep_members_mujoco_cannot_take_are_refused_at_load(tmp_path, capsys, axis, needle):
    f = tmp_path / "mj.toml"
    f.write_text(f'name = "mj"\n[base]\nplant = "mujoco"\nt_end = 0.05\n[[axes]]\nkey = "{axis}"\n{needle}\n')
    out = tmp_path / "o"
    # each such member had run and been recorded failed, exit 0
    assert main(["sweep", str(f), "--out", str(out), "--workers", "1"]) == 2
    one_line_error(capsys, "member 1", "mj.toml")
    assert not out.exists()
