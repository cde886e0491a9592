"""Faults and bad input of the commands besides ``pipesim run`` (plan, stability, linearize,
robustness, sweep, video) and of their Python entry points: one line naming the argument, exit 2;
outputs that are never written through a symbolic link, never silently replaced, never left
half-written; rows kept on Ctrl-C."""

from __future__ import annotations

import os

import numpy as np
import pytest

from pipesim.cli.main import main
from pipesim.errors import ConfigError, PipesimError


def one_line_error(capsys, *needles):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, f"{n!r} not in {err!r}"
    return err


# ---- pipesim plan ------------------------------------------------------------------------------

PLAN = ["plan", "--params", "table3", "--pipe", "vertical", "--from", "0", "--to", "0.05"]


def test_plan_force_replaces_a_symlink_and_never_writes_through_it(tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    link = tmp_path / "ref.csv"
    link.symlink_to(victim)
    assert main(PLAN + ["--out", str(link)]) == 2
    one_line_error(capsys, "exists", "--force")
    assert main(PLAN + ["--out", str(link), "--force"]) == 0
    assert victim.read_text() == "precious\n"
    assert not link.is_symlink() and link.read_text().startswith("t,phi,alpha,z\n")
    assert oct(link.stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ref.csv", "victim.txt"]   # no temporary file left


def _umask():
    m = os.umask(0o022)
    os.umask(m)
    return m


@pytest.mark.parametrize("to, needle", [("1e9", "at most 100 m"), ("-1e12", "at most 100 m")])
def test_plan_of_a_huge_distance_is_one_line(tmp_path, capsys, to, needle):
    argv = [a if a != "0.05" else to for a in PLAN]
    assert main(argv + ["--out", str(tmp_path / "r.csv")]) == 2
    one_line_error(capsys, needle, "z_goal - z_start")


def test_plan_out_under_a_file_or_a_folder_is_named(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("")
    assert main(PLAN + ["--out", str(f / "r.csv")]) == 2
    one_line_error(capsys, "is a file, not a folder")
    d = tmp_path / "d.csv"
    d.mkdir()
    assert main(PLAN + ["--out", str(d), "--force"]) == 2
    one_line_error(capsys, "is a folder")
