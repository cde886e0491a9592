"""The pipe the robot runs in: one :class:`Pipe` description for every plant, model and file.

A pipe is straight along its axis (world z in the MuJoCo scenes) with an inclination above the
horizontal and an inner radius. ``radius = None`` means the robot's own ``R = b + r`` (the legs
at their nominal length), which is the only radius the analytic models can represent.

Accepted spellings (:meth:`Pipe.parse`): ``"vertical"``, ``"horizontal"``, an inclination in rad
(number or numeric string), a mapping with the keys of a TOML ``[pipe]`` table, a path to a TOML
file holding a ``[pipe]`` table, or a :class:`Pipe`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from pipesim.errors import ConfigError

__all__ = ["Pipe", "PIPE_INCLINATIONS", "PIPE_KEYS"]

#: Named inclinations [rad] above the horizontal.
PIPE_INCLINATIONS = {"vertical": math.pi / 2, "horizontal": 0.0}
#: Keys of a ``[pipe]`` table.
PIPE_KEYS = ("inclination", "radius")


@dataclass(frozen=True)
class Pipe:
    """A straight pipe.

    Attributes
    ----------
    inclination : float
        Angle of the axis above the horizontal [rad], in [-pi/2, pi/2]; pi/2 is the paper's
        vertical pipe (the robot climbs along +z against gravity).
    radius : float or None
        Inner radius [m]; None: the robot's ``R = b + r``.
    """

    inclination: float = math.pi / 2
    radius: float | None = None

    def __post_init__(self):
        inc = self.inclination
        if isinstance(inc, bool) or not isinstance(inc, (int, float)) or not math.isfinite(inc):
            raise ConfigError(f"pipe inclination must be a finite number of rad, got {inc!r}")
        if not -math.pi / 2 <= inc <= math.pi / 2:
            raise ConfigError(f"pipe inclination must lie in [-pi/2, pi/2] rad, got {inc!r}")
        object.__setattr__(self, "inclination", float(inc))
        r = self.radius
        if r is not None:
            if isinstance(r, bool) or not isinstance(r, (int, float)) or not (math.isfinite(r) and r > 0):
                raise ConfigError(f"pipe radius must be a finite number > 0 m, got {r!r}")
            object.__setattr__(self, "radius", float(r))

    @property
    def name(self) -> str:
        """``vertical``, ``horizontal`` or the inclination in rad as text (for labels and scenes)."""
        for nm, v in PIPE_INCLINATIONS.items():
            if self.inclination == v:
                return nm
        return f"{self.inclination:g}"

    def as_dict(self) -> dict[str, Any]:
        """The ``[pipe]`` table of this pipe (for manifests and TOML)."""
        return {"inclination": self.inclination, "radius": self.radius}

    @classmethod
    def parse(cls, value: Any, *, where: str = "pipe") -> "Pipe":
        """A :class:`Pipe` from any accepted spelling (see module docstring).

        ``where`` names the argument in error messages (e.g. ``"--pipe"``).
        """
        if isinstance(value, Pipe):
            return value
        if isinstance(value, bool):
            raise ConfigError(f"{where} must be 'vertical', 'horizontal', an inclination in rad, a [pipe] table "
                              f"or a TOML file, got {value!r}")
        if isinstance(value, (int, float)):
            return cls._make(where, inclination=value)
        if isinstance(value, Mapping):
            return cls.from_mapping(value, where=where)
        if isinstance(value, str):
            if value in PIPE_INCLINATIONS:
                return cls(inclination=PIPE_INCLINATIONS[value])
            try:
                inc = float(value)
            except ValueError:
                inc = None
            if inc is not None:
                return cls._make(where, inclination=inc)
            if value.endswith(".toml"):
                return cls.from_toml(value, where=where)
        raise ConfigError(f"{where} must be 'vertical', 'horizontal', an inclination in rad, a [pipe] table or a "
                          f"TOML file, got {value!r}")

    @classmethod
    def _make(cls, where: str, **kw) -> "Pipe":
        try:
            return cls(**kw)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, where: str = "pipe") -> "Pipe":
        """A pipe from the keys of a ``[pipe]`` table; unknown keys are refused."""
        for key in data:
            if key not in PIPE_KEYS:
                raise ConfigError(f"{where}: key {key!r} is unknown; [pipe] keys are: {', '.join(PIPE_KEYS)}")
        kw: dict[str, Any] = {}
        if "inclination" in data:
            inc = data["inclination"]
            if isinstance(inc, str):
                if inc not in PIPE_INCLINATIONS:
                    raise ConfigError(f"{where}: key 'inclination' must be 'vertical', 'horizontal' or a number "
                                      f"of rad, got {inc!r}")
                inc = PIPE_INCLINATIONS[inc]
            kw["inclination"] = inc
        if "radius" in data:
            kw["radius"] = data["radius"]
        return cls._make(where, **kw)

    @classmethod
    def from_toml(cls, path: str, *, where: str = "pipe") -> "Pipe":
        """A pipe from the ``[pipe]`` table of a TOML file."""
        import tomllib
        from pathlib import Path

        p = Path(path)
        try:
            data = tomllib.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ConfigError(f"{where}: no such file {path!r}") from None
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise ConfigError(f"{where}: cannot read {path!r} as TOML: {exc}") from None
        table = data.get("pipe")
        if not isinstance(table, dict):
            raise ConfigError(f"{where}: {path!r} has no [pipe] table")
        return cls.from_mapping(table, where=f"{where} ({path})")
