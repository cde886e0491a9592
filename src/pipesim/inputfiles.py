"""Reading the user's input files (parameter sets, scenarios, pipes as TOML; references and
open-loop inputs as CSV) with one-line errors.

:func:`read_text` is the only way pipesim reads such a file. Whatever is wrong (missing, a
folder, a device or pipe, unreadable, binary, UTF-16, not UTF-8) becomes one exception whose
message names the argument, the file, what is wrong and what was expected, e.g.
``params file '/tmp/p.toml' is UTF-16 text; expected a UTF-8 TOML parameter set (save it as UTF-8)``.
A UTF-8 byte-order mark (as spreadsheet programs write) is accepted and dropped. A file larger
than :data:`MAX_INPUT_BYTES` is refused before it is read (a 256 MiB CSV holds some 8 million
samples; anything larger is a mistaken path, not an input).
"""

from __future__ import annotations

import codecs
import os
import stat
from pathlib import Path

from pipesim.errors import ConfigError, PipesimError

__all__ = ["read_text", "read_csv_columns", "MAX_INPUT_BYTES"]

MAX_INPUT_BYTES = 256 * 1024 * 1024

_UTF16_32_BOMS = (
    (codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
    (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16"),
)


def _problem_of_bytes(data: bytes) -> str:
    """Why ``data`` is not UTF-8 text, or ``""``."""
    for bom, name in _UTF16_32_BOMS:           # UTF-32-LE starts with the UTF-16-LE mark: test it first
        if data.startswith(bom):
            return f"is {name} text"
    if b"\x00" in data[:8192]:
        # UTF-16 without a mark: every other byte of ASCII text is zero
        even, odd = data[:8192:2], data[1:8192:2]
        if odd.count(0) > 0.4 * len(odd) or even.count(0) > 0.4 * len(even):
            return "looks like UTF-16 text (no byte-order mark)"
        return "is a binary file, not text"
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        return f"is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
    return ""


def read_text(path: str | os.PathLike, *, what: str, expected: str,
              error: type[PipesimError] = ConfigError) -> str:
    """The text of the UTF-8 file ``path``.

    Parameters
    ----------
    what : str
        The argument, as the user named it (e.g. ``"params file"``, ``"--inputs file"``).
    expected : str
        What the file should be (e.g. ``"a UTF-8 TOML parameter set"``).
    error : PipesimError subclass
        Exception raised for any problem (one line).
    """
    p = Path(path)
    shown = repr(str(p))
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise error(f"{what} {shown}: no such file; expected {expected}") from None
    except OSError as exc:
        raise error(f"{what} {shown}: cannot be read ({exc.strerror}); expected {expected}") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{what} {shown} is a folder; expected {expected}")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{what} {shown} is not a regular file; expected {expected}")
    if st.st_size > MAX_INPUT_BYTES:
        raise error(f"{what} {shown} is {st.st_size / 2**20:.0f} MiB, more than the "
                    f"{MAX_INPUT_BYTES // 2**20} MiB an input file may have; expected {expected}")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise error(f"{what} {shown}: cannot be read ({exc.strerror}); expected {expected}") from None
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    problem = _problem_of_bytes(data)
    if problem:
        hint = " (save it as UTF-8)" if "UTF-" in problem else ""
        raise error(f"{what} {shown} {problem}; expected {expected}{hint}")
    return data.decode("utf-8")


def read_csv_columns(path: str | os.PathLike, names: tuple[str, ...], *, what: str,
                     error: type[PipesimError] = ConfigError) -> dict[str, "np.ndarray"]:
    """Named numeric columns of a UTF-8 CSV file with a header row (extra columns ignored).

    Returns ``{name: (n,) float array}`` with ``n >= 1``. Errors (one line, ``error``) name the
    file, the line and the column: empty file, missing columns, a header without data rows, a
    cell that is not a number, a non-finite number.
    """
    import csv
    import io

    import numpy as np

    expected = f"a UTF-8 CSV file with columns {','.join(names)}"
    text = read_text(path, what=what, expected=expected, error=error)
    shown = repr(str(path))
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise error(f"{what} {shown} is empty; expected {expected}") from None
    except csv.Error as exc:
        raise error(f"{what} {shown}, line 1: {exc}; expected {expected}") from None
    missing = [n for n in names if n not in header]
    if missing:
        raise error(f"{what} {shown} must have columns {','.join(names)}; missing {', '.join(missing)} "
                    f"(header: {','.join(header)})")
    twice = [n for n in names if header.count(n) > 1]
    if twice:
        raise error(f"{what} {shown}: column {twice[0]} appears {header.count(twice[0])} times in the header "
                    f"({','.join(header)}); expected {expected}, each once")
    idx = [header.index(n) for n in names]
    rows = []
    try:
        for row in reader:
            lineno = reader.line_num
            if not row or all(not c.strip() for c in row):
                continue
            try:
                values = [float(row[i]) for i in idx]
            except (ValueError, IndexError):
                raise error(f"{what} {shown}, line {lineno}: expected numbers in columns {','.join(names)}, "
                            f"got {row!r}") from None
            for n, v in zip(names, values):
                if not np.isfinite(v):
                    raise error(f"{what} {shown}, line {lineno}: column {n} is {v}, expected a finite number")
            rows.append(values)
    except csv.Error as exc:
        raise error(f"{what} {shown}, line {reader.line_num}: {exc}; expected {expected}") from None
    if not rows:
        raise error(f"{what} {shown} has a header but no data rows; expected {expected}")
    data = np.array(rows, dtype=float)
    return {n: data[:, k] for k, n in enumerate(names)}
