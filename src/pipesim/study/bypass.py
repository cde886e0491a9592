"""The obstacle-bypass study: a fixed-pitch screw robot against the planned pitch, past wall deposits.

Two validation steps (:mod:`pipesim.study.steps`), each on the base run's parameters, drag, flow,
gravity, control interval and plant (the scenario ``obstacle_bypass``: Table 3, vertical pipe,
Eq. 60 drag at 4 m/s, MuJoCo), from ``z = 0`` to :data:`Z_GOAL`:

``obstacle_bypass`` (pipe ``data/pipes/obstacle_bypass.toml``: five deposits on the rotor-wheel
helices of the fixed pitch, none on a stator line) and ``obstacle_bypass_stator`` (the same and
a sixth deposit on stator wheel 1's line; the planner refuses it with ``stator="refuse"``, so the
planned runs use ``stator="climb"``: the rotor wheels avoid every deposit, stator wheel 1 must
climb the sixth). Parts:

``fixed_smc``    SMC along :func:`~pipesim.planning.planner.fixed_pitch_reference` (alpha held
                 at :data:`FIXED_ALPHA`: the "traditional" screw robot), timed by the same bounds.
``planned_smc``  SMC along :func:`~pipesim.planning.plan_pitch` with :data:`PLAN_OPTIONS`.
``planned_fl``   FL along the same planned reference.

Each part runs to the last whole control interval of its reference (or the step's ``t_end`` if shorter: the quick form).
The plant gets the pipe with its deposits when it represents them; a plant that refuses them runs
in the same pipe without deposits, and its manifest says so (``bypass.deposits_in_plant``): the
contacts are then the geometric overlaps of the recorded wheel paths with the deposits.

Outcomes (:func:`outcomes`, in each result's manifest under ``bypass``): the smallest clearance
of each wheel set from the **recorded** paths (rotor wheels at ``phi + 2 pi k / 3``, ring
``ring_spacing`` ahead of the recorded ``z``; the independent check's measure), the planned
clearance (the reference's check), the wheel-deposit pairs that overlap, the plant's events
(deposit contacts with peak forces, climbs, stuck) when it records them, the time stuck
(``|z_dot| < 1 mm/s`` between the first motion and the goal), tracking errors, time to goal
(``z >= Z_GOAL - 1 mm``), and the motors' energy ``int |T_m phi_dot| + |T_s alpha_dot| dt``.
"""

from __future__ import annotations

import dataclasses
import math
from importlib import resources
from typing import Mapping

import numpy as np

from pipesim.errors import ConfigError

__all__ = ["Z_GOAL", "FIXED_ALPHA", "PLAN_OPTIONS", "PARTS", "bypass_pipe", "bypass_references", "outcomes",
           "deposit_contacts",
           "obstacle_bypass", "obstacle_bypass_stator"]

#: Goal of the stator origin [m] (the robot starts at z = 0).
Z_GOAL = 0.4
#: Pitch of the fixed-pitch robot [rad] (the deposits sit on its rotor-wheel helices).
FIXED_ALPHA = 0.5
#: The planner's options of the study (SI, rad): the bounds of :data:`pipesim.planning.PLAN_DEFAULTS`
#: with |alpha| in [0.2, 0.9] rad (tan 0.2 = 0.2: below it the climb is slow; 0.9 keeps the
#: climbing torque near the fixed pitch's).
PLAN_OPTIONS = {"alpha_min": 0.2, "alpha_max": 0.9, "clearance": 0.003}
#: Result parts of each step.
PARTS = ("fixed_smc", "planned_smc", "planned_fl")
#: |z_dot| below which the robot counts as stuck [m/s].
STUCK_SPEED = 1e-3
_PIPES = {"obstacle_bypass": "obstacle_bypass.toml", "obstacle_bypass_stator": "obstacle_bypass_stator.toml"}


def bypass_pipe(step: str):
    """The shipped pipe of ``step`` (``obstacle_bypass`` or ``obstacle_bypass_stator``)."""
    from pipesim.pipe import Pipe

    if step not in _PIPES:
        raise ConfigError(f"bypass step must be one of {', '.join(_PIPES)}, got {step!r}")
    return Pipe.from_toml(str(resources.files("pipesim") / "data" / "pipes" / _PIPES[step]))


