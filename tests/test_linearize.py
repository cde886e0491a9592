"""`pipesim linearize`: A, B of the MuJoCo plant about steady screw motion, reduced to the four
states, against the analytic corrected model's linearisation; the LQR designed on each."""

import numpy as np
import pytest

from pipesim.params import load_params
from pipesim.stability.linearize import compare, design_lqr_pair, linearize, model_at


@pytest.fixture(scope="module")
def lin():
    """Table 3, vertical pipe, gravity on, at the LQR's operating point (1 rad/s, alpha 0.2)."""
    return linearize(load_params("table3"), 1.0, 0.2)


def test_reduced_mujoco_linearisation_agrees_with_the_corrected_model(lin):
    """MuJoCo and the corrected model agree to about 1 % in trajectories; their linearisations at
    the same (x_op, u_op) must agree at that level: every entry of the dynamic rows of A_r within
    1 % of the row's largest, every entry of B_r within 1 % of the input's own effect, the
    eigenvalues within 1 % (measured: 0.41 %, 0.41 %, 0.11 %)."""
    c = compare(lin, model_at(load_params("table3"), lin))
    assert c["A_r_max"] < 0.01, c["A_r"]
    assert c["B_r_max"] < 0.01, c["B_r"]
    assert c["eig_max"] < 0.01, (c["eig_mujoco"], c["eig_model"])
    # the open-loop steering pair is unstable on both (+8.24 +- 17.3j 1/s)
    assert c["eig_mujoco"][0].real > 8.0 and c["eig_model"][0].real > 8.0


def test_reduction_is_consistent_and_full_size(lin):
    n = lin.A.shape[0]
    assert n == 46 and lin.B.shape == (46, 2) and len(lin.labels) == 46
    assert np.allclose(lin.C @ lin.L, np.eye(4), atol=1e-12)
    # kinematic rows: phi' = phi_dot, alpha' = alpha_dot
    assert np.allclose(lin.A_r[0], [0, 1, 0, 0], atol=1e-9) and np.allclose(lin.A_r[2], [0, 0, 0, 1], atol=1e-9)
    assert lin.gap > 4 and lin.cut > np.abs(lin.reduced_eigenvalues()).max()


def test_instantaneous_reduction_misses_the_rolling_coriolis_term(lin):
    """C A L sees no d phi''/d alpha' (MuJoCo's rolling is a velocity-level friction constraint,
    without its J' v term); the projection onto the slow subspace recovers it (-3.29 1/s)."""
    an = model_at(load_params("table3"), lin)
    ref = an.A_r[1, 3]
    assert ref < -3.0
    assert abs(lin.A_instant[1, 3]) < 0.05 * abs(ref)
    assert abs(lin.A_r[1, 3] - ref) < 0.01 * abs(ref)


def test_left_out_modes_are_the_whirl_the_neutral_and_the_fast_ones(lin):
    kinds = {}
    for lam, kind in lin.left_out():
        key = kind if abs(lam) < lin.cut else "fast"
        kinds.setdefault(key, []).append(lam)
    assert "4-state" not in kinds
    whirl = kinds["offset/tilt"]
    assert max(z.real for z in whirl) > 0.1       # the growing whirl of docs/stability.md
    assert len(kinds["fast"]) == 30
    assert len(lin.left_out()) == 46 - 4


def test_finite_difference_step_does_not_matter():
    """Steps 1e-5 and 1e-4 of the coordinate scales: the reduced matrices agree to 1e-4 of their
    rows' scales (measured 2.3e-5)."""
    p = load_params("table3")
    a, b = linearize(p, 1.0, 0.2, eps=1e-4), linearize(p, 1.0, 0.2, eps=1e-5)
    assert (np.abs(a.A_r - b.A_r).max(axis=1) / np.abs(a.A_r).max(axis=1)).max() < 1e-4
    assert (np.abs(a.B_r - b.B_r).max(axis=0) / np.abs(a.B_r).max(axis=0)).max() < 1e-4


