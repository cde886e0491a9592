"""Video failures: an unusable MUJOCO_GL, an unknown camera and a failure midway are one line with
the right exit status, and leave no MP4 behind."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from pipesim.cli.main import main
from pipesim.errors import ConfigError
from pipesim.study import video

ROOT = Path(__file__).resolve().parents[1]
QUICK = ["--scenario", "adams_study", "--quick", "--t-end", "0.05", "--no-progress"]

from _offscreen import needs_gl


def _pipesim(env_gl: str, *args: str) -> subprocess.CompletedProcess:
    # a fresh process: mujoco reads MUJOCO_GL once, when it is first imported
    env = {**os.environ, "MUJOCO_GL": env_gl, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "pipesim", *args], capture_output=True, text=True, env=env,
                          timeout=120)


def test_bogus_mujoco_gl_video_exits_3_in_one_line(tmp_path):
    out = tmp_path / "v.mp4"
    proc = _pipesim("bogus", "video", *QUICK, "--out", str(out))
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "MUJOCO_GL='bogus' is not one of egl, osmesa, glfw" in proc.stderr
    assert not out.exists()


def test_bogus_mujoco_gl_run_exits_2_in_one_line(tmp_path):
    proc = _pipesim("bogus", "run", "--plant", "mujoco", "--t-end", "0.05", "--out", str(tmp_path / "r"))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "MUJOCO_GL" in proc.stderr and "unset MUJOCO_GL" in proc.stderr
    assert not (tmp_path / "r").exists()


def test_unknown_camera_names_the_cameras_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "v.mp4"
    assert main(["video", *QUICK, "--camera", "top", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "camera must be one of cutaway, overview, stator_tracking, got 'top'" in err
    assert not out.exists()


def test_unknown_camera_from_python_is_a_config_error():
    from pipesim.study.scenarios import load_scenario

    sc = load_scenario("adams_study", quick=True)
    with pytest.raises(ConfigError, match="camera must be one of cutaway"):
        video.render_run(sc.run(sc.video_run), None, camera="top", t_end=0.05, progress=False)


@needs_gl
def test_failure_midway_removes_the_partial_mp4(tmp_path, monkeypatch):
    from pipesim.study.scenarios import load_scenario

    frame = video._Filmer._frame
    calls = {"n": 0}

    def failing_frame(self):
        calls["n"] += 1
        if calls["n"] > 3:                 # three frames reach the encoder, then the renderer dies
            raise RuntimeError("GPU lost")
        frame(self)

    monkeypatch.setattr(video._Filmer, "_frame", failing_frame)
    sc = load_scenario("adams_study", quick=True)
    out = tmp_path / "v.mp4"
    with pytest.raises(RuntimeError, match="GPU lost"):
        video.render_run(sc.run(sc.video_run), out, fps=30, width=64, height=64, t_end=0.5, progress=False)
    assert calls["n"] == 4 and not out.exists()
    assert list(tmp_path.iterdir()) == []      # the temporary MP4 beside it is gone too
