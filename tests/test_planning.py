"""The pitch planner: geometry, the independent clearance check, refusals and the `pipesim plan` command."""

from __future__ import annotations

import math
from importlib import resources

import numpy as np
import pytest

from pipesim import load_params
from pipesim.cli.main import main
from pipesim.pipe import Deposit, Pipe
from pipesim.planning import PlanInfeasible, check_reference, deposit_distance, plan_pitch, wheel_reach
from pipesim.planning.geometry import EXACT_WITHIN
from pipesim.planning.planner import fixed_pitch_reference
from pipesim.references import make_reference

PIPES = resources.files("pipesim") / "data" / "pipes"
BYPASS = str(PIPES / "obstacle_bypass.toml")
STATOR = str(PIPES / "obstacle_bypass_stator.toml")
P3 = load_params("table3")
BOUNDS = dict(alpha_min=0.2, alpha_max=0.9)


@pytest.fixture(scope="module")
def planned():
    return plan_pitch(P3, Pipe.parse(BYPASS), 0.0, 0.4, **BOUNDS)


@pytest.mark.parametrize("shape", ["box", "cap", "ellipsoid"])
@pytest.mark.parametrize("length,width", [(0.015, 0.25), (0.05, 0.1)])
def test_footprint_distance_matches_brute_force(shape, length, width):
    """The signed distance to a footprint equals the minimum over 40 000 boundary points (their
    spacing, < 20 um here, bounds the brute force's own error: < 1e-5 m) within EXACT_WITHIN of
    it, and is a lower bound beyond."""
    R = 0.11
    dep = Deposit(z=0.2, angle=1.0, height=0.003, length=length, width=width, shape=shape)
    rng = np.random.default_rng(3)
    z = 0.2 + rng.uniform(-0.05, 0.05, 200)
    th = 1.0 + rng.uniform(-0.5, 0.5, 200)
    a, b = length / 2, R * width / 2
    s = np.linspace(0, 2 * np.pi, 40000, endpoint=False)
    if shape == "box":
        per = np.linspace(-1, 1, 10000)
        bu = np.concatenate([per * a, per * a, np.full_like(per, a), np.full_like(per, -a)])
        bv = np.concatenate([np.full_like(per, b), np.full_like(per, -b), per * b, per * b])
        inside = (np.abs(z - 0.2) < a) & (np.abs(R * (th - 1.0)) < b)
    else:
        bu, bv = a * np.cos(s), b * np.sin(s)
        inside = ((z - 0.2) / a) ** 2 + (R * (th - 1.0) / b) ** 2 < 1
    brute = np.min(np.hypot((z - 0.2)[:, None] - bu[None, :], (R * (th - 1.0))[:, None] - bv[None, :]), axis=1)
    brute = np.where(inside, -brute, brute)
    got = deposit_distance(dep, z, th, R)
    near = got < EXACT_WITHIN
    assert near.sum() > 100
    assert np.max(np.abs(got[near] - brute[near])) < 1e-5
    assert np.all(got[~near] <= brute[~near] + 1e-12)


def test_wheel_reach_is_the_rim_at_the_deposit_height():
    # a sphere of radius 10 mm touches a 3 mm step at sqrt(2 r h - h^2) = sqrt(51) mm from its contact point
    assert wheel_reach(0.01, 0.003) == pytest.approx(math.sqrt(51e-6), rel=1e-12)
    assert wheel_reach(0.01, 0.02) == 0.01


def test_plan_keeps_the_clearance_by_the_independent_check(planned):
    ck = planned.plan["check"]
    assert ck["rotor_clearance"] >= planned.plan["clearance"]
    assert ck["stator_clearance"] >= planned.plan["clearance"]
    # Eq. 1 integrated along the reference ends at the goal: 2.5e-4 s trapezoid steps of a C2
    # spline: the error is far below the 0.1 mm stated here
    assert abs(ck["z_end"] - 0.4) < 1e-4
    pk = ck["peaks"]
    for key, bound in (("alpha_rate", "alpha_rate_max"), ("alpha_acc", "alpha_acc_max"), ("phi_rate", "phi_rate_max"),
                       ("phi_acc", "phi_acc_max")):
        assert pk[key] <= planned.plan[bound]
    assert pk["alpha"] <= 0.9


