"""Registries: the names of each kind of thing a run is built from, with their options.

One :class:`Registry` per kind lives beside the things it names: plants
(:data:`pipesim.plants.PLANTS`), analytic models (:data:`pipesim.dynamics.MODELS`), controllers
(:data:`pipesim.controllers.CONTROLLERS`), drags and disturbances (:data:`pipesim.loads.DRAGS`,
:data:`pipesim.loads.DISTURBANCES`) and references (:data:`pipesim.references.REFERENCES`). An
:class:`Entry` knows its factory, a one-line help and the :class:`Option` keys it accepts (type,
default, help and, for some, a ``pipesim run`` flag). The CLI's choices and help, the scenario and
run-description checks and the ``make_*`` factories all read them, so adding a controller means
writing its module and one :class:`Entry`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Iterator, Mapping

import numpy as np

from pipesim.checks import check_bool, check_choice, check_int, check_number, check_vector, found
from pipesim.errors import ConfigError

__all__ = ["Option", "Entry", "Registry", "OPTION_KINDS"]

#: Kinds of option value: ``number`` (finite), ``positive`` (> 0), ``pair`` (> 0, one number for
#: both channels or two), ``vector`` (``size`` finite numbers), ``int`` (>= 1), ``bool``,
#: ``choice`` (one of ``choices``), ``choice_or_matrix`` (one of ``choices`` or a matrix of
#: shape ``shape``), ``object`` (a Python object, from the Python API only), ``value`` (any number,
#: numbers, bool or string: the options of a user's controller, checked by its class), ``file``
#: (the path of a file the entry reads: its contents are part of the run's key,
#: :meth:`pipesim.runs.RunSpec.key`, and its SHA-256 is in the manifest's ``files``).
OPTION_KINDS = ("number", "positive", "pair", "vector", "int", "bool", "choice", "choice_or_matrix", "object",
                "value", "file")


@dataclass(frozen=True)
class Option:
    """One keyword option of a registry entry.

    Attributes
    ----------
    name : str
        Keyword of the factory (and key of a scenario's ``*_options`` table).
    kind : str
        One of :data:`OPTION_KINDS`.
    default : Any
        The factory's default (shown in help; None: decided by the factory, see ``help``).
    help : str
        One line.
    choices : tuple of str
        For ``choice`` and ``choice_or_matrix``.
    flag : str or None
        The ``pipesim run`` flag that sets it (e.g. ``"--switching"``), if any.
    size, shape
        For ``vector`` (number of elements) and ``choice_or_matrix`` (matrix shape).
    """

    name: str
    kind: str
    default: Any
    help: str
    choices: tuple[str, ...] = ()
    flag: str | None = None
    size: int = 0
    shape: tuple[int, ...] = ()

    def __post_init__(self):
        if self.kind not in OPTION_KINDS:  # pragma: no cover - a programming error
            raise ValueError(f"option kind must be one of {OPTION_KINDS}, got {self.kind!r}")

    @property
    def data_valued(self) -> bool:
        """Whether the option can be written in a TOML file or on the command line."""
        return self.kind != "object"

    def expected(self) -> str:
        """What a valid value looks like, in words."""
        k = self.kind
        if k == "choice":
            return " | ".join(self.choices)
        if k == "choice_or_matrix":
            return " | ".join(self.choices) + f" or a {'x'.join(map(str, self.shape))} matrix"
        return {"number": "a finite number", "positive": "a number > 0",
                "pair": "a number > 0 or two (phi, alpha)", "vector": f"{self.size} finite numbers",
                "int": "an integer >= 1", "bool": "true | false", "object": "a Python object",
                "value": "a number, numbers, true | false or a string", "file": "a file path"}[k]

    def describe(self) -> str:
        """``name: expected (default ...) - help``."""
        d = "" if self.default is None else f", default {self.default}"
        return f"{self.name}: {self.expected()}{d} - {self.help}"

    def check(self, v: Any, where: str) -> Any:
        """``v`` checked and normalised (floats, tuples); ``where`` names it in the message."""
        k = self.kind
        if k == "value":
            return _check_value(v, where)
        if k == "file":
            if isinstance(v, os.PathLike):
                v = os.fspath(v)
            if not isinstance(v, str) or not v:
                raise ConfigError(f"{where} must be a file path (a non-empty string), got {found(v)}")
            return v
        if k == "number":
            return check_number(v, where)
        if k == "positive":
            return check_number(v, where, positive=True)
        if k == "int":
            return check_int(v, where, minimum=1)
        if k == "bool":
            return check_bool(v, where)
        if k == "choice":
            return check_choice(v, where, self.choices)
        if k == "vector":
            return check_vector(v, where, self.size)
        if k == "pair":
            if isinstance(v, (list, tuple, np.ndarray)):
                return check_vector(v, where, 2, positive=True)
            return check_number(v, where, positive=True)
        if k == "choice_or_matrix":
            if isinstance(v, str):
                if v not in self.choices:
                    raise ConfigError(f"{where} must be one of {', '.join(self.choices)} or a "
                                      f"{'x'.join(map(str, self.shape))} matrix, got {v!r}")
                return v
            try:
                arr = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                arr = None
            if arr is None or arr.shape != self.shape or not np.all(np.isfinite(arr)):
                raise ConfigError(f"{where} must be one of {', '.join(self.choices)} or a finite "
                                  f"{'x'.join(map(str, self.shape))} matrix, got {found(v)}")
            return arr.tolist()
        return v  # object: checked by the factory

    def parse(self, text: str, where: str) -> Any:
        """The value of a command-line string (``"sat"``, ``"0.1"``, ``"0.1,0.2"``, ``"true"``), checked."""
        k = self.kind
        if k in ("choice", "object", "file"):
            return self.check(text, where)
        if k == "value":
            return _parse_value(text)
        if k == "choice_or_matrix" and text in self.choices:
            return text
        if k == "bool":
            low = text.strip().lower()
            if low not in ("true", "false", "1", "0", "yes", "no", "on", "off"):
                raise ConfigError(f"{where} expects true or false, got {text!r}")
            return low in ("true", "1", "yes", "on")
        try:
            nums = [float(p) for p in text.split(",")]
        except ValueError:
            if k == "choice_or_matrix":
                return self.check(text, where)
            raise ConfigError(f"{where} expects {self.expected()}, got {text!r}") from None
        if k == "int":
            if len(nums) != 1 or not nums[0].is_integer():
                raise ConfigError(f"{where} expects an integer >= 1, got {text!r}")
            return self.check(int(nums[0]), where)
        if k == "choice_or_matrix":
            n = math.prod(self.shape)
            if len(nums) != n:
                raise ConfigError(f"{where} expects {self.expected()} ({n} comma-separated numbers, row "
                                  f"by row), got {text!r}")
            return self.check(np.reshape(nums, self.shape), where)
        if k in ("number", "positive") or (k == "pair" and len(nums) == 1):
            if len(nums) != 1:
                raise ConfigError(f"{where} expects {self.expected()}, got {text!r}")
            return self.check(nums[0], where)
        return self.check(nums, where)


def _check_value(v: Any, where: str) -> Any:
    """A ``value`` option: a finite number, a list of them, a bool or a string (JSON-able)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_check_value(e, where) for e in v]
    return check_number(v, where)


