"""Run folders: atomic saves, safe replacement, early checks, safe names, and loading a run back."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from pipesim import load_params
from pipesim.controllers import make_controller
from pipesim.dynamics import make_model
from pipesim.errors import ConfigError, OutputError
from pipesim.plants import make_plant
from pipesim.references import eq50_reference
from pipesim.results import (
    CSV_COLUMNS, Result, child_path, load_result, prepare_output, reserve_default_dir, run_completed, save_result,
)
from pipesim.simulate import simulate


@pytest.fixture(scope="module")
def result() -> Result:
    p = load_params("table1")
    return simulate(make_plant("analytic", p), make_controller("smc", model=make_model("corrected", p)),
                    eq50_reference(), t_end=0.05)


def _no_temp_left(folder: Path) -> None:
    left = [e.name for e in folder.iterdir() if ".tmp-" in e.name or ".old-" in e.name or ".probe-" in e.name]
    assert not left, left


def test_save_and_load_round_trip(result, tmp_path):
    d = save_result(result, tmp_path / "r")
    assert sorted(os.listdir(d)) == ["manifest.json", "results.csv", "results.mat"]
    back = load_result(d)
    np.testing.assert_array_equal(back.csv_table(), result.csv_table())
    np.testing.assert_array_equal(back.ref, result.ref)
    assert back.status == "ok" and back.csv_columns == CSV_COLUMNS
    assert back.summary() == result.summary()
    assert back.manifest["controller"] == json.loads(json.dumps(result.manifest["controller"]))
    man = json.loads((d / "manifest.json").read_text())
    assert man["column_units"]["phi_dot"] == "rad/s" and man["n_samples"] == len(result.t)
    assert run_completed(d)["status"] == "ok"
    _no_temp_left(tmp_path)


def test_a_truncated_csv_is_refused_on_loading(result, tmp_path):
    d = save_result(result, tmp_path / "r")
    lines = (d / "results.csv").read_text().splitlines()
    (d / "results.csv").write_text("\n".join(lines[:-5]) + "\n")
    with pytest.raises(ConfigError, match="the manifest says 51: the folder is incomplete"):
        load_result(d)


@pytest.mark.parametrize("exc", [KeyboardInterrupt, OSError(28, "No space left on device")])
def test_an_interruption_or_a_full_disk_during_the_save_leaves_nothing(result, tmp_path, monkeypatch, exc):
    import scipy.io

    def broken(*args, **kwargs):
        raise exc
    monkeypatch.setattr(scipy.io, "savemat", broken)   # results.csv is written by then, results.mat fails
    with pytest.raises(KeyboardInterrupt if exc is KeyboardInterrupt else OutputError):
        result.save(tmp_path / "r")
    assert not (tmp_path / "r").exists()
    _no_temp_left(tmp_path)
    monkeypatch.undo()
    result.save(tmp_path / "r")                        # the rerun is not blocked
    assert (tmp_path / "r" / "results.mat").is_file()


def test_a_target_that_appeared_meanwhile_is_refused(result, tmp_path, monkeypatch):
    target = tmp_path / "r"
    real = Result.write_files

    def racing(self, folder):
        real(self, folder)
        target.mkdir()
        (target / "results.csv").write_text("another run's\n")
    monkeypatch.setattr(Result, "write_files", racing)
    with pytest.raises(OutputError, match="appeared while this run was computing"):
        result.save(target)
    assert (target / "results.csv").read_text() == "another run's\n"   # not mixed, not replaced
    assert sorted(os.listdir(target)) == ["results.csv"]
    _no_temp_left(tmp_path)


def test_force_replaces_the_folder_and_leaves_no_stale_file(result, tmp_path):
    d = tmp_path / "r"
    result.save(d)
    (d / "results.mat").unlink()
    (d / "results.csv").write_text("old\n")
    outside = tmp_path / "outside.csv"
    outside.write_text("not mine\n")
    (d / "results.mat").symlink_to(outside)
    result.save(d, overwrite=True)
    assert outside.read_text() == "not mine\n"        # the link was removed, never written through
    assert not (d / "results.mat").is_symlink() and (d / "results.csv").read_text().startswith("t,phi")
    _no_temp_left(tmp_path)


def test_force_does_not_follow_a_symlinked_results_csv(result, tmp_path):
    d = tmp_path / "r"
    result.save(d)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (d / "results.csv").unlink()
    (d / "results.csv").symlink_to(victim)
    result.save(d, overwrite=True)
    assert victim.read_text() == "precious\n"
    assert not (d / "results.csv").is_symlink()


def test_force_refuses_a_folder_that_is_not_a_run(result, tmp_path):
    d = tmp_path / "home"
    d.mkdir()
    (d / "thesis.tex").write_text("x")
    with pytest.raises(ConfigError, match=r"holds files that are not a run's \(thesis.tex\)"):
        result.save(d, overwrite=True)
    assert (d / "thesis.tex").read_text() == "x"


def test_a_symlinked_target_folder_is_replaced_not_followed(result, tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "keep.txt").write_text("k")
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    with pytest.raises(ConfigError, match="is a symbolic link"):
        result.save(link)
    result.save(link, overwrite=True)
    assert not link.is_symlink() and (link / "results.csv").is_file()
    assert sorted(os.listdir(real)) == ["keep.txt"]


def test_prepare_output_refuses_an_uncreatable_folder_early(tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(ConfigError, match="cannot be created"):
        prepare_output(f / "run")
    with pytest.raises(ConfigError, match="exists and is not a directory"):
        prepare_output(f)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders; the file case above covers it")
def test_prepare_output_refuses_a_read_only_parent(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(ConfigError, match="cannot be created"):
            prepare_output(ro / "run")
    finally:
        ro.chmod(0o700)


def test_default_folders_are_collision_free(tmp_path):
    names = {reserve_default_dir(tmp_path / "runs") for _ in range(5)}   # same second
    assert len(names) == 5 and all(p.is_dir() for p in names)


@pytest.mark.parametrize("name", ["../../x", "/tmp/x", "a/b", ".hidden", "..", "", "-x", "a.b"])
def test_output_names_must_be_slugs(tmp_path, name):
    with pytest.raises(ConfigError, match="cannot name an output folder"):
        child_path(tmp_path, name)


def test_output_paths_stay_under_the_root(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "esc").symlink_to(tmp_path, target_is_directory=True)
    with pytest.raises(ConfigError, match="resolves outside"):
        child_path(tmp_path / "out", "esc", "run")
    assert child_path(tmp_path / "out", "matlab_study", "smc-1") == tmp_path / "out" / "matlab_study" / "smc-1"


def test_interrupted_and_wall_limited_runs_are_not_complete(result, tmp_path):
    import dataclasses

    for k, (status, cause) in enumerate((("interrupted", "interrupted"), ("failed", "wall-time limit"),
                                         ("failed", "alpha reached the singular limit"))):
        r = dataclasses.replace(result, status=status, failure_time=0.01, failure_cause=cause)
        d = r.save(tmp_path / f"r{k}")
        assert (run_completed(d) is not None) == (cause == "alpha reached the singular limit")
        assert load_result(d).status == status
