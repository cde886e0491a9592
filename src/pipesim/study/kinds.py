"""Named kinds whose function is given by import path and imported only when it is used.

The figure kinds (:data:`pipesim.study.figure_registry.FIGURES`) and the validation steps
(:data:`pipesim.study.steps.STEPS`) are tables of :class:`Kind`: a scenario's names are checked
against them when it loads, and a kind's module (matplotlib, MuJoCo, ...) is imported only when
:func:`kind_function` is asked for its function.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from pipesim.errors import ConfigError

__all__ = ["Kind", "kind_function"]


@dataclass(frozen=True)
class Kind:
    """A name, the import path ``"package.module:function"`` of its function, and one line of description."""

    name: str
    function: str
    description: str


def kind_function(kinds: Mapping[str, Kind], name: Any, what: str) -> Callable:
    """The function of ``kinds[name]`` (its module imported now); an unknown ``name`` is refused:
    "``what`` must be one of ..., got ..."."""
    kind = kinds.get(name)
    if kind is None:
        raise ConfigError(f"{what} must be one of {', '.join(kinds)}, got {name!r}")
    module, _, attr = kind.function.partition(":")
    return getattr(importlib.import_module(module), attr)