def bypass_references(params, pipe, *, stator: str = "refuse"):
    """``(fixed, planned)``: the fixed-pitch reference and the planned one (their checks included)."""
    from pipesim.planning import plan_pitch
    from pipesim.planning.planner import fixed_pitch_reference

    fixed = fixed_pitch_reference(params, pipe, 0.0, Z_GOAL, FIXED_ALPHA)
    planned = plan_pitch(params, pipe, 0.0, Z_GOAL, stator=stator, **PLAN_OPTIONS)
    return fixed, planned


def _plant(base, params, pipe, loads):
    """``(plant, deposits_in_plant, why_not, plant_spec)``: the base run's plant in ``pipe``, or in
    ``pipe`` without its deposits if the plant refuses them, built from ``plant_spec`` (the base
    run's description with that pipe: what ``pipesim video RUN_DIR`` rebuilds the plant from)."""
    from pipesim.runs.execute import build_plant

    spec = dataclasses.replace(base, pipe=pipe)
    try:
        return build_plant(spec, params, loads=loads), True, "", spec
    except ConfigError as exc:
        if "deposit" not in str(exc):
            raise
        spec = dataclasses.replace(base, pipe=dataclasses.replace(pipe, deposits=()))
        return build_plant(spec, params, loads=loads), False, " ".join(str(exc).split()), spec


def outcomes(result, params, pipe, reference, *, deposits_in_plant: bool) -> dict:
    """The study's measures of one run (see the module docstring); JSON-ready."""
    from pipesim.planning import recorded_clearance

    wc = recorded_clearance(result, params, pipe)
    t = np.asarray(result.t)
    z = np.asarray(result.channels["z"])
    zd = np.asarray(result.channels.get("z_dot", np.gradient(z, t) if t.size > 1 else np.zeros_like(z)))
    reached = np.nonzero(z >= Z_GOAL - 1e-3)[0]
    t_goal = float(t[reached[0]]) if reached.size else math.nan
    moving = np.nonzero(np.abs(zd) >= STUCK_SPEED)[0]
    stuck = 0.0
    if moving.size and t.size > 1:
        end = reached[0] if reached.size else t.size - 1
        span = slice(int(moving[0]), int(end))
        dt = np.diff(t)[span]
        stuck = float(np.sum(dt[np.abs(zd[span]) < STUCK_SPEED]))
    power = np.abs(result.u[:, 0] * result.x[:, 1]) + np.abs(result.u[:, 1] * result.x[:, 3])
    energy = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t))) if t.size > 1 else 0.0
    summ = result.summary()
    events = list((result.manifest or {}).get("events", []))
    contacts = [e for e in events if e.get("kind") == "deposit_contact"] or deposit_contacts(result)
    normal = {k: float(np.max(np.abs(v))) for k, v in result.channels.items() if k.startswith("normal_force_")}
    planned = (getattr(reference, "plan", {}) or {}).get("check", {})
    return {
        "deposits_in_plant": deposits_in_plant,
        "recorded_clearance_rotor": wc.rotor_minimum(), "recorded_clearance_stator": wc.stator_minimum(),
        "closest": {"wheel": wc.wheel, "deposit": wc.deposit, "clearance": wc.minimum},
        "planned_clearance_rotor": planned.get("rotor_clearance", math.nan),
        "overlaps": [{"wheel": w, "deposit": d, "clearance": c} for w, d, c in wc.touched()],
        "contacts": len(contacts), "contact_list": contacts[:50], "peak_contact_force": max((float(e.get("peak_force", 0.0)) for e in contacts),
                                                              default=math.nan),
        "climbs": sum(1 for e in events if e.get("kind") == "climb"),
        "stuck_events": sum(1 for e in events if e.get("kind") == "stuck"),
        "stuck_time": stuck, "time_to_goal": t_goal, "z_end": float(z[-1]) if z.size else math.nan,
        "energy": energy, "phi_err_rms": summ["phi_err_rms"], "phi_err_max": summ["phi_err_max"],
        "alpha_err_rms": summ["alpha_err_rms"], "alpha_err_max": summ["alpha_err_max"],
        "peak_normal_force": normal,
    }


