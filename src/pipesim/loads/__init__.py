"""Loads on the robot: the laws (:mod:`pipesim.loads.laws`: Eq. 60 and Eq. 14 drag, Eq. 59
disturbance) and their evaluation in the analytic plants and controllers
(:mod:`pipesim.loads.evaluate`). The MuJoCo plant applies the same laws through
:class:`pipesim.multibody.applied_loads.LoadApplier`."""

from pipesim.loads.evaluate import array_load_fn, load_terms, scalar_load_fn
from pipesim.loads.laws import (DISTURBANCE_NAMES, DISTURBANCES, DRAG_NAMES, DRAGS, Eq14Drag, Eq60Drag, Load, NoLoad,
                                SinDisturbance, check_loads, make_disturbance, make_drag)

__all__ = ["Load", "NoLoad", "Eq60Drag", "Eq14Drag", "SinDisturbance", "make_drag", "make_disturbance",
           "DRAGS", "DISTURBANCES", "DRAG_NAMES", "DISTURBANCE_NAMES", "check_loads", "load_terms", "scalar_load_fn", "array_load_fn"]
