"""Bad input files through the CLI: one line naming the argument, the file and what was expected;
exit 2; never a traceback. Each case writes a real file (random bytes, UTF-16, empty, a folder,
a header only, NaN rows, decreasing time) and passes it as --params, --reference, --inputs or a
scenario."""

from __future__ import annotations

import codecs
import os
import random
from importlib import resources

import pytest

from pipesim.cli.main import main
from pipesim.errors import ConfigError
from pipesim.inputfiles import read_text

REF_OK = "t,phi,alpha\n0,0,0\n0.1,0,0\n0.2,0,0\n0.3,0,0\n"


def _random_bytes(n=4000):
    rng = random.Random(7)          # fixed seed: the same file every run
    data = bytes(rng.randrange(256) for _ in range(n))
    return b"\x00\xff" + data       # starts with a NUL and an invalid UTF-8 byte whatever the seed


def _write(tmp_path, kind, name):
    p = tmp_path / name
    if kind == "random":
        p.write_bytes(_random_bytes())
    elif kind == "utf16":
        p.write_bytes(codecs.BOM_UTF16_LE + REF_OK.encode("utf-16-le"))
    elif kind == "utf16-no-bom":
        p.write_bytes(REF_OK.encode("utf-16-le"))
    elif kind == "latin1":
        p.write_bytes("t,phi,alpha\n# r\xe9f\xe9rence\n".encode("latin-1"))
    elif kind == "empty":
        p.write_bytes(b"")
    elif kind == "folder":
        p.mkdir()
    elif kind == "missing":
        pass
    else:
        p.write_text(kind)
    return str(p)


def _run(capsys, *args):
    status = main(list(args))
    out = capsys.readouterr()
    return status, out.err


FILE_FLAGS = {
    "--params": ("params file", "p.toml", ("run", "--t-end", "0.05")),
    "--reference": ("reference file", "r.csv", ("run", "--t-end", "0.05")),
    "--inputs": ("inputs file", "u.csv", ("run", "--controller", "none", "--t-end", "0.05")),
    "--scenario": ("scenario file", "s.toml", ("reproduce", "--quick", "--no-progress")),
}
KIND_WORDS = {
    "random": "is a binary file, not text",
    "utf16": "is UTF-16 text",
    "utf16-no-bom": "looks like UTF-16 text",
    "latin1": "is not UTF-8 text (byte 0xe9",
    "folder": "is a folder",
}


@pytest.mark.parametrize("kind", sorted(KIND_WORDS))
@pytest.mark.parametrize("flag", sorted(FILE_FLAGS))
def test_unreadable_file_is_one_line_exit_2(tmp_path, capsys, flag, kind):
    what, name, command = FILE_FLAGS[flag]
    path = _write(tmp_path, kind, name)
    status, err = _run(capsys, *command, flag, path, "--out", str(tmp_path / "out"))
    assert status == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert what in err and path in err and KIND_WORDS[kind] in err and "expected" in err, err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@pytest.mark.parametrize("flag, text, words", [
    ("--params", "", "missing parameter(s)"),
    ("--reference", "", "is empty"),
    ("--inputs", "", "is empty"),
    ("--reference", "t,phi,alpha\n", "has a header but no data rows"),
    ("--inputs", "t,T_m,T_s\n", "has a header but no data rows"),
    ("--reference", "t,phi,alpha\n0,0,0\n0.1,nan,0\n0.2,0,0\n0.3,0,0\n", "line 3: column phi is nan"),
    ("--inputs", "t,T_m,T_s\n0,1,0\n0.1,inf,0\n", "line 3: column T_m is inf"),
    ("--reference", "t,phi,alpha\n0,0,0\n0.2,0,0\n0.1,0,0\n0.3,0,0\n", "strictly increasing"),
    ("--inputs", "t,T_m,T_s\n0,1,0\n0.2,1,0\n0.1,1,0\n", "strictly increasing"),
    ("--inputs", "t,T_m\n0,1\n", "missing T_s"),
    ("--reference", "t,phi,alpha\n0,0,zero\n", "line 2: expected numbers"),
    ("--params", "TABLE1:name = 5", "parameter name must be a string, got 5 (int)"),
    ("--params", "TABLE1:description = [\"a\"]", "parameter description must be a string, got ['a'] (list)"),
    ("--params", "TABLE1:n_wheels = 3.0", "parameter n_wheels must be an integer, got 3.0 (float)"),
    ("--params", "TABLE1:normal_force = \"15\"", "parameter normal_force must be a number, got '15' (str)"),
    ("--params", "not toml ][", "cannot parse parameter file"),
    ("--scenario", "", "key 'name' must be a non-empty string"),
])
def test_bad_file_content_is_one_line_exit_2(tmp_path, capsys, flag, text, words):
    _, name, command = FILE_FLAGS[flag]
    if text.startswith("TABLE1:"):        # table1 with one line replaced
        line = text.removeprefix("TABLE1:")
        key = line.split("=")[0].strip()
        base = (resources.files("pipesim") / "data/params/table1.toml").read_text()
        text = "\n".join(line if ln.split("=")[0].strip() == key else ln for ln in base.splitlines())
        assert line in text
    path = _write(tmp_path, text, name)
    status, err = _run(capsys, *command, flag, path, "--out", str(tmp_path / "out"))
    assert status == 2 and err.count("\n") == 1 and words in err, err


