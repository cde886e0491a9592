"""Argument checks for the public entry points: one line naming the argument, what was expected
and what was found (a :class:`~pipesim.errors.ConfigError`).

Every checker takes the value and ``where`` (the argument's name as the caller knows it, e.g.
``"make_plant(params=...)"``, ``"--t-end"`` or ``"scenario 'x', run 'y': key 't_end'"``) and
returns the value normalised (Python ``float``/``int``/``bool``/``tuple``). Numpy scalars
(``np.float32``, ``np.int64``, ``np.bool_``) are accepted wherever Python numbers are. A scalar of
less than double precision (``np.float32``, ``np.float16``) becomes the double of its shortest
decimal, i.e. the number that was written: ``np.float32(1e-3)`` is 1e-3 s (a whole number of 0.5 ms
physics steps), not 0.0010000000474974513. Arrays of samples (:func:`check_array`) are widened
exactly.
"""

from __future__ import annotations

import math
import numbers
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from pipesim.errors import ConfigError

__all__ = [
    "found", "check_number", "check_int", "check_bool", "check_str", "check_choice", "check_vector",
    "check_mapping", "check_instance", "check_array", "as_float",
]


def found(v: Any) -> str:
    """How a found value is shown in a message: its repr and, for non-builtin looks, its type."""
    text = repr(v)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} ({type(v).__name__})"


def _is_real(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def as_float(v: Any) -> float:
    """A real number as a Python float; a float32/float16 scalar through its shortest decimal."""
    if isinstance(v, np.floating) and v.dtype.itemsize < 8:
        return float(str(v))
    return float(v)


def check_number(v: Any, where: str, *, positive: bool = False, non_negative: bool = False,
                 allow_none: bool = False, low: float | None = None, high: float | None = None) -> float | None:
    """A finite real number (int, float or numpy scalar) as ``float``; optional range checks."""
    if v is None and allow_none:
        return None
    if not _is_real(v) or not math.isfinite(float(v)):
        raise ConfigError(f"{where} must be a finite number, got {found(v)}")
    x = as_float(v)
    if positive and not x > 0:
        raise ConfigError(f"{where} must be > 0, got {v!r}")
    if non_negative and x < 0:
        raise ConfigError(f"{where} must be >= 0, got {v!r}")
    if low is not None and x < low:
        raise ConfigError(f"{where} must be >= {low:g}, got {v!r}")
    if high is not None and x > high:
        raise ConfigError(f"{where} must be <= {high:g}, got {v!r}")
    return x


def check_int(v: Any, where: str, *, minimum: int | None = None) -> int:
    """An integer (int or numpy integer, not bool) as ``int``, optionally ``>= minimum``."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
        raise ConfigError(f"{where} must be an integer, got {found(v)}")
    n = int(v)
    if minimum is not None and n < minimum:
        raise ConfigError(f"{where} must be an integer >= {minimum}, got {n}")
    return n


def check_bool(v: Any, where: str) -> bool:
    """``True`` or ``False`` (or a numpy bool); strings such as ``"no"`` are refused, not read as true."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    raise ConfigError(f"{where} must be true or false, got {found(v)}")


def check_str(v: Any, where: str, *, non_empty: bool = False) -> str:
    """A string."""
    if not isinstance(v, str):
        raise ConfigError(f"{where} must be a string, got {found(v)}")
    if non_empty and not v:
        raise ConfigError(f"{where} must be a non-empty string, got ''")
    return v


def check_choice(v: Any, where: str, choices: Iterable[str]) -> str:
    """One of ``choices``."""
    choices = tuple(choices)
    if not isinstance(v, str) or v not in choices:
        raise ConfigError(f"{where} must be one of {', '.join(choices)}, got {v!r}")
    return v


def check_vector(v: Any, where: str, n: int, *, allow_none: bool = False,
                 positive: bool = False) -> tuple[float, ...] | None:
    """A sequence of ``n`` finite numbers as a tuple of floats."""
    if v is None and allow_none:
        return None
    ok = isinstance(v, (Sequence, np.ndarray)) and not isinstance(v, (str, bytes)) and len(v) == n \
        and all(_is_real(e) and math.isfinite(float(e)) for e in v)
    if not ok:
        raise ConfigError(f"{where} must be a list of {n} finite numbers, got {found(v)}")
    out = tuple(as_float(e) for e in v)
    if positive and not all(e > 0 for e in out):
        raise ConfigError(f"{where} must be {n} numbers > 0, got {v!r}")
    return out


def check_mapping(v: Any, where: str) -> dict:
    """A mapping (TOML table), copied into a dict."""
    if not isinstance(v, Mapping):
        raise ConfigError(f"{where} must be a table, got {found(v)}")
    return dict(v)


def check_instance(v: Any, where: str, cls: type | tuple[type, ...], expected: str) -> Any:
    """An instance of ``cls``; ``expected`` says what in words (e.g. ``"a RobotParams"``)."""
    if not isinstance(v, cls):
        raise ConfigError(f"{where} must be {expected}, got {found(v)}")
    return v


def check_array(v: Any, where: str, *, ndim: int = 1, min_size: int = 1) -> np.ndarray:
    """An array of real numbers (list, tuple or ndarray; not strings, booleans or objects) with
    ``ndim`` dimensions and at least ``min_size`` elements, as a float64 ndarray (values not
    checked for finiteness: the caller says what a NaN means)."""
    if isinstance(v, (str, bytes)):
        raise ConfigError(f"{where} must be an array of numbers, got {found(v)}")
    try:
        arr = np.asarray(v)
    except (ValueError, TypeError):      # ragged nested lists
        raise ConfigError(f"{where} must be an array of numbers, got {found(v)}") from None
    if arr.dtype.kind not in "iuf":
        raise ConfigError(f"{where} must be an array of numbers, got {found(v)}")
    if arr.ndim != ndim or arr.size < min_size:
        raise ConfigError(f"{where} must be a {ndim}-D array of at least {min_size} number(s), got shape {arr.shape}")
    return arr.astype(float)