def test_the_fixed_pitch_robot_touches_the_deposits():
    """The shipped deposits lie on the fixed pitch's rotor helices: alpha = 0.5 overlaps them."""
    ref = fixed_pitch_reference(P3, Pipe.parse(BYPASS), 0.0, 0.4, 0.5)
    touched = ref.check.clearance.touched()
    assert {d for w, d, c in touched if w.startswith("rotor")} == {0, 1, 2, 3, 4}
    # on a constant pitch Eq. 1 is z = R tan(alpha) (phi - phi_0): the check's integration agrees to 1e-7 m
    chk = ref.check
    assert np.max(np.abs(chk.z - P3.pipe_radius * math.tan(0.5) * chk.phi)) < 1e-7


def test_written_csv_is_the_same_reference(planned, tmp_path):
    path = planned.write_csv(tmp_path / "ref.csv")
    back = make_reference(str(path))
    t = np.linspace(0, planned.t1, 997)
    np.testing.assert_array_equal(back.sample(t), planned.sample(t))
    again = check_reference(back, P3, BYPASS, z_start=0.0)
    assert again.clearance.rotor_minimum() == pytest.approx(planned.plan["check"]["rotor_clearance"], abs=1e-12)


def test_deposit_on_a_stator_line_is_refused_by_name():
    with pytest.raises(PlanInfeasible) as exc:
        plan_pitch(P3, Pipe.parse(STATOR), 0.0, 0.4, **BOUNDS)
    assert exc.value.blocking == [5] and exc.value.reason == "stator_line"
    assert "deposit 5 (z 0.3 m" in str(exc.value) and "stator wheel 1" in str(exc.value)
    # with stator="climb" the rotor is planned and the deposit is listed to be climbed
    ref = plan_pitch(P3, Pipe.parse(STATOR), 0.0, 0.4, stator="climb", **BOUNDS)
    assert [c["deposit"] for c in ref.plan["climbs"]] == [5]
    assert ref.plan["check"]["rotor_clearance"] >= ref.plan["clearance"]


def test_a_narrow_pitch_range_cannot_dodge_a_deposit_on_its_helix():
    """alpha within 0.03 rad of the fixed pitch that deposit 0 sits on: no corridor past it."""
    with pytest.raises(PlanInfeasible) as exc:
        plan_pitch(P3, Pipe.parse(BYPASS), 0.0, 0.4, alpha_min=0.47, alpha_max=0.53)
    assert exc.value.reason == "corridor" and exc.value.blocking == [0]
    assert "deposit 0 (z 0.2 m" in str(exc.value) and "closes the corridor" in str(exc.value)


def test_cli_plan_writes_a_reference_that_pipesim_run_takes(tmp_path, capsys):
    out = tmp_path / "ref.csv"
    assert main(["plan", "--params", "table3", "--pipe", BYPASS, "--from", "0", "--to", "0.2", "--out", str(out),
                 "--alpha-min", "0.2", "--alpha-max", "0.9"]) == 0
    text = capsys.readouterr().out
    assert "independent check" in text and out.exists()
    ref = make_reference(str(out))
    assert main(["run", "--params", "table3", "--pipe", "vertical", "--reference", str(out), "--t-end", "0.2",
                 "--out", str(tmp_path / "run")]) == 0


@pytest.mark.parametrize("argv,needle", [
    (["--pipe", "nofile.toml"], "nofile.toml"),
    (["--alpha-max", "abc"], "--alpha-max expects a number"),
    (["--from", "0.1", "--to", "0.1"], "z_goal must differ"),
    (["--clearance", "-1"], "clearance"),
])
def test_cli_plan_bad_input_is_one_line(tmp_path, capsys, argv, needle):
    base = {"--pipe": BYPASS, "--from": "0", "--to": "0.2", "--out": str(tmp_path / "r.csv")}
    for k, v in zip(argv[::2], argv[1::2]):
        base[k] = v
    args = ["plan"] + [x for kv in base.items() for x in kv]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err


def test_cli_plan_bad_pipe_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[pipe]\ninclination = 'vertical'\n[[pipe.deposits]]\nz = 0.2\nangle = 1\nheight = -3\n"
                   "length = 0.01\nwidth = 0.2\n")
    assert main(["plan", "--pipe", str(bad), "--from", "0", "--to", "0.2", "--out", str(tmp_path / "r.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "height" in err and "deposits[0]" in err


def test_cli_plan_infeasible_exits_1_naming_the_deposit(tmp_path, capsys):
    assert main(["plan", "--pipe", STATOR, "--from", "0", "--to", "0.4", "--out", str(tmp_path / "r.csv")]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "deposit 5" in err and not (tmp_path / "r.csv").exists()
