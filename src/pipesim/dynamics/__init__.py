"""Analytic models of the robot: the paper's (Eqs. 14-16 as printed) and the corrected one."""

from __future__ import annotations

from pipesim.errors import ConfigError
from pipesim.params import RobotParams
from pipesim.pipe import Pipe
from pipesim.dynamics.base import AnalyticModel, axial_generalized_force
from pipesim.dynamics.corrected import CorrectedModel
from pipesim.dynamics.paper import PaperModel

__all__ = [
    "AnalyticModel", "CorrectedModel", "PaperModel", "make_model", "MODEL_NAMES",
    "axial_generalized_force",
]

MODEL_NAMES = ("corrected", "paper")


def make_model(name: str, params: RobotParams, *, pipe: Pipe | str | float = "vertical",
               gravity: bool = True) -> AnalyticModel:
    """Build the analytic model called ``name`` (``"corrected"`` or ``"paper"``) in ``pipe``
    (a :class:`~pipesim.pipe.Pipe` or any spelling of :meth:`~pipesim.pipe.Pipe.parse`)."""
    if name == "corrected":
        return CorrectedModel(params, pipe=pipe, gravity=gravity)
    if name == "paper":
        return PaperModel(params, pipe=pipe, gravity=gravity)
    raise ConfigError(f"model must be one of {', '.join(MODEL_NAMES)}, got {name!r}")