def _parse_value(text: str) -> Any:
    """A command-line ``value``: ``true``/``false``, a number, comma-separated numbers, else the string."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        nums = [float(p) for p in text.split(",")]
    except ValueError:
        return text
    if not all(math.isfinite(x) for x in nums):
        return text
    return nums[0] if len(nums) == 1 else nums


@dataclass(frozen=True)
class Entry:
    """One name of a registry: its factory, one line of help and its options."""

    name: str
    factory: Callable[..., Any] | None
    help: str
    options: tuple[Option, ...] = ()

    def option(self, key: str) -> Option | None:
        for o in self.options:
            if o.name == key:
                return o
        return None

    @property
    def option_names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.options)

    def check_options(self, opts: Mapping[str, Any], where: str, *, data: bool = False) -> dict[str, Any]:
        """Every key of ``opts`` checked against :attr:`options`; unknown keys refused.

        ``where`` names the table (e.g. ``"scenario 'x', run 'y': key 'controller_options'"``);
        ``data``: the options come from a file or the command line, so Python-only options are refused.
        """
        out: dict[str, Any] = {}
        for key, v in opts.items():
            o = self.option(key)
            if o is None:
                known = ", ".join(self.option_names) or "none"
                raise ConfigError(f"{where}: option {key!r} does not apply to {self.name!r}; its options: {known}")
            if data and not o.data_valued:
                raise ConfigError(f"{where}: option {key!r} of {self.name!r} can be set from Python only")
            out[key] = o.check(v, f"{where}: {key}")
        return out


@dataclass
class Registry:
    """The entries of one kind (``"plant"``, ``"controller"``, ...), in registration order."""

    kind: str
    entries: dict[str, Entry] = field(default_factory=dict)
    #: ``resolver(name, where, probe=False) -> Entry | None``: an entry for a name that is not
    #: registered (the controllers' ``file.py:Class`` / ``module:Class``), or None if the name is
    #: not of that form; with ``probe`` only the form is checked, nothing is loaded
    resolver: Callable[..., Entry | None] | None = None
    #: what else a name may be, for messages (e.g. ``"FILE.py:Class or module:Class"``)
    also: str = ""

    @classmethod
    def of(cls, kind: str, entries: Iterable[Entry]) -> "Registry":
        reg = cls(kind)
        for e in entries:
            reg.register(e)
        return reg

    def register(self, entry: Entry) -> Entry:
        """Add ``entry``; a name already taken is refused."""
        if entry.name in self.entries:
            raise ConfigError(f"{self.kind} {entry.name!r} is registered already")
        self.entries[entry.name] = entry
        return entry

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.entries)

    def __contains__(self, name: object) -> bool:
        return name in self.entries

    def is_resolved(self, name: object) -> bool:
        """Whether ``name`` is not a registered name but one :attr:`resolver` takes."""
        return (isinstance(name, str) and name not in self.entries and self.resolver is not None
                and self.resolver(name, self.kind, probe=True) is not None)

    def __iter__(self) -> Iterator[Entry]:
        return iter(self.entries.values())

    def get(self, name: Any, where: str | None = None, *, extra: str = "") -> Entry:
        """The entry called ``name``; otherwise "``where`` must be one of ..., got ...".

        ``extra`` adds an alternative to the message (e.g. ``" or a CSV file"``).
        """
        if isinstance(name, str) and name in self.entries:
            return self.entries[name]
        where = where or self.kind
        if isinstance(name, str) and self.resolver is not None:
            entry = self.resolver(name, where)
            if entry is not None:
                return entry
        also = f" ({self.also})" if self.also and not extra else ""
        raise ConfigError(f"{where} must be one of {', '.join(self.entries)}{extra}, got {name!r}{also}")

    def choices_help(self) -> str:
        """``a | b | c``: the names, for help texts."""
        return " | ".join(self.entries)

    def flagged_options(self) -> dict[str, list[tuple[Entry, Option]]]:
        """``{flag: [(entry, option), ...]}`` of every option that has a command-line flag."""
        out: dict[str, list[tuple[Entry, Option]]] = {}
        for e in self:
            for o in e.options:
                if o.flag:
                    out.setdefault(o.flag, []).append((e, o))
        return out
