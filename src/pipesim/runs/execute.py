"""Executing a :class:`~pipesim.runs.spec.RunSpec`: :func:`build_run` makes the plant, controller
and reference with the registries' factories, :func:`execute` runs them through
:func:`pipesim.simulate.simulate` and returns the :class:`~pipesim.simulate.Result`.

Before anything is built, :func:`check_run_size` refuses a run longer than :data:`MAX_STEPS`
control intervals (the recorded time series costs about :data:`BYTES_PER_STEP` of memory per
interval, by plant); ``max_steps`` raises the limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from pipesim.errors import ConfigError
from pipesim.runs.spec import RunSpec

__all__ = ["BuiltRun", "build_run", "execute", "check_run_size", "MAX_STEPS", "BYTES_PER_STEP"]

#: Default limit on the control intervals of one run (``t_end / control_dt``): 2e6 intervals are
#: 2000 s at the usual 1 ms, about 1.6 GB of recorded series on the analytic plant, 3.2 GB on
#: MuJoCo (:data:`BYTES_PER_STEP`).
MAX_STEPS = 2_000_000
#: Peak memory per recorded control interval [bytes] by plant: tracemalloc measured 795 B
#: (analytic SMC, 20 001 intervals) and 1584 B (MuJoCo SMC with its wheel, leg and stator
#: channels, 8 001 intervals) at the peak of the run; rounded up. A plant not listed counts as
#: the largest.
BYTES_PER_STEP = {"analytic": 800, "mujoco": 1600}


def _size(nbytes: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.0f} B"


def check_run_size(spec: RunSpec, max_steps: int = MAX_STEPS) -> int:
    """The run's number of control intervals, or a :class:`ConfigError` naming the limit.

    ``max_steps``: the limit (``pipesim run --max-steps``).
    """
    n = spec.n_steps
    per = BYTES_PER_STEP.get(spec.plant, max(BYTES_PER_STEP.values()))
    if not (math.isfinite(n) and n <= max_steps):
        raise ConfigError(
            f"run {spec.id!r} has {n:.3g} control intervals (t_end {spec.t_end:g} s / control_dt "
            f"{spec.control_dt:g} s; about {_size(n * per)} of memory at {per} B each on plant {spec.plant}), "
            f"beyond the limit of {max_steps} (about {_size(max_steps * per)}); raise it with "
            f"--max-steps N (pipesim run; Python: execute(..., max_steps=N)) or shorten the run")
    return int(round(n))


@dataclass
class BuiltRun:
    """The objects of one run, ready for :func:`pipesim.simulate.simulate`."""

    spec: RunSpec
    params: Any
    plant: Any
    controller: Any
    reference: Any
    simulate_kwargs: dict = field(default_factory=dict)


def build_params(spec: RunSpec):
    """The run's parameter set with its ``set`` overrides."""
    from pipesim.params import load_params, with_overrides

    p = load_params(spec.params)
    return with_overrides(p, spec.set) if spec.set else p


def build_loads(spec: RunSpec, params) -> list:
    """Drag and disturbance loads of the run (``none`` dropped)."""
    from pipesim.loads import make_disturbance, make_drag

    loads = [make_drag(spec.drag, params, flow_speed=spec.flow_speed, **spec.drag_options),
             make_disturbance(spec.disturbance, **spec.disturbance_options)]
    return [ld for ld in loads if ld.name != "none"]


def build_plant(spec: RunSpec, params=None, *, loads=None):
    """The run's plant from ``spec``; ``params`` defaults to :func:`build_params`, ``loads`` (the
    same objects a controller compensates) to :func:`build_loads`."""
    from pipesim.plants import make_plant

    params = build_params(spec) if params is None else params
    loads = build_loads(spec, params) if loads is None else loads
    return make_plant(spec.plant, params, model=spec.model, pipe=spec.pipe, loads=loads,
                      control_dt=spec.control_dt, gravity=spec.gravity, **dict(spec.plant_options))