@pytest.mark.parametrize("flag", sorted(FILE_FLAGS))
def test_missing_file_is_one_line_exit_2(tmp_path, capsys, flag):
    _, name, command = FILE_FLAGS[flag]
    status, err = _run(capsys, *command, flag, str(tmp_path / name), "--out", str(tmp_path / "out"))
    assert status == 2 and err.count("\n") == 1 and "no such file" in err, err


def test_utf8_with_byte_order_mark_is_accepted(tmp_path, capsys):
    path = tmp_path / "r.csv"
    path.write_bytes(codecs.BOM_UTF8 + REF_OK.encode())     # as spreadsheet programs save CSV
    status, err = _run(capsys, "run", "--reference", str(path), "--t-end", "0.3", "--out", str(tmp_path / "o"))
    assert status == 0, err


def test_read_text_refuses_devices_and_unreadable_files(tmp_path):
    with pytest.raises(ConfigError, match="is not a regular file"):
        read_text("/dev/null", what="params file", expected="TOML")
    p = tmp_path / "secret.toml"
    p.write_text("x = 1")
    p.chmod(0)
    if os.geteuid() != 0:            # root reads any file
        with pytest.raises(ConfigError, match="cannot be read"):
            read_text(p, what="params file", expected="TOML")


def test_pipe_toml_file_of_utf16_or_a_folder(tmp_path):
    from pipesim.pipe import Pipe

    (tmp_path / "d").mkdir()
    with pytest.raises(ConfigError, match="is a folder"):
        Pipe.from_toml(str(tmp_path / "d"))
    u = tmp_path / "p.toml"
    u.write_bytes(codecs.BOM_UTF16_LE + "[pipe]\nradius = 0.1\n".encode("utf-16-le"))
    with pytest.raises(ConfigError, match="is UTF-16 text"):
        Pipe.from_toml(str(u))


def test_oversized_file_is_refused_before_reading(tmp_path):
    big = tmp_path / "r.csv"
    with open(big, "wb") as fh:                 # sparse: no disk used, and never read
        fh.truncate(300 * 2**20)
    with pytest.raises(ConfigError, match=r"is 300 MiB, more than the 256 MiB an input file may have"):
        read_text(big, what="reference file", expected="CSV")


def test_windows_line_endings_and_utf8_mark_in_toml(tmp_path, capsys):
    base = (resources.files("pipesim") / "data/params/table1.toml").read_text()
    p = tmp_path / "p.toml"
    p.write_bytes(codecs.BOM_UTF8 + base.replace("\n", "\r\n").encode())     # as Notepad saves it
    r = tmp_path / "r.csv"
    r.write_bytes(REF_OK.replace("\n", "\r\n").encode())
    status, err = _run(capsys, "run", "--params", str(p), "--reference", str(r), "--t-end", "0.3",
                       "--out", str(tmp_path / "o"))
    assert status == 0, err
