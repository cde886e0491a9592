"""Controllers: feedback linearization, sliding mode, LQR, steering hold and open-loop replay.

:data:`CONTROLLERS` is the registry of controller names, factories and options;
:func:`make_controller` builds one by name for the CLI, run descriptions and scripts. The
classes can be used directly. Adding a controller: its module and one :class:`Entry` below.
A user's class is named ``FILE.py:Class`` or ``module:Class`` and resolved into an entry by
:mod:`pipesim.controllers.user` (the registry's resolver), so it runs like the built-in ones.
"""

from __future__ import annotations

from pipesim.checks import check_bool, check_instance
from pipesim.controllers.base import Controller, ModelBasedController
from pipesim.controllers.fl import FeedbackLinearization
from pipesim.controllers.lqr import (DEFAULT_ACCEL_SCALE, DEFAULT_OPERATING_POINT, DEFAULT_STATE_SCALE, FEEDFORWARDS,
                                     GAIN_SOURCES, TABLE2_LQR, LQRController, design_lqr, linearize)
from pipesim.controllers.openloop import INTERPOLATIONS, OpenLoopReplay
from pipesim.controllers.smc import SWITCHING_FUNCTIONS, TABLE2_SMC, SlidingModeController
from pipesim.controllers.steering import DEFAULT_STEERING_OMEGA, SteeringHold
from pipesim.controllers.user import UserController, is_user_spec, resolve_user_controller
from pipesim.dynamics.base import AnalyticModel
from pipesim.errors import ConfigError
from pipesim.loads.laws import check_loads
from pipesim.registry import Entry, Option, Registry

__all__ = [
    "Controller", "ModelBasedController", "FeedbackLinearization", "SlidingModeController",
    "LQRController", "SteeringHold", "OpenLoopReplay", "design_lqr", "linearize", "make_controller",
    "CONTROLLERS", "CONTROLLER_NAMES", "model_based", "TABLE2_LQR", "TABLE2_SMC", "UserController",
    "is_user_spec",
]


def model_based(cls):
    """Registry factory of a controller class ``cls(model, *, loads, compensate, **options)``.

    Every controller factory is called as ``factory(model=, inputs=, loads=, compensate=, name=,
    params=, control_dt=, **options)``; this one checks the internal model and passes the loads,
    the compensation flag and the options to the class.
    """
    def factory(*, model=None, inputs=None, loads=(), compensate=False, name="", params=None, control_dt=None,
                **options):
        if model is None:
            raise ConfigError(f"controller {name!r} needs an internal model (make_controller(..., "
                              "model=make_model('corrected', params)))")
        check_instance(model, "make_controller(model=...)", AnalyticModel,
                       "an analytic model (e.g. make_model('corrected', params))")
        return cls(model, loads=loads, compensate=compensate, **options)
    return factory


def _replay(*, model=None, inputs=None, loads=(), compensate=False, name="", params=None, control_dt=None,
            **options):
    if inputs is None:
        raise ConfigError("controller 'none' (open-loop replay) needs --inputs FILE.csv with columns t,T_m,T_s")
    return OpenLoopReplay.from_csv(inputs, **options)