def test_lqr_gains_on_both_linearisations(lin):
    """Same weights, A_r and B_r within 0.41 %: the Riccati gains must differ by less than that
    (a gain is a smooth function of A, B of sensitivity about one here; measured 0.05 %)."""
    pair = design_lqr_pair(load_params("table3"), lin)
    assert pair.difference.max() < 0.0041, pair.difference
    assert np.all(pair.poles_mujoco.real < 0) and np.all(pair.poles_cross.real < 0)


def test_closed_loop_on_mujoco_with_both_designs(lin):
    """Both gains on MuJoCo, ADAMS study conditions over 1 s: both track, and the RMS errors of
    the two designs agree to 1 % (phi) and 3 % (alpha): the level at which MuJoCo and the
    corrected model agree; measured over 1 s: -0.003 % and -1.2 % (MuJoCo design against the
    analytic one; 4 s: +0.005 %, -1.2 %)."""
    from pipesim.study.linear_lqr import closed_loop

    pair = design_lqr_pair(load_params("table3"), lin)
    runs = closed_loop({"mujoco": pair.K_mujoco, "model": pair.K_model}, t_end=1.0)
    a, b = runs["mujoco"]["summary"], runs["model"]["summary"]
    assert runs["mujoco"]["ok"] and runs["model"]["ok"]
    assert a["phi_err_rms"] < 1e-2 and a["alpha_err_rms"] < 1e-3
    assert abs(a["phi_err_rms"] / b["phi_err_rms"] - 1) < 0.01
    assert abs(a["alpha_err_rms"] / b["alpha_err_rms"] - 1) < 0.03