def build_run(spec: RunSpec, results: Mapping[str, Any] | None = None, *, max_steps: int = MAX_STEPS) -> BuiltRun:
    """Plant, controller and reference of ``spec`` from the registries' factories.

    ``results`` maps earlier run ids to their :class:`~pipesim.simulate.Result` (needed by
    ``inputs_from`` runs: the recorded ``u`` is replayed, by default with zero-order hold,
    starting from the recorded initial state). A run longer than ``max_steps`` control
    intervals is refused first (:func:`check_run_size`), so every caller is covered.
    """
    from pipesim.controllers import make_controller
    from pipesim.controllers.openloop import OpenLoopReplay
    from pipesim.dynamics import make_model
    from pipesim.plants import make_plant
    from pipesim.references import make_reference

    if not isinstance(spec, RunSpec):
        raise ConfigError(f"build_run(spec=...) must be a RunSpec, got {type(spec).__name__}")
    check_run_size(spec, max_steps)
    params = build_params(spec)
    loads = build_loads(spec, params)
    pipe = spec.pipe
    plant = make_plant(spec.plant, params, model=spec.model, pipe=pipe, loads=loads,
                       control_dt=spec.control_dt, gravity=spec.gravity, **dict(spec.plant_options))
    reference = None if spec.reference == "none" else make_reference(spec.reference)
    x0 = None if spec.x0 is None else np.asarray(spec.x0, dtype=float)
    opts = dict(spec.controller_options)
    if spec.inputs_from:
        src = (results or {}).get(spec.inputs_from)
        if src is None:
            raise ConfigError(f"run {spec.id!r} replays the inputs of {spec.inputs_from!r}, which has no result")
        controller = OpenLoopReplay(src.t, src.u[:, 0], src.u[:, 1], source=f"run {spec.inputs_from}",
                                    **{"interpolation": "zoh", **opts})
        x0 = np.asarray(src.x[0], dtype=float) if x0 is None else x0
    elif spec.controller == "none":
        controller = make_controller("none", inputs=spec.inputs, **opts)
    else:
        # the controller's model knows the robot, not the pipe's deposits, beads or profile: it
        # sees the uniform pipe of the rotor ring's starting radius
        cpipe = pipe.at(params, params.ring_spacing) if pipe.features() else pipe
        # with contact patches on MuJoCo, the model's scrub law has the plant's own creep rate
        # (MuJoCo's soft torsional friction; see pipesim.dynamics.corrected)
        creep = getattr(plant, "scrub_velocity", math.inf)
        cmodel = make_model(spec.controller_model, params, pipe=cpipe, gravity=spec.gravity,
                            scrub_velocity=creep if math.isfinite(creep) else None)
        controller = make_controller(spec.controller, model=cmodel, loads=loads, compensate=spec.compensate,
                                     params=params, control_dt=spec.control_dt, **opts)
    kwargs = {"t_end": spec.t_end, "x0": x0, "torque_limits": spec.torque_limits,
              "alpha_margin": spec.alpha_margin, "hold": spec.hold}
    return BuiltRun(spec=spec, params=params, plant=plant, controller=controller, reference=reference,
                    simulate_kwargs=kwargs)


def execute(spec: RunSpec, *, results: Mapping[str, Any] | None = None, metadata: Mapping[str, Any] | None = None,
            max_steps: int = MAX_STEPS, wall_limit: float | None = None, progress: bool = False,
            step_budget: int | None = None, observers=()):
    """Build and run ``spec``; returns its :class:`~pipesim.simulate.Result`.

    Parameters
    ----------
    spec : RunSpec
    results : mapping of run id to Result
        Earlier results (for ``inputs_from`` runs).
    metadata : mapping
        Extra manifest entries (the command line, the scenario). The manifest always holds
        ``parameters``, ``run`` (``spec.as_dict()``, the resolved description that ran), ``run_key``
        and ``files`` (:meth:`RunSpec.files`: the path and SHA-256 of every file the run reads).
    max_steps : int
        Refuse runs of more control intervals (:func:`check_run_size`) before anything is built.
    wall_limit : float or None
        Stop the run (recorded as failed, cause ``"wall-time limit"``, rows so far kept) after
        that many seconds of wall time.
    progress : bool
        Show a progress bar over simulated time (tqdm, on stderr, once the run has taken 1 s).
    step_budget : int or None
        Stop the run (failed, cause ``"step budget"``) once the plant has done this much work
        (:func:`pipesim.simulate.simulate`): the machine-independent limit of studies and sweeps.
    observers : sequence of callables ``(t, plant)``
        Called at every control instant (video frames, viewers).

    Ctrl-C during the run returns the rows computed so far with status ``"interrupted"``.
    """
    from pipesim.simulate import simulate

    from pipesim.checks import check_bool, check_int, check_mapping

    if not isinstance(spec, RunSpec):
        raise ConfigError(f"execute(spec=...) must be a RunSpec, got {type(spec).__name__}")
    max_steps = check_int(max_steps, "execute(max_steps=...)", minimum=1)
    progress = check_bool(progress, "execute(progress=...)")
    if metadata is not None:
        metadata = check_mapping(metadata, "execute(metadata=...)")
    if results is not None:
        results = check_mapping(results, "execute(results=...)")
    check_run_size(spec, max_steps)
    if wall_limit is not None and not (isinstance(wall_limit, (int, float)) and wall_limit >= 0):
        raise ConfigError(f"wall_limit must be a number of seconds >= 0, got {wall_limit!r}")
    built = build_run(spec, results=results, max_steps=max_steps)
    meta = {"parameters": built.params.as_dict(), "run": spec.as_dict(), "run_key": spec.key(), "files": spec.files()}
    meta.update(metadata or {})
    return simulate(built.plant, built.controller, built.reference, metadata=meta, wall_limit=wall_limit,
                    progress=bool(progress), step_budget=step_budget, observers=observers, **built.simulate_kwargs)
