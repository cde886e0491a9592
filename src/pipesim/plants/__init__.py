"""Plants: the analytic plant here; the MuJoCo plant (:mod:`pipesim.plants.mujoco_plant`) on demand.

:data:`PLANTS` is the registry of plant names, their options and factories; :func:`make_plant`
builds one by name. ``mujoco`` is a hard dependency; the MuJoCo plant module is imported on first
use only because importing ``mujoco`` costs about 0.25 s that analytic runs do not need.
"""

from __future__ import annotations

from typing import Sequence

from pipesim.checks import check_bool, check_instance, check_number
from pipesim.loads.laws import Load, check_loads
from pipesim.params import RobotParams
from pipesim.pipe import Pipe
from pipesim.plants.analytic import INTEGRATORS, AnalyticPlant
from pipesim.plants.base import PLANT_CHANNELS, Plant
from pipesim.registry import Entry, Option, Registry

__all__ = ["Plant", "AnalyticPlant", "make_plant", "PLANTS", "PLANT_NAMES", "PLANT_CHANNELS"]


def _analytic(params, *, model, pipe, loads, control_dt, gravity, **options):
    import dataclasses

    from pipesim.dynamics import make_model

    if pipe.radius_profile:
        plant = AnalyticPlant.in_profile(model, params, pipe, gravity=gravity, loads=loads, control_dt=control_dt,
                                         **options)
    else:
        if pipe.friction_zones:   # the equations see the pipe without them; the plant checks them
            pipe.refuse_features("the analytic plant", "a straight pipe, a radius profile and friction zones "
                                 "(no wall geometry)", allowed=("friction_zones",))
        plain = dataclasses.replace(pipe, friction_zones=())
        plant = AnalyticPlant(make_model(model, params, pipe=plain, gravity=gravity), loads=loads,
                              control_dt=control_dt, **options)
    plant.set_friction_zones(pipe)
    return plant


def _mujoco(params, *, model, pipe, loads, control_dt, gravity, **options):
    from pipesim.plants.mujoco_plant import MujocoPlant

    return MujocoPlant(params, pipe=pipe, loads=list(loads), control_dt=control_dt, gravity=gravity, **options)


