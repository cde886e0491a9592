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
    (["--params", "table9"], r"params must be one of table1, table3 or a TOML file, got 'table9'"),
    (["--set", "normal_force"], r"--set expects KEY=VALUE, got 'normal_force'"),
    (["--set", "normal_force=abc"], r"--set normal_force=... expects a number, got 'abc'"),
    (["--set", "rotor_mass=0"], r"parameter rotor_mass must be > 0, got 0.0"),
    (["--controller", "pid"], r"--controller must be one of smc, fl, lqr, none, got 'pid'"),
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
