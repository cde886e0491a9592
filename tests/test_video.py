"""Videos: offscreen frames that are not blank and change as the robot moves; the MP4's frame count."""

from __future__ import annotations

import numpy as np
import pytest

from pipesim.study.video import STRIP_FRACTION, NoGLBackend, expected_frames, render_scenario

from _offscreen import needs_gl


def test_expected_frames_counts_both_ends():
    assert expected_frames(1.0, 10) == 11
    assert expected_frames(0.95, 10) == 10
    assert expected_frames(4.0, 30) == 121


@needs_gl
def test_frames_are_not_blank_and_change_as_the_robot_moves():
    info = render_scenario("adams_study", None, fps=2, width=160, height=120, t_end=3.0, progress=False)
    assert info.frames == len(info.images) == expected_frames(3.0, 2) == 7
    strip = max(16, 2 * int(STRIP_FRACTION * 120 / 2))
    scene = [im[: 120 - strip].astype(float) for im in info.images]
    assert all(im.shape == (120 - strip, 160, 3) for im in scene)
    assert min(im.std() for im in scene) > 10.0, "a frame is blank"
    # the rotor has turned by phi(3 s) = 2.76 rad: the picture changes
    diffs = [np.abs(im - scene[0]).mean() for im in scene]
    assert diffs[0] == 0.0 and max(diffs[3:]) > 0.2
    # the strip reports the state at each frame's simulated time
    assert not np.array_equal(info.images[0][-strip:], info.images[-1][-strip:])
    assert info.result.ok


@needs_gl
def test_mp4_opens_with_the_expected_frame_count(tmp_path):
    import imageio_ffmpeg

    path = tmp_path / "adams.mp4"
    info = render_scenario("adams_study", path, fps=10, width=160, height=120, t_end=1.0, progress=False)
    assert info.frames == expected_frames(1.0, 10) == 11
    nframes, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert nframes == 11
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta["size"]) == (160, 120) and "h264" in meta["codec"]
    frame = np.frombuffer(next(reader), dtype=np.uint8).reshape(120, 160, 3)
    assert frame.std() > 10.0
    reader.close()


def test_no_gl_backend_is_a_clear_error_and_exit_status_3(tmp_path, monkeypatch, capsys):
    import pipesim.study.video as video
    from pipesim.cli.study import main

    def no_gl(*args, **kwargs):
        raise NoGLBackend("no OpenGL backend for offscreen rendering (test)")

    monkeypatch.setattr(video, "_make_renderer", no_gl)
    rc = main(["video", "--scenario", "adams_study", "--out", str(tmp_path / "v.mp4"), "--t-end", "0.1",
               "--no-progress"])
    assert rc == 3
    err = capsys.readouterr().err
    assert "no OpenGL backend" in err and "Traceback" not in err


@pytest.mark.parametrize("argv, match", [
    (["--out", "v.avi"], "--out must name an .mp4 file"),
    (["--fps", "0"], r"--fps expects a number in \(0, 240\]"),
    (["--width", "161"], "video width must be an even integer"),
    (["--run", "smc_analytic_corrected"], "needs a run on the MuJoCo plant"),
])
def test_bad_video_options_exit_2(tmp_path, capsys, argv, match):
    import re

    from pipesim.cli.study import main

    base = {"--scenario": "adams_study", "--out": str(tmp_path / "v.mp4")}
    args = ["video"]
    for k, v in base.items():
        if k not in argv:
            args += [k, v]
    args += argv + ["--t-end", "0.1", "--no-progress"]
    assert main(args) == 2
    assert re.search(match, capsys.readouterr().err)


def test_the_caption_strip_fits_a_long_label_in_the_frame():
    """The overlay's font shrinks until the widest line fits: a long run label is not cut at the
    frame's right edge (at 640 px the bypass runs' labels were)."""
    from pipesim.study.video import _strip

    label = "SMC along the planned pitch, 5 deposits: SMC[corrected] on mujoco, table3"
    for width in (320, 480, 640):
        img = _strip(width, 96, [label, "t =  2.000 s   z = +0.2809 m   phi =   5.330 rad   alpha =  0.585 rad"])
        lit = np.nonzero(img.max(axis=(0, 2)) > 100)[0]
        assert lit.size and lit[-1] < width - 2, (width, lit[-1])
