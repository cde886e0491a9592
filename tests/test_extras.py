"""Optional packages: the core runs without them, the code that needs one names its extra.

A missing package is simulated with ``sys.modules[name] = None`` (import then fails with
ModuleNotFoundError, as on a machine without it).
"""

from __future__ import annotations

import importlib
import subprocess
import sys
import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pytest

from pipesim.errors import MissingDependency
from pipesim.extras import EXTRAS, installed, require
from pipesim.multibody.mjcf import build_model
from pipesim.params import load_params

ROOT = Path(__file__).resolve().parents[1]
OPTIONAL = sorted(EXTRAS)          # import names: sympy, trimesh, imageio_ffmpeg


def test_pyproject_extras_match_the_table_and_test_installs_all():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = {d.split(">")[0].split("=")[0].strip() for d in meta["dependencies"]}
    extras = {k: {d.split(">")[0].strip() for d in v} for k, v in meta["optional-dependencies"].items()}
    assert "mujoco" in core
    for module, (dist, extra) in EXTRAS.items():
        assert dist not in core, f"{dist} is listed as an extra in pipesim.extras but is a core dependency"
        assert dist in extras[extra], f"{dist} missing from the {extra!r} extra"
        assert dist in extras["test"], f"the test extra must install {dist} so CI runs every test"


def test_require_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "sympy", None)
    assert not installed("sympy")
    with pytest.raises(MissingDependency, match=r"needs the optional package sympy: pip install 'pipesim\[derivation\]'"):
        require("sympy", "the symbolic derivation")


def test_derivation_without_sympy_says_which_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "sympy", None)
    monkeypatch.delitem(sys.modules, "pipesim.dynamics.derivation", raising=False)
    with pytest.raises(MissingDependency) as err:
        importlib.import_module("pipesim.dynamics.derivation")
    assert str(err.value).count("\n") == 0 and "pipesim[derivation]" in str(err.value)


def test_model_without_trimesh_has_no_shell_and_the_same_physics(monkeypatch):
    p = load_params("table1")
    with_shell = build_model(p, pipe="vertical")
    monkeypatch.setitem(sys.modules, "trimesh", None)
    bare = build_model(p, pipe="vertical")
    names = lambda m: {m.geom(i).name for i in range(m.ngeom)}  # noqa: E731
    assert "pipe_visual" in names(with_shell) and "pipe_visual" not in names(bare)
    assert names(with_shell) - names(bare) == {"pipe_visual"}
    with pytest.raises(MissingDependency, match=r"pipesim\[video\]"):
        build_model(p, pipe="vertical", visual_pipe=True)
    # 0.2 s from the home keyframe under a constant rotor torque: the shell (no contact, no mass)
    # takes part in no computation of the dynamics, so the two trajectories agree exactly.
    states = []
    for m in (with_shell, bare):
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
        d.ctrl[:] = 0.5 * np.ones(m.nu)
        mujoco.mj_step(m, d, int(0.2 / m.opt.timestep))
        states.append(np.concatenate([d.qpos, d.qvel]))
    np.testing.assert_array_equal(states[0], states[1])


@pytest.mark.parametrize("blocked", ["trimesh", "imageio_ffmpeg"])
def test_video_without_its_extra_is_one_line_exit_2(tmp_path, capsys, monkeypatch, blocked):
    from pipesim.cli.main import main

    monkeypatch.setitem(sys.modules, blocked, None)
    status = main(["video", "--scenario", "adams_study", "--quick", "--t-end", "0.05", "--no-progress",
                   "--out", str(tmp_path / "v.mp4")])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "pip install 'pipesim[video]'" in err, err
    assert not (tmp_path / "v.mp4").exists()


def test_reproduce_videos_without_the_extra_refuses_before_running(tmp_path, monkeypatch):
    from pipesim.study.reproduce import reproduce

    monkeypatch.setitem(sys.modules, "trimesh", None)
    with pytest.raises(MissingDependency, match=r"pipesim\[video\]"):
        reproduce(tmp_path / "r", quick=True, videos=True, progress=False)
    assert not (tmp_path / "r").exists()          # refused before any run or folder


def test_core_runs_without_any_optional_package(tmp_path):
    """A MuJoCo run and an analytic run through the CLI, in a process where every optional package
    is missing (blocked before pipesim is imported)."""
    code = (
        "import sys\n"
        f"for name in {OPTIONAL!r}: sys.modules[name] = None\n"
        "from pipesim.cli.main import main\n"
        f"a = main(['run', '--plant', 'analytic', '--t-end', '0.05', '--out', {str(tmp_path / 'a')!r}])\n"
        f"m = main(['run', '--plant', 'mujoco', '--t-end', '0.05', '--out', {str(tmp_path / 'm')!r}])\n"
        f"loaded = [n for n in {OPTIONAL!r} if sys.modules.get(n) is not None]\n"
        "print(a, m, loaded)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={**__import__("os").environ, "PYTHONPATH": str(ROOT / "src")})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "0 0 []", proc.stdout + proc.stderr