def deposit_contacts(result) -> list[dict]:
    """Wheel-deposit contacts from the plant's ``deposit_<wheel>`` and ``obstacle_force_<wheel>``
    channels: one entry per uninterrupted contact of a wheel with a deposit (``wheel``, ``deposit``,
    ``t`` its start [s], ``duration`` [s], ``peak_force`` [N]); empty if the plant records none."""
    from pipesim.planning.check import WHEEL_NAMES

    out = []
    t = np.asarray(result.t)
    for w in WHEEL_NAMES:
        dep, force = result.channels.get(f"deposit_{w}"), result.channels.get(f"obstacle_force_{w}")
        if dep is None or force is None:
            continue
        dep = np.asarray(dep).astype(int)
        on = (dep >= 0) & (np.asarray(force) > 0)
        key = np.where(on, dep, -1)
        edges = np.nonzero(np.diff(np.concatenate([[-1], key, [-1]])))[0]
        for a, b in zip(edges[:-1], edges[1:]):
            if key[a] >= 0:
                out.append({"kind": "deposit_contact", "wheel": w, "deposit": int(key[a]), "t": float(t[a]),
                            "duration": float(t[min(b, t.size - 1)] - t[a]),
                            "peak_force": float(np.max(np.asarray(force)[a:b]))})
    return sorted(out, key=lambda e: e["t"])


def _run_parts(step: str, base, t_end: float, *, wall_limit, step_budget, metadata) -> dict[str, object]:
    from pipesim.controllers import make_controller
    from pipesim.dynamics import make_model
    from pipesim.runs.execute import build_loads, build_params
    from pipesim.simulate import simulate

    params = build_params(base)
    pipe = dataclasses.replace(bypass_pipe(step), inclination=base.pipe.inclination)
    fixed, planned = bypass_references(params, pipe, stator="climb" if step == "obstacle_bypass_stator" else "refuse")
    loads = build_loads(base, params)
    bare = dataclasses.replace(pipe, deposits=())
    cmodel = make_model(base.controller_model, params, pipe=bare, gravity=base.gravity)
    out = {}
    for part in PARTS:
        ref = fixed if part == "fixed_smc" else planned
        ctrl = make_controller("fl" if part.endswith("_fl") else "smc", model=cmodel, loads=loads)
        plant, in_plant, why, plant_spec = _plant(base, params, pipe, loads)
        label = (f"{'FL' if part.endswith('_fl') else 'SMC'} along the {'fixed' if part == 'fixed_smc' else 'planned'}"
                 f" pitch, {len(plant_spec.pipe.deposits)} deposits")
        plant_spec = dataclasses.replace(plant_spec, id=part, label=label,
                                         controller="fl" if part.endswith("_fl") else "smc")
        meta = dict(metadata or {}, part=part, pipe_with_deposits=pipe.as_dict(),
                    deposits_not_in_plant=why, plant_run=plant_spec.as_dict())
        horizon = math.floor(min(t_end, ref.t1) / base.control_dt + 1e-9) * base.control_dt   # whole intervals
        res = simulate(plant, ctrl, ref, t_end=horizon, wall_limit=wall_limit, step_budget=step_budget,
                       alpha_margin=base.alpha_margin, metadata=meta)
        res = dataclasses.replace(res, manifest={**res.manifest, "bypass": outcomes(
            res, params, pipe, ref, deposits_in_plant=in_plant), "reference_plan": ref.plan})
        out[part] = res
    return out


def obstacle_bypass(base, t_end: float, *, wall_limit: float | None = None, step_budget: int | None = None,
                    metadata: Mapping | None = None) -> dict[str, object]:
    """Parts :data:`PARTS` in the pipe of five deposits off the stator lines (see module docstring)."""
    return _run_parts("obstacle_bypass", base, t_end, wall_limit=wall_limit, step_budget=step_budget,
                      metadata=metadata)


def obstacle_bypass_stator(base, t_end: float, *, wall_limit: float | None = None, step_budget: int | None = None,
                           metadata: Mapping | None = None) -> dict[str, object]:
    """Parts :data:`PARTS` with a sixth deposit on a stator line (planned with ``stator="climb"``)."""
    return _run_parts("obstacle_bypass_stator", base, t_end, wall_limit=wall_limit, step_budget=step_budget,
                      metadata=metadata)
