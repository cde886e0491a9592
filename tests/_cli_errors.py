"""Shared check of the command line's promise for bad input: one line on stderr, no traceback."""

from __future__ import annotations


def one_line_error(capsys, *needles):
    """The captured stderr is one line, holds no traceback and contains every one of ``needles``."""
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, f"{n!r} not in {err!r}"
    return err


def refused(capsys, argv, *needles, out=None):
    """``pipesim argv`` exits 2 with one line holding ``needles``, and leaves ``out`` (if given) unmade."""
    from pipesim.cli.main import main

    assert main(list(argv)) == 2
    err = one_line_error(capsys, *needles)
    if out is not None:
        assert not out.exists(), out
    return err
