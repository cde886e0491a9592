"""Output that survives faults, through the command line: concurrent runs, SIGINT, a full disk,
an uncreatable --out, --force and symbolic links, reproduce --resume, failed videos."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from pipesim.cli.main import main
from pipesim.results import CSV_COLUMNS, load_result

SRC = str(Path(__file__).resolve().parents[1] / "src")
RUN = ["run", "--t-end", "0.3"]


def _env():
    env = dict(os.environ, PYTHONPATH=SRC, MUJOCO_GL="egl")
    env.pop("COLUMNS", None)
    return env


def _pipesim(args, cwd, **kw):
    return subprocess.Popen([sys.executable, "-m", "pipesim", *args], cwd=cwd, env=_env(), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


def _no_temp_left(folder: Path) -> None:
    left = [str(p) for p in folder.rglob("*") if ".tmp-" in p.name or ".old-" in p.name or ".probe-" in p.name]
    assert not left, left


def _complete(run_dir: Path) -> None:
    """A whole run folder: the CSV has the manifest's rows, the .mat loads."""
    import scipy.io

    res = load_result(run_dir)              # refuses a CSV whose rows differ from the manifest's count
    assert res.csv_columns[:12] == CSV_COLUMNS
    mat = scipy.io.loadmat(run_dir / "results.mat")
    np.testing.assert_array_equal(mat["t"].ravel(), res.t)


def test_two_runs_into_the_same_out_one_wins_the_other_says_so(tmp_path):
    out = tmp_path / "same"
    procs = [_pipesim([*RUN, "--out", str(out)], tmp_path) for _ in range(2)]
    done = [(*p.communicate(timeout=300)[::-1], p.returncode)[::-1] for p in procs]
    codes = sorted(rc for rc, _, _ in done)
    loser = next(err for rc, _, err in done if rc != 0)
    assert codes[0] == 0 and codes[1] in (2, 4), done
    # 4: both computed, the second found the folder saved meanwhile; 2: it started after the first saved
    assert ("appeared while this run was computing" in loser) or ("exists and is not empty" in loser), loser
    assert "Traceback" not in loser
    _complete(out)
    _no_temp_left(tmp_path)


def test_two_runs_without_out_in_the_same_second_get_different_folders(tmp_path):
    procs = [_pipesim(RUN, tmp_path) for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    runs = sorted((tmp_path / "runs").iterdir())
    assert len(runs) == 2
    for r in runs:
        _complete(r)


_DRIVER = textwrap.dedent("""
    import sys
    import time
    from pathlib import Path

    import pipesim.simulate as sm

    flag, argv = Path(sys.argv[1]), sys.argv[2:]
    real = sm.simulate

    def simulate(*args, **kwargs):     # tells the test when the loop runs; 1 ms per control instant
        def in_loop(t, plant):
            if t > 0.1 and not flag.exists():
                flag.write_text("in the loop")
            time.sleep(0.001)
        kwargs["observers"] = tuple(kwargs.get("observers", ())) + (in_loop,)
        return real(*args, **kwargs)

    sm.simulate = simulate
    from pipesim.cli.main import main
    sys.exit(main(argv))
""")


def test_sigint_mid_run_saves_the_rows_marked_interrupted_and_exits_130(tmp_path):
    driver = tmp_path / "driver.py"
    driver.write_text(_DRIVER)
    flag, out = tmp_path / "flag", tmp_path / "o"
    # 3 s at 1 kHz, 1 ms of wall time an instant: the signal comes at 0.1 s of 3 s or more
    p = subprocess.Popen([sys.executable, str(driver), str(flag), "run", "--t-end", "3", "--out", str(out),
                          "--no-progress"], cwd=tmp_path, env=_env(), text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=_sigint_default)
    deadline = time.monotonic() + 120
    while not flag.exists():
        if p.poll() is not None or time.monotonic() > deadline:
            p.kill()
            pytest.fail(f"the run ended or hung before its loop: {p.communicate()}")
        time.sleep(0.02)
    os.kill(p.pid, signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    rc = p.returncode
    assert rc == 130, (stdout, stderr)
    assert "Traceback" not in stderr and "interrupted" in stderr
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "interrupted" and man["failure"]["cause"].startswith("interrupted")
    assert 0.1 < man["t_end_reached"] < 3
    _complete(out)
    _no_temp_left(tmp_path)


def _sigint_default():               # runs in the child: a shell's background job inherits SIGINT ignored
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _limit_file_size():              # runs in the child: writes beyond 20 kB fail with EFBIG
    import resource

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))


def test_a_full_disk_during_the_save_leaves_nothing_and_does_not_block_the_rerun(tmp_path):
    out = tmp_path / "o"
    p = subprocess.run([sys.executable, "-m", "pipesim", *RUN, "--out", str(out)], cwd=tmp_path, env=_env(),
                       text=True, capture_output=True, preexec_fn=_limit_file_size, timeout=300)
    assert p.returncode == 4, (p.stdout, p.stderr)
    assert "results not saved" in p.stderr and "Traceback" not in p.stderr
    assert not out.exists()
    _no_temp_left(tmp_path)
    assert main([*RUN, "--out", str(out)]) == 0
    _complete(out)


def test_sigint_during_the_save_leaves_nothing(tmp_path, monkeypatch, capsys):
    import scipy.io

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(scipy.io, "savemat", interrupted)
    out = tmp_path / "o"
    assert main([*RUN, "--out", str(out)]) == 130
    assert "nothing was saved" in capsys.readouterr().err
    assert not out.exists()
    _no_temp_left(tmp_path)


