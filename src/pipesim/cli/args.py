"""Parsing of command-line values shared by the ``pipesim`` subcommands (one line, exit 2, on error)."""

from __future__ import annotations

import math
from typing import Iterable

from pipesim.errors import ConfigError

__all__ = ["number", "integer", "floats", "key_values", "params_from_args"]


def number(text: str, name: str, *, positive: bool = False) -> float:
    """``text`` as a finite float (``> 0`` with ``positive``); ``name`` is the flag in the message."""
    need = "a number > 0" if positive else "a number"
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"{name} expects {need}, got {text!r}") from None
    if not math.isfinite(v) or (positive and not v > 0):
        raise ConfigError(f"{name} expects a finite number{' > 0' if positive else ''}, got {text!r}")
    return v


def integer(text: str, name: str) -> int:
    """``text`` as an integer >= 1; ``name`` is the flag in the message."""
    try:
        v = int(text)
    except ValueError:
        v = 0
    if v < 1:
        raise ConfigError(f"{name} expects an integer >= 1, got {text!r}")
    return v


def floats(text: str, n: int, name: str) -> tuple[float, ...]:
    """``text`` as ``n`` comma-separated finite floats."""
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"{name} expects {n} comma-separated finite numbers, got {text!r}")
    return vals


def key_values(items: Iterable[str], flag: str = "--set") -> dict[str, str]:
    """``KEY=VALUE`` items (e.g. repeated ``--set``) as a dict of stripped strings."""
    out: dict[str, str] = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep or not k.strip():
            raise ConfigError(f"{flag} expects KEY=VALUE, got {item!r}")
        out[k.strip()] = v.strip()
    return out


def params_from_args(params: str, overrides: Iterable[str] | None):
    """The parameter set ``--params`` with the ``--set`` overrides applied."""
    from pipesim.params import load_params, with_overrides

    p = load_params(params)
    kv = key_values(overrides or ())
    return with_overrides(p, kv) if kv else p