#: Plant names, factories and options (``plant_options`` of a run).
PLANTS = Registry.of("plant", [
    Entry("analytic", _analytic, "the analytic model's equations integrated (corrected or paper, see --model)", (
        Option("integrator", "choice", None, "integration method (default rk4 on the corrected model, LSODA on the paper's)",
               choices=INTEGRATORS, flag="--integrator"),
        Option("substeps", "int", None, "RK4 steps per control interval (default ceil(control_dt / 0.25 ms), "
               "more where the stiff friction laws need h lambda <= 2: 7 on Table 1, 6 on Table 3 at 1 kHz)"),
        Option("rtol", "positive", 1e-9, "relative tolerance of the solve_ivp integrators"),
        Option("atol", "positive", 1e-11, "absolute tolerance of the solve_ivp integrators"),
        Option("alpha_limit", "positive", "pi/2 - 1e-3", "|alpha| [rad] at which the run stops as singular"),
    )),
    # choices as checked by MujocoPlant (written here so that the registry needs no MuJoCo import)
    Entry("mujoco", _mujoco, "the multibody robot in a MuJoCo pipe", (
        Option("timestep", "positive", 5e-4, "physics step [s]; control_dt must be a whole number of them"),
        Option("wall_update", "choice", "auto", "how the wheels' wall geometry follows the legs",
               choices=("auto", "native", "step", "interval")),
        Option("wall_normal", "choice", "leg", "wall normal along the leg or the pipe radius",
               choices=("leg", "pipe")),
        Option("load_update", "choice", "interval", "loads evaluated every control interval or physics step",
               choices=("interval", "step")),
        Option("axle_friction_law", "choice", "dry", "Eq. 13 axle friction: dry or regularized",
               choices=("dry", "regularized")),
        Option("actuator_limits", "vector", None, "MJCF actuator force ranges |T_m|, |T_s| [N m]", size=2),
        Option("check_failures", "bool", True, "stop the run on lost wall contact or slip"),
        Option("lost_wall_fraction", "positive", 0.05, "normal force fraction below which a wheel has lost the wall"),
        Option("slip_abs", "positive", 0.005, "absolute slip speed threshold [m/s]"),
        Option("slip_rel", "positive", 0.10, "relative slip threshold"),
        Option("slip_time", "positive", 0.02, "time a slip must last to stop the run [s]"),
        Option("settle_time", "positive", 0.03, "duration of the leg settling at each reset [s]"),
        Option("whirl_seed", "number", None, "the stator's offset from the axis [m] each run starts from (0: on it; "
               "default: the settle's residue, 15-47 nm); vertical pipe or no gravity"),
        Option("contact", "object", None, "pipesim.multibody.mjcf.ContactSettings (Python only)"),
        Option("impratio", "positive", None, "MuJoCo's friction-to-normal impedance ratio (default 100; "
               "1e4 holds a robot still: creep < 0.04 mm/s at alpha <= 1.2)"),
        Option("whirl_amplitude", "positive", None, "stator offset-and-tilt amplitude [m] beyond which a "
               "growing whirl is the cause 'unstable' (default 4 % of F_N / k)"),
        Option("stop_on", "value", [], "event kinds that end the run where first reached: deposit_contact, "
               "bead_contact, leg_travel, stuck (list, or comma-separated)", flag="--stop-on"),
        Option("stuck_speed", "positive", 1e-3, "|z_dot| [m/s] below which the robot is stuck (with T_m at "
               "its limit)"),
        Option("stuck_time", "positive", 0.5, "time [s] the robot must stay below stuck_speed with T_m at its "
               "limit for a stuck event"),
        Option("wall_tilt", "bool", True, "tilt the wall planes by the radius profile's cone angle"),
    )),
])
PLANT_NAMES = PLANTS.names


def make_plant(name: str, params: RobotParams, *, model: str = "corrected", pipe: Pipe | str | float = "vertical",
               loads: Sequence[Load] = (), control_dt: float = 1e-3, gravity: bool = True,
               **options) -> Plant:
    """Plant by name (see :data:`PLANTS`).

    Parameters
    ----------
    name : str
        A name of :data:`PLANTS` (``"analytic"``, ``"mujoco"``).
    params : RobotParams
        E.g. ``load_params("table3")``.
    model : str
        Equations of the analytic plant (a name of :data:`pipesim.dynamics.MODELS`; ignored by ``mujoco``).
    pipe : Pipe or any spelling of :meth:`pipesim.pipe.Pipe.parse`
        The pipe (default ``"vertical"``).
    loads : sequence of Load
        Loads on the plant (:func:`pipesim.loads.make_drag`, :func:`pipesim.loads.make_disturbance`).
    control_dt : float
        Control interval [s].
    gravity : bool
        Gravity on or off.
    **options
        Options of the plant (:attr:`Entry.options` of ``PLANTS[name]``), e.g. ``integrator``.
    """
    entry = PLANTS.get(name, "plant")
    check_instance(params, "make_plant(params=...)", RobotParams, "a RobotParams (e.g. load_params('table3'))")
    from pipesim.dynamics import MODELS

    MODELS.get(model, "model")
    gravity = check_bool(gravity, "make_plant(gravity=...)")
    control_dt = check_number(control_dt, "make_plant(control_dt=...)", positive=True)
    loads = check_loads(loads, "make_plant(loads=...)")
    options = entry.check_options(options, f"make_plant({name!r})")
    pipe = Pipe.parse(pipe, where="make_plant(pipe=...)")
    return entry.factory(params, model=model, pipe=pipe, loads=loads, control_dt=control_dt, gravity=gravity,
                         **options)