def _no_simulation(monkeypatch):
    import pipesim.simulate as sm

    def refuse(*args, **kwargs):
        raise AssertionError("the run started before its output folder was checked")
    monkeypatch.setattr(sm, "simulate", refuse)


def test_an_uncreatable_out_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    f = tmp_path / "file"
    f.write_text("")
    _no_simulation(monkeypatch)
    assert main([*RUN, "--out", str(f / "o")]) == 2
    assert "cannot be created" in capsys.readouterr().err
    assert main([*RUN, "--out", str(f)]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders; the file case covers it")
def test_an_out_under_a_read_only_folder_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    _no_simulation(monkeypatch)
    try:
        assert main([*RUN, "--out", str(ro / "o")]) == 2
    finally:
        ro.chmod(0o700)
    assert "cannot be created" in capsys.readouterr().err


def test_force_replaces_the_run_folder_without_following_links(tmp_path, capsys):
    out = tmp_path / "o"
    assert main([*RUN, "--out", str(out)]) == 0
    victim = tmp_path / "victim.csv"
    victim.write_text("outside the run folder\n")
    (out / "results.csv").unlink()
    (out / "results.csv").symlink_to(victim)
    (out / "results.mat").rename(out / "old.mat.part")   # a stale file that is not a run's: refused
    assert main([*RUN, "--out", str(out), "--force"]) == 2
    assert "holds files that are not a run's (old.mat.part)" in capsys.readouterr().err
    (out / "old.mat.part").unlink()
    assert main([*RUN, "--out", str(out), "--force"]) == 0
    assert victim.read_text() == "outside the run folder\n"
    assert sorted(os.listdir(out)) == ["manifest.json", "results.csv", "results.mat"]
    assert not (out / "results.csv").is_symlink()
    _complete(out)


_SCENARIO = """
name = "tiny"
[defaults]
params = "table1"
t_end = 0.05
[[runs]]
id = "a"
[[runs]]
id = "b"
controller = "fl"
[[runs]]
id = "c"
inputs_from = "b"
"""


def test_reproduce_resume_keeps_finished_runs_and_runs_the_rest(tmp_path, capsys):
    from pipesim.cli.study import main as study_main

    sc = tmp_path / "tiny.toml"
    sc.write_text(_SCENARIO)
    out = tmp_path / "rep"
    args = ["reproduce", "--scenario", str(sc), "--out", str(out), "--no-progress"]
    assert study_main(args) == 0
    assert study_main(args) == 2                            # a finished folder: --resume or --force
    assert "--resume" in capsys.readouterr().err
    stamps = {r: (out / "tiny" / r / "manifest.json").stat().st_mtime_ns for r in "abc"}
    # "b" was interrupted last time: it and its replay "c" run again; "a" is kept
    man = json.loads((out / "tiny" / "b" / "manifest.json").read_text())
    man["status"], man["failure"] = "interrupted", {"time": 0.01, "cause": "interrupted", "message": ""}
    (out / "tiny" / "b" / "manifest.json").write_text(json.dumps(man))
    assert study_main([*args, "--resume"]) == 0
    now = {r: (out / "tiny" / r / "manifest.json").stat().st_mtime_ns for r in "abc"}
    assert now["a"] == stamps["a"] and now["b"] != stamps["b"] and now["c"] != stamps["c"]
    assert json.loads((out / "tiny" / "b" / "manifest.json").read_text())["status"] == "ok"
    runs = {r["run_id"]: r for r in json.loads((out / "runs.json").read_text())}
    assert "kept from the previous run" in runs["a"]["message"] and runs["b"]["message"] == ""
    # a changed description is not "the same run": it runs again
    sc.write_text(_SCENARIO.replace('id = "a"', 'id = "a"\nt_end = 0.04'))
    assert study_main([*args, "--resume"]) == 0
    assert (out / "tiny" / "a" / "manifest.json").stat().st_mtime_ns != stamps["a"]
    assert load_result(out / "tiny" / "a").t[-1] == pytest.approx(0.04)


def test_reproduce_paths_stay_under_out(tmp_path, capsys):
    from pipesim.cli.study import main as study_main

    sc = tmp_path / "tiny.toml"
    sc.write_text(_SCENARIO)
    out = tmp_path / "rep"
    out.mkdir()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (out / "tiny").symlink_to(elsewhere, target_is_directory=True)
    assert study_main(["reproduce", "--scenario", str(sc), "--out", str(out), "--no-progress", "--force"]) == 2
    assert "resolves outside" in capsys.readouterr().err
    assert list(elsewhere.iterdir()) == []
    bad = tmp_path / "bad.toml"
    bad.write_text(_SCENARIO.replace('name = "tiny"', 'name = "../../x"'))
    assert study_main(["reproduce", "--scenario", str(bad), "--out", str(tmp_path / "r2"), "--no-progress"]) == 2
    assert not (tmp_path.parent / "x").exists()


def test_a_failed_video_leaves_no_file(tmp_path, monkeypatch, capsys):
    import pipesim.study.video as video
    from pipesim.study.video import NoGLBackend

    def no_gl(*args, **kwargs):
        raise NoGLBackend("no OpenGL backend for offscreen rendering (test)")
    monkeypatch.setattr(video, "_make_renderer", no_gl)
    out = tmp_path / "v.mp4"
    assert main(["video", "--scenario", "adams_study", "--out", str(out), "--t-end", "0.1", "--no-progress"]) == 3
    assert list(tmp_path.iterdir()) == []
