"""pipesim video RUN_DIR: a saved MuJoCo run filmed from its folder (inputs replayed on the rebuilt plant)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("imageio_ffmpeg")

from pipesim.cli.main import main  # noqa: E402
from pipesim.study.video import render_saved  # noqa: E402


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    out = tmp_path_factory.mktemp("saved") / "smc"
    assert main(["run", "--params", "table3", "--plant", "mujoco", "--reference", "eq61", "--t-end", "0.2",
                 "--out", str(out)]) == 0
    return out


def test_frames_of_a_saved_run_change_and_the_replay_retraces_it(saved):
    info, how = render_saved(saved, None, fps=60, width=160, height=128, progress=False)
    assert info.frames == 13                               # 0.2 s at 60 fps, both ends
    assert "largest difference from the recorded states 0;" in how or how.endswith("states 0")
    assert "replayed the 201 recorded inputs" in how
    first, last = (np.asarray(im, dtype=float) for im in (info.images[0], info.images[-1]))
    assert first.shape == (128, 160, 3)
    assert np.abs(first - last).mean() > 0.5               # the robot moved, the overlay changed


def test_a_run_that_failed_at_2_ms_gives_its_frames_and_says_so(tmp_path, capsys):
    out = tmp_path / "paper"
    # the paper-model SMC loses the wall on MuJoCo in its second control interval
    assert main(["run", "--params", "table3", "--plant", "mujoco", "--controller-model", "paper", "--reference",
                 "eq61", "--t-end", "0.1", "--out", str(out)]) == 1
    capsys.readouterr()
    status = main(["video", str(out), "--width", "160", "--height", "128", "--no-progress"])
    stdout = capsys.readouterr().out
    assert status == 0 and (out / "video.mp4").stat().st_size > 0
    mask = __import__("os").umask(0o022)
    __import__("os").umask(mask)
    assert (out / "video.mp4").stat().st_mode & 0o777 == 0o666 & ~mask     # as any output, not owner-only
    assert "the run itself failed at t = 0.002 s" in stdout and "every control interval is a frame" in stdout


def test_an_analytic_run_is_refused_in_one_line(tmp_path, capsys):
    out = tmp_path / "an"
    assert main(["run", "--t-end", "0.01", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["video", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs a run on the MuJoCo plant" in err


def test_a_bypass_step_part_is_filmed_in_its_pipe_with_deposits(tmp_path):
    """A validation step's part (obstacle bypass, past wall deposits) records the plant it ran on
    (``plant_run``): its folder is filmed like a run's, the replay retracing it exactly."""
    from pipesim.study.bypass import obstacle_bypass
    from pipesim.study.scenarios import load_scenario

    parts = obstacle_bypass(load_scenario("obstacle_bypass", quick=True).run("setting"), 0.05)
    res = parts["planned_fl"]
    assert len(res.manifest["plant_run"]["pipe"]["deposits"]) == 5
    assert res.manifest["plant_run"]["controller"] == "fl"
    res.save(tmp_path / "planned_fl")
    info, how = render_saved(tmp_path / "planned_fl", None, fps=60, width=160, height=128, progress=False)
    assert info.frames >= 4 and "largest difference from the recorded states 0" in how, how


def test_a_scenario_whose_video_run_is_a_step_result_films_that_result():
    """obstacle_bypass films the planned pitch past the deposits (outputs.video_run =
    'bypass_planned_smc'), with the step's own result: its reference and errors."""
    from pipesim.study.video import render_scenario

    info = render_scenario("obstacle_bypass", None, quick=True, t_end=0.05, fps=60, width=160, height=128,
                           progress=False)
    assert info.frames >= 4
    assert info.result.manifest["part"] == "planned_smc"
    assert len(info.result.manifest["plant_run"]["pipe"]["deposits"]) == 5
    assert np.isfinite(info.result.summary()["phi_err_rms"])


def test_an_unknown_video_run_lists_the_runs_and_the_step_results():
    from pipesim.errors import ConfigError
    from pipesim.study.video import render_scenario

    with pytest.raises(ConfigError, match=r"no run 'nope'; runs: setting; validation results: bypass_fixed_smc"):
        render_scenario("obstacle_bypass", None, run="nope", quick=True, progress=False)


def test_reproduce_films_a_step_result_from_its_saved_folder(tmp_path):
    from pipesim.study.reproduce import reproduce

    out = reproduce(tmp_path / "r", quick=True, videos=True, progress=False, scenarios=["obstacle_bypass"],
                    video_options={"fps": 30, "width": 160, "height": 128})
    path = tmp_path / "r" / "videos" / "obstacle_bypass.mp4"
    assert out["videos"]["obstacle_bypass"] == str(path) and path.stat().st_size > 1000
    rec = next(r for r in out["records"] if r.run_id.startswith("video:"))
    assert rec.status == "ok" and rec.run_id == "video:bypass_planned_smc", rec.__dict__