#: Controller names, factories and options (``controller_options`` of a run).
CONTROLLERS = Registry.of("controller", [
    Entry("smc", model_based(SlidingModeController), "sliding mode control, Eqs. 40-46", (
        Option("switching", "choice", "tanh", "switching function", choices=SWITCHING_FUNCTIONS, flag="--switching"),
        Option("boundary_layer", "pair", 0.1, "boundary layer Phi [rad/s]", flag="--boundary-layer"),
        Option("c", "pair", TABLE2_SMC["c"], "sliding-surface slopes c [1/s] (Table 2)"),
        Option("eta", "pair", TABLE2_SMC["eta"], "reaching gains eta [rad/s^2] (Table 2)"),
    )),
    Entry("fl", model_based(FeedbackLinearization), "feedback linearisation, Eqs. 26-27", (
        Option("kp", "pair", 400.0, "proportional gains [1/s^2]"),
        Option("kd", "pair", 40.0, "derivative gains [1/s]"),
    )),
    Entry("lqr", model_based(LQRController), "LQR about a linearisation, with inverse-dynamics feedforward", (
        Option("gains", "choice_or_matrix", "continuous", "gain source (table2: the paper's Table 2)",
               choices=GAIN_SOURCES, shape=(2, 4), flag="--lqr-gains"),
        Option("feedforward", "choice", "inverse", "feedforward", choices=FEEDFORWARDS, flag="--feedforward"),
        Option("operating_point", "vector", DEFAULT_OPERATING_POINT, "linearisation state (phi, phi', alpha, alpha')",
               size=4),
        Option("state_scale", "vector", DEFAULT_STATE_SCALE, "Bryson scales of the state errors", size=4),
        Option("accel_scale", "vector", DEFAULT_ACCEL_SCALE, "Bryson scales of the accelerations", size=2),
        Option("Q", "vector", None, "diagonal of Q on the state errors (replaces Bryson's from state_scale)", size=4),
        Option("R", "vector", None, "diagonal of R on (T_m, T_s) [1/(N m)^2] (replaces Bryson's from accel_scale)",
               size=2),
        Option("control_dt", "positive", 1e-3, "control interval of the discrete design [s] (a run sets its own)"),
        Option("gains_from", "file", None, "an .npz with a 2x4 array K, e.g. the lqr.npz of pipesim linearize "
               "--lqr (the LQR designed on the MuJoCo plant's linearisation); replaces gains"),
    )),
    Entry("steer", model_based(SteeringHold), "steering hold of the validation runs: T_s takes alpha to "
          "the reference's alpha_d, T_m constant", (
        Option("omega", "positive", DEFAULT_STEERING_OMEGA, "double pole of the steering error [rad/s]",
               flag="--steer-omega"),
        Option("motor_torque", "number", 0.0, "constant motor torque T_m [N m]", flag="--motor-torque"),
        Option("feedforward", "bool", False, "add the reference's alpha_d'' + 2 omega alpha_d'"),
    )),
    Entry("none", _replay, "open-loop replay of recorded inputs t,T_m,T_s", (
        Option("interpolation", "choice", "zoh", "between input samples", choices=INTERPOLATIONS,
               flag="--interpolation"),
    )),
])
CONTROLLERS.resolver = resolve_user_controller
CONTROLLERS.also = "or your own controller class: FILE.py:Class | module:Class"
CONTROLLER_NAMES = CONTROLLERS.names


def make_controller(name: str, *, model=None, inputs=None, loads=(), compensate: bool = False,
                    params=None, control_dt: float | None = None, **options) -> Controller:
    """Controller by name (see :data:`CONTROLLERS`).

    Parameters
    ----------
    name : str
        A name of :data:`CONTROLLERS` (``smc``, ``fl``, ``lqr``, ``steer``, ``none``), or a user's
        class ``FILE.py:Class`` / ``module:Class`` (:mod:`pipesim.controllers.user`).
    model : AnalyticModel
        Internal model (required by the model-based controllers), e.g. ``make_model("corrected", params)``.
    inputs : str or Path
        CSV file ``t,T_m,T_s`` (required for ``none``).
    loads, compensate
        Loads known to the controller and whether to compensate them (default off).
    params, control_dt
        The run's parameter set and control interval [s], for a user's class that declares them.
    **options
        Options of the controller (the entry's :attr:`~pipesim.registry.Entry.options`, e.g.
        ``switching="sign"`` for smc, ``gains="table2"`` for lqr, ``interpolation="linear"`` for none).
    """
    entry = CONTROLLERS.get(name, "controller")
    compensate = check_bool(compensate, "make_controller(compensate=...)")
    loads = check_loads(loads, "make_controller(loads=...)")
    options = entry.check_options(options, f"make_controller({name!r})")
    context = {"params": params}
    if entry.option("control_dt") is not None:      # an entry with its own design interval (lqr)
        if control_dt is not None:
            options.setdefault("control_dt", control_dt)
    else:
        context["control_dt"] = control_dt
    return entry.factory(model=model, inputs=inputs, loads=loads, compensate=compensate, name=name, **context,
                         **options)
