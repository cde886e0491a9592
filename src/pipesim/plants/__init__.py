"""Plants: the analytic plant here; the MuJoCo plant (:mod:`pipesim.plants.mujoco_plant`) on demand.

:func:`make_plant` builds one by name. ``mujoco`` is a hard dependency; the MuJoCo plant module is
imported on first use only because importing ``mujoco`` costs about 0.25 s that analytic runs
do not need.
"""

from __future__ import annotations

from typing import Sequence

from pipesim.loads.laws import Load
from pipesim.errors import ConfigError
from pipesim.params import RobotParams
from pipesim.pipe import Pipe
from pipesim.plants.analytic import AnalyticPlant
from pipesim.plants.base import PLANT_CHANNELS, Plant

__all__ = ["Plant", "AnalyticPlant", "make_plant", "PLANT_NAMES", "PLANT_CHANNELS"]

PLANT_NAMES = ("analytic", "mujoco")


def make_plant(name: str, params: RobotParams, *, model: str = "corrected", pipe: Pipe | str | float = "vertical",
               loads: Sequence[Load] = (), control_dt: float = 1e-3, gravity: bool = True,
               **options) -> Plant:
    """Plant by name.

    Parameters
    ----------
    name : {"analytic", "mujoco"}
    params : RobotParams
    model : {"corrected", "paper"}
        Equations of the analytic plant (ignored by ``mujoco``).
    pipe : Pipe or any spelling of :meth:`pipesim.pipe.Pipe.parse`
        The pipe (default ``"vertical"``).
    gravity : bool
        Gravity switch.
    loads : sequence of Load
        Loads on the plant.
    control_dt : float
        Control interval [s].
    **options
        Further keyword options of the plant class (``integrator``, ``substeps`` for analytic;
        ``timestep`` for mujoco).
    """
    pipe = Pipe.parse(pipe)
    if name == "analytic":
        from pipesim.dynamics import make_model

        m = make_model(model, params, pipe=pipe, gravity=gravity)
        try:
            return AnalyticPlant(m, loads=loads, control_dt=control_dt, **options)
        except TypeError as exc:
            raise ConfigError(f"bad option for the analytic plant: {exc}") from None
    if name == "mujoco":
        from pipesim.plants.mujoco_plant import MujocoPlant

        try:
            return MujocoPlant(params, pipe=pipe, loads=list(loads), control_dt=control_dt, gravity=gravity,
                               **options)
        except TypeError as exc:
            raise ConfigError(f"bad option for the mujoco plant: {exc}") from None
    raise ConfigError(f"plant must be one of {', '.join(PLANT_NAMES)}, got {name!r}")
