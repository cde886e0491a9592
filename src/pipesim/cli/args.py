"""Parsing of command-line values shared by the ``pipesim`` subcommands (one line, exit 2, on error)."""

from __future__ import annotations

import argparse
import math
from typing import Any, Callable, Iterable

from pipesim.errors import ConfigError

__all__ = ["Parser", "checked", "finite_positive", "number", "integer", "floats", "key_values", "once",
           "params_help", "params_from_args"]


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and raise :class:`ConfigError` (exit 2)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)   # --t-en is a typo, refused, not taken for --t-end
        super().__init__(*args, **kwargs)

    def error(self, message):  # noqa: D401 - argparse API
        raise ConfigError(message)


def checked(text: str, name: str, convert: Callable[[str], Any], expected: str,
            accept: Callable[[Any], bool] | None = None) -> Any:
    """``convert(text)``, refused unless it converts (no ValueError) and passes ``accept``:
    either way the one line "``name`` expects ``expected``, got ``'text'``"."""
    try:
        v = convert(text)
    except (ValueError, OverflowError):
        raise ConfigError(f"{name} expects {expected}, got {text!r}") from None
    if accept is not None and not accept(v):
        raise ConfigError(f"{name} expects {expected}, got {text!r}")
    return v


def finite_positive(v: float) -> bool:
    """Whether ``v`` is a finite number > 0 (NaN is not)."""
    return math.isfinite(v) and v > 0


def number(text: str, name: str, *, positive: bool = False) -> float:
    """``text`` as a finite float (``> 0`` with ``positive``); ``name`` is the flag in the message."""
    v = checked(text, name, float, "a number > 0" if positive else "a number")
    if not math.isfinite(v) or (positive and not v > 0):
        raise ConfigError(f"{name} expects a finite number{' > 0' if positive else ''}, got {text!r}")
    return v


def integer(text: str, name: str) -> int:
    """``text`` as an integer >= 1; ``name`` is the flag in the message."""
    return checked(text, name, int, "an integer >= 1", lambda v: v >= 1)


def floats(text: str, n: int, name: str) -> tuple[float, ...]:
    """``text`` as ``n`` comma-separated finite floats."""
    return checked(text, name, lambda s: tuple(float(p.strip()) for p in s.split(",")),
                   f"{n} comma-separated finite numbers",
                   lambda vals: len(vals) == n and all(math.isfinite(v) for v in vals))


def key_values(items: Iterable[str], flag: str = "--set") -> dict[str, str]:
    """``KEY=VALUE`` items (e.g. repeated ``--set``) as a dict of stripped strings."""
    out: dict[str, str] = {}
    given: dict[str, str] = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep or not k.strip():
            raise ConfigError(f"{flag} expects KEY=VALUE, got {item!r}")
        once(flag, k.strip(), item, given)
        out[k.strip()] = v.strip()
    return out


def params_help(default: str) -> str:
    """Help of a ``--params`` flag: every shipped parameter set (``table1 | table3 | ...``), a file, the default."""
    from pipesim.params import builtin_param_sets

    return f"{' | '.join(builtin_param_sets())} | FILE.toml (default {default})"


def once(flag: str, key: str, item: str, given: dict[str, str]) -> None:
    """Refuse ``key`` given twice to a repeatable ``flag`` (the last would silently win); ``given``
    maps the keys seen to their items."""
    if key in given:
        raise ConfigError(f"{flag} expects each KEY once, got {key!r} twice ({given[key]!r} and {item!r})")
    given[key] = item


def params_from_args(params: str, overrides: Iterable[str] | None):
    """The parameter set ``--params`` with the ``--set`` overrides applied."""
    from pipesim.params import load_params, with_overrides

    p = load_params(params)
    kv = key_values(overrides or ())
    return with_overrides(p, kv) if kv else p
