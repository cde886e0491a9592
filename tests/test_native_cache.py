"""The native library cache: only verified libraries from a private per-user folder are loaded.

Each test builds a tiny probe library (one function returning 42) through the cache, so a test
tells our build from a planted one by calling it. The planted library's constructor writes a
marker file the moment it is loaded: the marker must never appear.
"""

import ctypes
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from pipesim.multibody import native_cache
from pipesim.multibody.native_cache import NativeBuild, cache_folder, load_library

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler")

PROBE = "int pipesim_probe(void) { return 42; }\n"
PLANTED = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void) {
  FILE* f = fopen("%s", "w");
  if (f) { fputs("constructor ran", f); fclose(f); }
}
int pipesim_probe(void) { return -1; }
"""


def _probe_build() -> NativeBuild:
    return NativeBuild(name="probe", source=PROBE, compiler=CC, flags=("-O2", "-shared", "-fPIC"))


def _compile_planted(path: Path, marker: Path) -> None:
    src = path.with_suffix(".planted.c")
    src.write_text(PLANTED % marker)
    subprocess.run([CC, "-shared", "-fPIC", "-o", str(path), str(src)], check=True)
    src.unlink()


def _entry(folder: Path) -> tuple[Path, Path]:
    stem = _probe_build().stem()
    return folder / f"{stem}.so", folder / f"{stem}.sha256"


def _private(tmp_path: Path) -> Path:
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o700)
    return folder


def test_first_build_creates_private_folder_and_records_hash(tmp_path, capsys):
    folder = tmp_path / "deep" / "cache"
    lib = load_library(_probe_build(), folder)
    assert lib.pipesim_probe() == 42
    assert (folder.stat().st_mode & 0o777) == 0o700
    so, record = _entry(folder)
    assert record.read_text().strip() == hashlib.sha256(so.read_bytes()).hexdigest()
    assert capsys.readouterr().err == ""           # a first build is silent
    assert not [p for p in folder.iterdir() if p.name.startswith(".build-")]   # work folder removed


def test_planted_library_is_not_loaded_and_is_replaced(tmp_path, capsys):
    folder, marker = _private(tmp_path), tmp_path / "constructor-ran"
    so, record = _entry(folder)
    _compile_planted(so, marker)
    planted_copy = tmp_path / "planted-copy.so"
    shutil.copy(so, planted_copy)
    record.write_text("0" * 64 + "\n")             # a record that does not match the planted bytes

    lib = load_library(_probe_build(), folder)
    assert lib.pipesim_probe() == 42               # our build, not the planted one
    assert not marker.exists(), "the planted library's constructor ran"
    assert record.read_text().strip() == hashlib.sha256(so.read_bytes()).hexdigest()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not match its recorded hash" in err and "rebuilding" in err

    ctypes.CDLL(str(planted_copy))                 # control: loading it does run the constructor
    assert marker.exists()


def test_planted_library_without_record_is_not_loaded(tmp_path):
    folder, marker = _private(tmp_path), tmp_path / "constructor-ran"
    so, _ = _entry(folder)
    _compile_planted(so, marker)
    assert load_library(_probe_build(), folder).pipesim_probe() == 42
    assert not marker.exists()


def test_truncated_library_is_rebuilt(tmp_path, capsys):
    folder = _private(tmp_path)
    load_library(_probe_build(), folder)
    so, record = _entry(folder)
    full = so.read_bytes()
    # an interrupted copy or a full disk, written as a new file: truncating the loaded file in
    # place would fault this process's own mapping of it (SIGBUS at exit), not test the cache
    half = so.with_name(so.name + ".half")
    half.write_bytes(full[: len(full) // 2])
    os.replace(half, so)
    lib = load_library(_probe_build(), folder)
    assert lib.pipesim_probe() == 42
    assert hashlib.sha256(so.read_bytes()).hexdigest() == record.read_text().strip()
    assert so.stat().st_size == len(full)
    assert "rebuilding" in capsys.readouterr().err


def test_symlinked_library_is_not_followed(tmp_path):
    folder, marker = _private(tmp_path), tmp_path / "constructor-ran"
    outside = tmp_path / "outside.so"
    _compile_planted(outside, marker)
    so, record = _entry(folder)
    so.symlink_to(outside)
    record.write_text(hashlib.sha256(outside.read_bytes()).hexdigest() + "\n")   # even with a matching record
    assert load_library(_probe_build(), folder).pipesim_probe() == 42
    assert not marker.exists() and not so.is_symlink()
    assert outside.exists()                         # the link target is left alone


def test_group_or_world_accessible_folder_is_refused(tmp_path, capsys):
    folder = tmp_path / "cache"
    folder.mkdir()
    folder.chmod(0o755)
    lib = load_library(_probe_build(), folder)
    assert lib.pipesim_probe() == 42                # built in a private temporary folder instead
    assert list(folder.iterdir()) == []             # nothing written into the refused folder
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "mode 0755" in err and "private temporary folder" in err


def test_folder_of_another_user_is_refused(tmp_path, capsys, monkeypatch):
    folder = _private(tmp_path)
    if os.geteuid() == 0:
        os.chown(folder, 65534, 65534)              # a real foreign owner
    else:
        monkeypatch.setattr(native_cache, "_uid", lambda: os.getuid() + 1)
    assert load_library(_probe_build(), folder).pipesim_probe() == 42
    assert list(folder.iterdir()) == []
    assert "owned by uid" in capsys.readouterr().err


def test_planted_library_in_refused_folder_is_not_loaded(tmp_path):
    folder, marker = tmp_path / "cache", tmp_path / "constructor-ran"
    folder.mkdir()
    folder.chmod(0o777)                             # the old shared-temp situation
    so, record = _entry(folder)
    _compile_planted(so, marker)
    record.write_text(hashlib.sha256(so.read_bytes()).hexdigest() + "\n")   # a consistent forgery
    assert load_library(_probe_build(), folder).pipesim_probe() == 42
    assert not marker.exists()


def test_concurrent_first_builds_all_load_and_leave_one_valid_entry(tmp_path):
    """Four processes build the same entry into an empty cache at once: each loads a working
    library, the entry left verifies, and no build folder is left behind."""
    import sys

    folder = tmp_path / "cache"
    code = ("import sys; from pipesim.multibody.native_cache import NativeBuild, load_library\n"
            f"b = NativeBuild(name='probe', source={PROBE!r}, compiler={CC!r}, flags=('-O2', '-shared', '-fPIC'))\n"
            f"print(load_library(b, {str(folder)!r}).pipesim_probe())\n")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env=env) for _ in range(4)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0] * 4, [e for _, e in outs]
    assert [o.strip() for o, _ in outs] == ["42"] * 4
    so, record = _entry(folder)
    assert record.read_text().strip() == hashlib.sha256(so.read_bytes()).hexdigest()
    assert sorted(p.name for p in folder.iterdir()) == sorted([so.name, record.name])


def test_cache_folder_choice(monkeypatch, tmp_path):
    monkeypatch.delenv("PIPESIM_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_folder() == tmp_path / "xdg" / "pipesim"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/dir")    # ignored, as the XDG spec says
    assert cache_folder() == Path.home() / ".cache" / "pipesim"
    monkeypatch.setenv("PIPESIM_CACHE", str(tmp_path / "mine"))
    assert cache_folder() == tmp_path / "mine"


def test_wall_callback_library_goes_through_the_cache(monkeypatch, tmp_path):
    from pipesim.multibody import native_walls

    monkeypatch.setenv("PIPESIM_CACHE", str(tmp_path / "c"))
    lib = native_walls._compile()
    assert hasattr(lib, "pipesim_wall_callback")
    assert ((tmp_path / "c").stat().st_mode & 0o777) == 0o700
    names = sorted(p.suffix for p in (tmp_path / "c").iterdir())
    assert names == [".sha256", ".so"]


def test_replaced_callback_midway_keeps_the_rows_before_it():
    """If mjcb_control is replaced during a run, the interval whose walls stood still ends the run
    as a failure at its start; the rows before it are kept (not an error that drops them)."""
    import mujoco

    from pipesim.controllers import make_controller
    from pipesim.dynamics import make_model
    from pipesim.params import load_params
    from pipesim.plants import make_plant
    from pipesim.references import make_reference
    from pipesim.multibody import native_walls
    from pipesim.simulate import simulate

    if not native_walls.available()[0]:
        pytest.skip("native wall callback unavailable")
    p = load_params("table3")
    plant = make_plant("mujoco", p, control_dt=1e-3)
    assert plant.wall_update == "native"
    inner = make_controller("smc", model=make_model("corrected", p))

    class Replacing:                      # a controller that, at t = 0.02 s, replaces the callback
        def reset(self):
            inner.reset()

        def call_scalar(self, t, x, r):
            if t >= 0.02 - 1e-12:
                mujoco.set_mjcb_control(None)
            return inner.call_scalar(t, x, r)

        def describe(self):
            return inner.describe()

    try:
        res = simulate(plant, Replacing(), make_reference("eq61"), t_end=0.05)
    finally:
        native_walls.install()            # put the callback back for the other tests
    assert res.status == "failed" and "native wall callback" in res.failure_cause
    assert res.failure_time == pytest.approx(0.02, abs=1e-9)
    assert res.t[-1] == pytest.approx(0.02, abs=1e-9) and len(res.t) == 21   # rows at 0, 1, ..., 20 ms


@pytest.mark.parametrize("case", ["refused folder", "no compiler"])
def test_mujoco_run_goes_on_when_the_cache_or_the_compiler_fails(tmp_path, case):
    """In a fresh process: a refused cache folder costs one warning line and the native update is
    built privately; without a compiler the plant falls back to the Python wall update. Either way
    the plant is built, nothing raises."""
    import sys

    cache = tmp_path / "cache"
    cache.mkdir()
    cache.chmod(0o777 if case == "refused folder" else 0o700)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src"),
           "PIPESIM_CACHE": str(cache), "MUJOCO_GL": "egl"}
    if case == "no compiler":
        env["CC"] = str(tmp_path / "no-such-cc")
        env["PATH"] = str(tmp_path)             # no cc or gcc to be found either
    code = ("from pipesim.plants import make_plant; from pipesim.params import load_params\n"
            "pl = make_plant('mujoco', load_params('table3'))\n"
            "print(pl.wall_update)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    if case == "refused folder":
        assert proc.stdout.split() == ["native"]
        assert proc.stderr.count("\n") == 1 and "has mode 0777" in proc.stderr
        assert list(cache.iterdir()) == []
    else:
        assert proc.stdout.split() == ["step"] and proc.stderr == ""


def test_full_disk_while_storing_keeps_the_built_library(tmp_path, capsys, monkeypatch):
    import errno

    def no_space(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    folder = _private(tmp_path)
    monkeypatch.setattr(native_cache.os, "replace", no_space)
    assert load_library(_probe_build(), folder).pipesim_probe() == 42
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not stored" in err and "No space left on device" in err
    assert list(folder.iterdir()) == []          # nothing half-stored; the build folder removed