def test_cli_linearize_prints_and_writes(tmp_path, capsys):
    from pipesim.cli.main import main
    from pipesim.stability.linearize import load

    out = tmp_path / "lin"
    assert main(["linearize", "--params", "table3", "--pipe", "vertical", "--speed", "1", "--alpha", "0.2",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "full system: 46 tangent states" in text and "reduced A_r" in text and "agreement: A_r rows within" in text
    assert "whirl (stator offset/tilt)" in text
    z = load(out / "linearize.npz")
    assert z["A"].shape == (46, 46) and z["A_r"].shape == (4, 4) and z["B_r"].shape == (4, 2)
    assert (out / "A_r.csv").read_text().splitlines()[0] == "row,phi,phi_dot,alpha,alpha_dot"
    import json

    meta = json.loads((out / "linearize.json").read_text())
    assert meta["state_labels"] == ["phi", "phi_dot", "alpha", "alpha_dot"] and len(meta["full_labels"]) == 46
    assert main(["linearize", "--plant", "model", "--speed", "2", "--alpha", "0.3"]) == 0
    text = capsys.readouterr().out
    assert "plant model" in text and "full system" not in text


def test_mujoco_designed_gain_runs_as_a_controller(tmp_path):
    """lqr.npz (written by `pipesim linearize --lqr --out`) used through the controller registry."""
    from pipesim.controllers import make_controller
    from pipesim.dynamics.corrected import CorrectedModel
    from pipesim.errors import ConfigError

    K = np.arange(8.0).reshape(2, 4)
    np.savez(tmp_path / "lqr.npz", K=K)
    c = make_controller("lqr", model=CorrectedModel(load_params("table3")), gains_from=str(tmp_path / "lqr.npz"))
    assert np.array_equal(c.K, K) and c.describe()["gains"].startswith("file ")
    np.savez(tmp_path / "bad.npz", G=K)
    with pytest.raises(ConfigError, match="has no array K"):
        make_controller("lqr", model=CorrectedModel(load_params("table3")), gains_from=str(tmp_path / "bad.npz"))
    with pytest.raises(ConfigError, match="gains_from must be the path of an .npz"):
        make_controller("lqr", model=CorrectedModel(load_params("table3")), gains_from="gains.csv")


@pytest.mark.parametrize("argv, fragment", [
    (["--speed", "-1"], "--speed expects a finite number > 0"),
    (["--alpha", "2"], "--alpha expects a steering angle in (-pi/2, pi/2) rad"),
    (["--alpha", "x"], "--alpha expects a number"),
    (["--plant", "drake"], "--plant expects one of mujoco, model"),
    (["--Q", "1,2,3,4"], "--Q applies only with --lqr"),
    (["--lqr", "--Q", "1,2"], "--Q expects 4 comma-separated"),
    (["--lqr", "--R", "1,-2"], "--R expects 2 comma-separated numbers > 0"),
    (["--lqr", "--plant", "model"], "--lqr designs on the MuJoCo linearisation"),
    (["--lqr", "--t-end", "0"], "--t-end expects a finite number > 0"),
    (["--pipe", "sideways"], "--pipe"),
])
def test_cli_linearize_bad_input_is_one_line_exit_2(argv, fragment, capsys):
    from pipesim.cli.main import main

    assert main(["linearize", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1, err


def test_cli_linearize_refuses_a_file_as_out(tmp_path, capsys):
    from pipesim.cli.main import main

    f = tmp_path / "f.txt"
    f.write_text("x")
    assert main(["linearize", "--plant", "model", "--out", str(f)]) == 2
    assert "--out expects a folder" in capsys.readouterr().err


def test_reduced_model_predicts_mujocos_step_responses(lin):
    """Input steps of 1e-3 N m (T_m) and 1e-6 N m (T_s) from the operating state, 50 ms of the
    nonlinear plant (linear range: 3e-7 N m gives the same relative errors) against the reduced
    model: each state within 3 % of its peak (measured at most 2.1 %, phi under T_s; semi-implicit
    Euler alone puts the positions 1 / n = 1 % off a constant acceleration's after n = 100
    steps). The instantaneous reduction C A L, C B misses phi's response to T_s (13 %)."""
    import dataclasses

    from pipesim.stability.linearize import step_response

    p = load_params("table3")
    inst = dataclasses.replace(lin, A_r=lin.A_instant, B_r=lin.B_instant)
    for du in ([1e-3, 0.0], [0.0, 1e-6]):
        r = step_response(p, lin, du, 0.05)
        peak = np.abs(r["mujoco"]).max(axis=0)
        err = np.abs(r["linear"] - r["mujoco"]).max(axis=0) / peak
        assert err.max() < 0.03, (du, err)
    ri = step_response(p, inst, [0.0, 1e-6], 0.05)
    assert np.abs(ri["linear"][:, 0] - ri["mujoco"][:, 0]).max() / np.abs(ri["mujoco"][:, 0]).max() > 0.1


def test_at_high_speed_mujocos_linearisation_departs_from_the_model_and_its_steps_confirm_it():
    """Table 3, 20 rad/s, alpha 0.8 (outside the corner where MuJoCo and the corrected model were
    checked to 1 %): MuJoCo's d phi''/d alpha is -18 1/s^2 against the model's -189, and MuJoCo's
    own step responses over 60 ms follow its reduced linearisation to 3 % of each state's peak
    (measured at most 2.2 %) and the analytic one's only to more than 5 % (measured 10-14 %)."""
    import dataclasses

    from pipesim.stability.linearize import step_response

    p = load_params("table3")
    lin = linearize(p, 20.0, 0.8)
    an = model_at(p, lin)
    assert abs(lin.A_r[1, 2] - an.A_r[1, 2]) > 0.5 * abs(an.A_r[1, 2])
    anl = dataclasses.replace(lin, A_r=an.A_r, B_r=an.B_r)
    worst_model = 0.0
    for du in ([1e-3, 0.0], [0.0, 1e-6]):
        r, ra = step_response(p, lin, du, 0.06), step_response(p, anl, du, 0.06)
        peak = np.abs(r["mujoco"]).max(axis=0)
        assert (np.abs(r["linear"] - r["mujoco"]).max(axis=0) / peak).max() < 0.03, du
        worst_model = max(worst_model, (np.abs(ra["linear"] - ra["mujoco"]).max(axis=0) / peak).max())
    assert worst_model > 0.05
