"""Validation steps: the computations of a study that are not one scenario run, recorded like runs.

A scenario lists them in ``[[validation]]`` tables (``id``, ``step``, ``base``, optional ``t_end``
and ``quick``; see :class:`~pipesim.study.scenarios.ValidationSpec`). ``pipesim reproduce``
executes each one after the scenario's runs and saves every result it returns like a run
(``results.csv``, ``.mat``, manifest) under ``<scenario>/validation/<id>_<part>/``; the claims
read them from the study like any run. Each step returns one
:class:`~pipesim.simulate.Result` per part, named ``<id>_<part>``.

Steps (:data:`STEPS`):

``steered_comparison`` (parts ``mujoco``, ``paper``, ``corrected``)
    The same open-loop ``T_m`` profile (:func:`~pipesim.study.validation.profile_motor_torque`)
    on the MuJoCo plant and on the analytic plant of each model, with ``alpha`` driven along
    :func:`~pipesim.study.validation.profile_alpha_ref` by one steering law
    (:class:`~pipesim.controllers.steering.SteeringHold`) evaluated on each plant's own state: on
    MuJoCo with the corrected model's terms, on an analytic plant with its own model's terms.
    No loads, from ``x0 = (0, 2 rad/s, alpha_ref(0), 0)``. The steering equation is open-loop
    unstable, so an open-loop replay would measure that instability, not the model: this is the
    like-for-like comparison of the plants (the same as
    :func:`~pipesim.study.validation.dynamics_comparison`, recorded as runs).
``inverse_dynamics`` (parts ``paper``, ``corrected``)
    The inputs ``(T_m, T_s)`` that make each model follow the base run's reference exactly
    with no loads (Fig. 6), at 701 instants over ``[0, t_end]``. The result's ``x`` is the
    reference itself, ``u`` the inputs, ``z``, ``z_dot`` the reference's axial motion.

``obstacle_bypass``, ``obstacle_bypass_stator`` (parts ``fixed_smc``, ``planned_smc``, ``planned_fl``)
    A fixed-pitch robot against the planned pitch past wall deposits: see :mod:`pipesim.study.bypass`.

The plants are imported when a step runs (the scenarios validate step names against
:data:`STEPS` when they load).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from pipesim.study.kinds import Kind, kind_function

__all__ = ["StepKind", "STEPS", "STEP_NAMES", "run_step", "steered_comparison", "inverse_dynamics"]


@dataclass(frozen=True)
class StepKind(Kind):
    """One kind of validation step: name, function (``module:function``), description, result parts."""

    parts: tuple[str, ...]


STEPS: dict[str, StepKind] = {k.name: k for k in (
    StepKind("steered_comparison", "pipesim.study.steps:steered_comparison",
             "one T_m profile and one steering law on MuJoCo and on each analytic model",
             ("mujoco", "paper", "corrected")),
    StepKind("inverse_dynamics", "pipesim.study.steps:inverse_dynamics",
             "inverse-dynamics inputs along the reference, paper and corrected models", ("paper", "corrected")),
    StepKind("obstacle_bypass", "pipesim.study.bypass:obstacle_bypass",
             "fixed pitch (SMC) against the planned pitch (SMC, FL) past five deposits off the stator lines",
             ("fixed_smc", "planned_smc", "planned_fl")),
    StepKind("obstacle_bypass_stator", "pipesim.study.bypass:obstacle_bypass_stator",
             "the same with a sixth deposit on a stator line (planned rotor, the stator wheel climbs)",
             ("fixed_smc", "planned_smc", "planned_fl")),
)}
STEP_NAMES: tuple[str, ...] = tuple(STEPS)

#: Initial rotor speed of the steered comparison [rad/s].
STEERED_PHI_DOT0 = 2.0
#: Instants of the inverse-dynamics step (701: 5 ms apart over the MATLAB study's 3.5 s).
INVERSE_DYNAMICS_SAMPLES = 701


def _params(base):
    from pipesim.runs.execute import build_params

    return build_params(base)


def steered_comparison(base, t_end: float, *, wall_limit: float | None = None, step_budget: int | None = None,
                       metadata: Mapping | None = None) -> dict[str, object]:
    """Parts ``mujoco``, ``paper``, ``corrected`` (see module docstring); ``base`` gives params, pipe, gravity, dt."""
    from pipesim.dynamics import make_model
    from pipesim.plants import make_plant
    from pipesim.runs.execute import build_plant
    from pipesim.simulate import simulate
    from pipesim.study.validation import ProfileAlphaReference, profile_alpha_ref, profile_steering

    params = _params(base)
    cm = make_model("corrected", params, pipe=base.pipe, gravity=base.gravity)
    x0 = np.array([0.0, STEERED_PHI_DOT0, profile_alpha_ref(0.0), 0.0])
    out = {}
    for part in STEPS["steered_comparison"].parts:
        if part == "mujoco":   # the base run's MuJoCo plant without its loads or plant options
            plant_spec = dataclasses.replace(
                base, id=part, label="steered comparison: the T_m profile and one steering law", controller="steer",
                drag="none", disturbance="none", plant_options={})
            plant = build_plant(plant_spec, params)
            steering_model = cm
        else:
            plant = make_plant("analytic", params, model=part, pipe=base.pipe, gravity=base.gravity,
                               control_dt=base.control_dt)
            steering_model = plant.model
        meta = dict(metadata or {}, part=part)
        if part == "mujoco":   # the plant it ran on, for pipesim video RUN_DIR
            meta["plant_run"] = plant_spec.as_dict()
        out[part] = simulate(plant, profile_steering(cm, steering_model), ProfileAlphaReference(), t_end=t_end,
                             wall_limit=wall_limit,
                             step_budget=step_budget, x0=x0, alpha_margin=base.alpha_margin, metadata=meta)
    return out


def inverse_dynamics(base, t_end: float, *, wall_limit: float | None = None, step_budget: int | None = None,
                     metadata: Mapping | None = None) -> dict[str, object]:
    """Parts ``paper``, ``corrected`` (see module docstring); ``base`` gives params, reference, pipe, gravity."""
    from pipesim.pipe import Pipe
    from pipesim.references import make_reference
    from pipesim.simulate import Result
    from pipesim.study import analysis

    params = _params(base)
    pipe = Pipe.parse(base.pipe)
    ref = make_reference(base.reference)
    t = np.linspace(0.0, t_end, INVERSE_DYNAMICS_SAMPLES)
    r = ref.sample(t)
    zd, z = analysis.reference_axial(r, t, pipe.radius_for(params))
    out = {}
    for part in STEPS["inverse_dynamics"].parts:
        t0 = time.perf_counter()
        u = analysis.inverse_dynamics_inputs(params, part, ref, t, pipe=base.pipe, gravity=base.gravity)
        bad = np.nonzero(~np.all(np.isfinite(u), axis=1))[0]
        n = int(bad[0]) if bad.size else len(t)
        failed = n < len(t)
        manifest = {"parameters": params.as_dict(), "reference": ref.describe(), "gravity": base.gravity,
                    "plant": {"plant": "inverse dynamics", "model": part, "pipe": pipe.as_dict(),
                              "seated": pipe.seated_summary(params)},
                    **dict(metadata or {}), "part": part}
        out[part] = Result(
            t=t[:n].copy(), x=r[:n][:, [0, 1, 3, 4]].copy(), u=u[:n].copy(), ref=r[:n].copy(),
            channels={"z": z[:n].copy(), "z_dot": zd[:n].copy(), "drag_force": np.zeros(n)},
            status="failed" if failed else "ok", failure_time=float(t[n]) if failed else None,
            failure_cause="non-finite inverse dynamics" if failed else "",
            failure_message=f"the {part} model's inverse dynamics is not finite at t = {t[n]:.6g} s" if failed else "",
            wall_time=time.perf_counter() - t0, manifest=manifest)
    return out


def _function(name: str) -> Callable:
    return kind_function(STEPS, name, "validation step")


def run_step(spec, scenario, *, wall_limit: float | None = None, step_budget: int | None = None) -> dict[str, object]:
    """Execute validation step ``spec`` of ``scenario``; returns ``{"<id>_<part>": Result}`` in part order.

    ``wall_limit`` [s] (a safety net) and ``step_budget`` (simulated work, see
    :func:`pipesim.simulate.simulate`) apply to each closed-loop part (recorded as failed).
    """
    base = scenario.run(spec.base)
    meta = {"scenario": scenario.name, "validation": {"id": spec.id, "step": spec.step, "base": spec.base,
                                                      "t_end": spec.t_end},
            "base_run_key": base.key(),      # what the step's results depend on (reproduce --resume),
            "step_budget": None if step_budget is None else int(step_budget)}      # with the budget
    parts = _function(spec.step)(base, spec.t_end, wall_limit=wall_limit, step_budget=step_budget, metadata=meta)
    return {f"{spec.id}_{part}": parts[part] for part in STEPS[spec.step].parts}
