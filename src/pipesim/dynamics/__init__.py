"""Analytic models of the robot: the paper's (Eqs. 14-16 as printed) and the corrected one.

:data:`MODELS` is the registry of model names; :func:`make_model` builds one by name.
"""

from __future__ import annotations

from pipesim.checks import check_bool, check_instance
from pipesim.dynamics.base import AnalyticModel, axial_generalized_force
from pipesim.pipe import Pipe
from pipesim.dynamics.corrected import CorrectedModel
from pipesim.dynamics.paper import PaperModel
from pipesim.params import RobotParams
from pipesim.registry import Entry, Registry

__all__ = [
    "AnalyticModel", "CorrectedModel", "PaperModel", "make_model", "MODELS", "MODEL_NAMES",
    "axial_generalized_force",
]

#: Analytic model names and classes (no options).
MODELS = Registry.of("model", [
    Entry("corrected", CorrectedModel, "screw constraint kept nonholonomic, wheel spin inertia, Eq. 13 friction"),
    Entry("paper", PaperModel, "Eqs. 14-16 as printed in the paper"),
])
MODEL_NAMES = MODELS.names


def make_model(name: str, params: RobotParams, *, pipe: Pipe | str | float = "vertical",
               gravity: bool = True, scrub_velocity: float | None = None) -> AnalyticModel:
    """Build the analytic model called ``name`` (a name of :data:`MODELS`) in ``pipe``
    (a :class:`~pipesim.pipe.Pipe` or any spelling of :meth:`~pipesim.pipe.Pipe.parse`).
    ``scrub_velocity``: the corrected model's contact-patch creep rate [rad/s] (None: its default;
    the paper model, as printed, has no contact patches and ignores it)."""
    entry = MODELS.get(name, "model")
    check_instance(params, "make_model(params=...)", RobotParams, "a RobotParams (e.g. load_params('table1'))")
    gravity = check_bool(gravity, "make_model(gravity=...)")
    if scrub_velocity is not None and entry.factory is CorrectedModel:
        return CorrectedModel(params, pipe=pipe, gravity=gravity, scrub_velocity=scrub_velocity)
    return entry.factory(params, pipe=pipe, gravity=gravity)
