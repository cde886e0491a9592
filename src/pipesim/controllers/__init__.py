"""Controllers: feedback linearization, sliding mode, LQR and open-loop replay.

:func:`make_controller` builds one by name (``smc``, ``fl``, ``lqr``, ``none``) for the CLI and
scenarios; the classes can be used directly.
"""

from __future__ import annotations

from pipesim.errors import ConfigError
from pipesim.controllers.base import Controller, ModelBasedController
from pipesim.controllers.fl import FeedbackLinearization
from pipesim.controllers.lqr import TABLE2_LQR, LQRController, design_lqr, linearize
from pipesim.controllers.openloop import OpenLoopReplay
from pipesim.controllers.smc import TABLE2_SMC, SlidingModeController

__all__ = [
    "Controller", "ModelBasedController", "FeedbackLinearization", "SlidingModeController",
    "LQRController", "OpenLoopReplay", "design_lqr", "linearize", "make_controller",
    "CONTROLLER_NAMES", "TABLE2_LQR", "TABLE2_SMC",
]

CONTROLLER_NAMES = ("smc", "fl", "lqr", "none")


def make_controller(name: str, *, model=None, inputs=None, loads=(), compensate: bool = False,
                    **options) -> Controller:
    """Controller by name.

    Parameters
    ----------
    name : {"smc", "fl", "lqr", "none"}
    model : AnalyticModel
        Internal model (required for smc, fl, lqr).
    inputs : str or Path
        CSV file ``t,T_m,T_s`` (required for ``none``).
    loads, compensate
        Loads known to the controller and whether to compensate them (default off).
    **options
        Keyword options of the controller class (e.g. ``switching="sign"`` for smc,
        ``gains="table2"`` for lqr, ``interpolation="linear"`` for none).
    """
    if name == "none":
        if inputs is None:
            raise ConfigError("controller 'none' (open-loop replay) needs --inputs FILE.csv with columns t,T_m,T_s")
        return OpenLoopReplay.from_csv(inputs, **options)
    classes = {"smc": SlidingModeController, "fl": FeedbackLinearization, "lqr": LQRController}
    if name not in classes:
        raise ConfigError(f"controller must be one of {', '.join(CONTROLLER_NAMES)}, got {name!r}")
    if model is None:
        raise ConfigError(f"controller {name!r} needs an internal model")
    try:
        return classes[name](model, loads=loads, compensate=compensate, **options)
    except TypeError as exc:
        raise ConfigError(f"bad option for controller {name!r}: {exc}") from None
