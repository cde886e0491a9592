"""Scenarios that measure the MuJoCo plant against the corrected analytic model.

Each function runs one scenario and returns the measured numbers (no assertions): the tests in
``tests/test_mujoco_*.py`` assert them against stated tolerances, ``benchmarks/bench_mujoco.py``
and the model README quote them. Every comparison uses the same input sequence on both plants:
the analytic plant is :class:`~pipesim.plants.analytic.AnalyticPlant` with
:class:`~pipesim.dynamics.corrected.CorrectedModel`.

Steering. The corrected model's steering equation
``m_alpha a'' = T_s + Gamma phi'^2 sin(a) (I_d cos a - I_s c(a))`` is open-loop unstable for
``a > 0`` (the gyroscopic term grows with ``a``): fed the same open-loop inputs, the corrected
model amplifies a 1e-6 rad change of ``alpha(0)`` about 760-fold over 2 s (Table 1, horizontal)
and reaches pi/2 within 1.1-1.6 s in the vertical pipe
(:func:`open_loop_sensitivity`). The dynamics comparisons therefore replay an open-loop ``T_m``
profile and hold or move ``alpha`` with the same steering law,
:class:`~pipesim.controllers.steering.SteeringHold` (``T_s = h_alpha(x) + m_alpha (w^2 (a_ref - a)
- 2 w a')``), evaluated on each plant's own state.
"""

from __future__ import annotations

import functools
import math
from typing import Callable

import numpy as np

from pipesim.controllers.steering import DEFAULT_STEERING_OMEGA, SteeringHold
from pipesim.loads.laws import Eq60Drag
from pipesim.dynamics.corrected import CorrectedModel
from pipesim.params import RobotParams, with_overrides
from pipesim.pipe import Pipe
from pipesim.references import Reference
from pipesim.plants.analytic import AnalyticPlant
from pipesim.plants.mujoco_plant import MujocoPlant

__all__ = [
    "alpha_sample", "kinematic_ratio", "rolling_resistance", "dynamics_comparison", "rest_normal_forces",
    "drag_torque_check", "open_loop_sensitivity", "profile_alpha_ref", "profile_motor_torque",
    "ProfileAlphaReference", "profile_steering",
]


def _rrms(a: np.ndarray, b: np.ndarray) -> float:
    """Relative RMS difference ``rms(a - b) / rms(b)``."""
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


def alpha_sample(alpha: float) -> tuple[float, ...]:
    """A reference sample that asks :class:`SteeringHold` for ``alpha`` [rad] (phi entries unused)."""
    return (0.0, 0.0, 0.0, alpha, 0.0, 0.0)


def kinematic_ratio(params: RobotParams, pipe: Pipe | str, alpha: float, *, phi_dot: float = 5.0,
                    t_end: float = 0.4, t_skip: float = 0.1, **plant_opts) -> dict:
    """Hold ``alpha``, drive the rotor at ``phi_dot`` [rad/s]; mean ``z_dot`` over mean ``R tan(alpha) phi_dot``.

    ``R`` is the pipe's radius (``rho``, the contact radius of the seated robot).

    ``T_m`` = the corrected model's bias plus ``50 m_phi (phi_dot_ref - phi_dot)``; averages
    over ``t > t_skip``. Returns ``ratio``, ``alpha_err_max`` [rad] and ``phi_dot_mean``.
    """
    plant = MujocoPlant(params, pipe=pipe, **plant_opts)
    cm = plant.analytic
    steer = SteeringHold(cm, omega=200.0).call_scalar
    hold = alpha_sample(alpha)
    plant.reset(np.array([0.0, phi_dot, alpha, 0.0]))
    n = int(round(t_end / plant.control_dt))
    zd, screw, aerr, pd = [], [], [], []
    for _ in range(n):
        x = plant.state
        m_phi, _, h_phi, _ = cm.terms_scalar(x[1], x[2], x[3])
        plant.step((h_phi + 50.0 * m_phi * (phi_dot - x[1]), steer(plant.t, x, hold)[1]))
        if plant.t > t_skip:
            x = plant.state
            zd.append(plant.z_dot)
            screw.append(cm.params.pipe_radius * math.tan(x[2]) * x[1])   # rho: the seated robot
            aerr.append(abs(x[2] - alpha))
            pd.append(x[1])
    return {"ratio": float(np.mean(zd) / np.mean(screw)), "alpha_err_max": float(max(aerr)),
            "phi_dot_mean": float(np.mean(pd))}


def rolling_resistance(params: RobotParams, alpha: float, *, torque: float = 0.01, t_end: float = 0.3,
                       no_axle_friction: bool = False, **plant_opts) -> dict:
    """Horizontal pipe, no gravity, constant ``T_m = torque``, ``T_s = 0``, from rest at ``alpha``.

    Returns ``phi_dot`` at ``t_end`` from MuJoCo and from the corrected model, their relative
    difference, and the relative RMS difference of ``phi(t)``. ``no_axle_friction`` sets Eq. 13's
    ``mu`` to 0 (at ``alpha != 0`` its friction exceeds 0.01 N m and nothing would move).
    """
    p = with_overrides(params, {"axle_friction": 0.0}) if no_axle_friction else params
    plant = MujocoPlant(p, pipe="horizontal", gravity=False, **plant_opts)
    ana = AnalyticPlant(CorrectedModel(p, pipe="horizontal", gravity=False), control_dt=plant.control_dt)
    x0 = np.array([0.0, 0.0, alpha, 0.0])
    plant.reset(x0)
    ana.reset(x0)
    n = int(round(t_end / plant.control_dt))
    xm, xa = [], []
    u = np.array([torque, 0.0])
    for _ in range(n):
        plant.step(u)
        ana.step(u)
        xm.append(plant.state)
        xa.append(ana.state)
    xm, xa = np.array(xm), np.array(xa)
    return {"phi_dot_mujoco": float(xm[-1, 1]), "phi_dot_model": float(xa[-1, 1]),
            "phi_dot_rel_err": float(xm[-1, 1] / xa[-1, 1] - 1.0),
            "phi_rrms": _rrms(xm[:, 0], xa[:, 0]), "alpha_end_mujoco": float(xm[-1, 2]),
            "alpha_end_model": float(xa[-1, 2])}


def profile_alpha_ref(t: float, a0: float = 0.3, a1: float = 0.6, t0: float = 0.5, t1: float = 1.5) -> float:
    """Smooth step of ``alpha`` from ``a0`` to ``a1`` between ``t0`` and ``t1`` [rad]."""
    tau = min(max((t - t0) / (t1 - t0), 0.0), 1.0)
    return a0 + (a1 - a0) * tau * tau * (3.0 - 2.0 * tau)


class ProfileAlphaReference(Reference):
    """:func:`profile_alpha_ref` as a reference: ``alpha_d`` and its derivatives, ``phi`` entries zero.

    What the steering hold (:class:`~pipesim.controllers.steering.SteeringHold`) of the steered
    comparison tracks; arguments as :func:`profile_alpha_ref` [rad, s].
    """

    name = "profile_alpha_step"

    def __init__(self, a0: float = 0.3, a1: float = 0.6, t0: float = 0.5, t1: float = 1.5):
        self.a0, self.a1, self.t0, self.t1 = float(a0), float(a1), float(t0), float(t1)

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        span, da = self.t1 - self.t0, self.a1 - self.a0
        tau = np.clip((t - self.t0) / span, 0.0, 1.0)
        inside = (t > self.t0) & (t < self.t1)
        out = np.zeros(t.shape + (6,))
        out[..., 3] = self.a0 + da * tau * tau * (3.0 - 2.0 * tau)      # as profile_alpha_ref
        out[..., 4] = np.where(inside, da * 6.0 * tau * (1.0 - tau) / span, 0.0)
        out[..., 5] = np.where(inside, da * (6.0 - 12.0 * tau) / span**2, 0.0)
        return out

    def sample_scalar(self, t: float) -> tuple[float, ...]:
        """One sample as a tuple (the loop's fast path); ``alpha_d`` by :func:`profile_alpha_ref` itself."""
        out = self.sample(float(t)).tolist()
        out[3] = profile_alpha_ref(float(t), self.a0, self.a1, self.t0, self.t1)
        return tuple(out)

    def describe(self) -> dict:
        return {"name": self.name, "alpha": f"smooth step {self.a0:g} -> {self.a1:g} rad over "
                                           f"[{self.t0:g}, {self.t1:g}] s", "phi": "unused (zero)"}


def profile_steering(torque_model: CorrectedModel, steering_model, *,
                     omega: float = DEFAULT_STEERING_OMEGA) -> SteeringHold:
    """The steered comparison's controller: the ``steer`` controller with ``T_m`` the open-loop profile.

    ``T_m`` = :func:`profile_motor_torque` of ``torque_model`` (the corrected model's holding
    torque); ``T_s`` the steering law on ``steering_model``'s ``m_alpha``, ``h_alpha``, tracking
    :class:`ProfileAlphaReference`'s ``alpha_d`` (pass that reference to the loop).
    """
    motor = functools.partial(profile_motor_torque, torque_model)
    motor.source = "profile_motor_torque (corrected model's holding torque + steps)"
    return SteeringHold(steering_model, omega=omega, motor_torque=motor)


def profile_motor_torque(model: CorrectedModel, t: float) -> float:
    """Open-loop ``T_m`` [N m]: steps 0.3 / 0.6 / 0.2 N m at 0.8 s and 1.4 s over the holding torque
    ``M g_ax R tan(alpha_ref(t))`` (zero without axial gravity)."""
    p = model.params
    hold = p.translating_mass * model.axial_gravity * p.pipe_radius * math.tan(profile_alpha_ref(t))
    return hold + (0.3 if t < 0.8 else 0.6 if t < 1.4 else 0.2)


def dynamics_comparison(params: RobotParams, pipe: str, *, gravity: bool = True, t_end: float = 2.0,
                        steering: str = "feedback", phi_dot0: float = 2.0, against: str = "corrected",
                        **plant_opts) -> dict:
    """Replay :func:`profile_motor_torque` on both plants; ``alpha`` by :class:`SteeringHold` tracking
    :func:`profile_alpha_ref` (``steering="feedback"``, each plant's own state) or the analytic
    run's ``T_s`` sequence replayed open loop (``steering="open"``).

    Returns the relative RMS differences of ``phi``, ``phi_dot``, ``alpha``, ``z`` over
    ``[0, t_end]``, the largest spread of the three steering angles and the largest
    steering-joint minus input-joint angle [rad], the end values, the plant and the time series
    (``series``: ``t`` (n+1,), ``x_mujoco``, ``x_model`` (n+1, 4), ``z_mujoco``, ``z_model`` (n+1,)).
    ``against="paper"`` runs the paper's Eqs. 14-16 as the analytic plant instead; its steering
    law then uses the paper model's own ``m_alpha``, ``h_alpha`` (the ``T_m`` profile is unchanged).
    """
    from pipesim.dynamics import make_model

    plant = MujocoPlant(params, pipe=pipe, gravity=gravity, **plant_opts)
    # with contact patches, the corrected model's scrub law has the plant's creep rate (like for like)
    scrub = {"scrub_velocity": plant.scrub_velocity} if params.contact_patch_radius > 0 else {}
    cm = CorrectedModel(params, pipe=pipe, gravity=gravity, **scrub)
    am = cm if against == "corrected" else make_model(against, params, pipe=pipe, gravity=gravity)
    ana = AnalyticPlant(am, control_dt=plant.control_dt)
    motor = functools.partial(profile_motor_torque, cm)
    steer = SteeringHold(cm, motor_torque=motor)
    steer_ana = SteeringHold(am, motor_torque=motor) if against != "corrected" else steer
    x0 = np.array([0.0, phi_dot0, profile_alpha_ref(0.0), 0.0])
    ana.reset(x0)
    plant.reset(x0)
    n = int(round(t_end / plant.control_dt))
    dt = plant.control_dt
    xa, za, ts_seq = [ana.state], [0.0], []
    for k in range(n):
        t = k * dt
        x = ana.state
        u = np.array(steer_ana.call_scalar(t, x, alpha_sample(profile_alpha_ref(t))))
        ts_seq.append(u[1])
        ana.step(u)
        xa.append(ana.state)
        za.append(ana.channels()["z"])
    xm, zm = [plant.state], [plant.z]
    spread = lag = 0.0
    for k in range(n):
        t = k * dt
        x = plant.state
        u = steer.call_scalar(t, x, alpha_sample(profile_alpha_ref(t)))
        plant.step((u[0], ts_seq[k]) if steering == "open" else u)
        xm.append(plant.state)
        zm.append(plant.z)
        ch = plant.channels()
        spread = max(spread, ch["steer_spread"])
        lag = max(lag, ch["steer_input_error"])
    xa, xm, za, zm = np.array(xa), np.array(xm), np.array(za), np.array(zm)
    return {
        "phi_rrms": _rrms(xm[:, 0], xa[:, 0]), "phi_dot_rrms": _rrms(xm[:, 1], xa[:, 1]),
        "alpha_rrms": _rrms(xm[:, 2], xa[:, 2]), "z_rrms": _rrms(zm, za),
        "steer_spread_max": spread, "steer_input_error_max": lag,
        "end_mujoco": (*xm[-1].tolist(), float(zm[-1])), "end_model": (*xa[-1].tolist(), float(za[-1])),
        "plant": plant,
        "series": {"t": np.arange(n + 1) * dt, "x_mujoco": xm, "x_model": xa, "z_mujoco": zm, "z_model": za},
    }


def open_loop_sensitivity(params: RobotParams, pipe: str, *, gravity: bool = True, t_end: float = 2.0,
                          eps: float = 1e-6) -> float:
    """Largest ``|delta alpha(t)| / eps`` of the corrected model fed the open-loop inputs of
    :func:`dynamics_comparison` after ``alpha(0)`` is changed by ``eps`` [rad]; ``inf`` if the
    perturbed run reaches the singularity."""
    from pipesim.errors import SimulationFailure

    cm = CorrectedModel(params, pipe=pipe, gravity=gravity)
    steer = SteeringHold(cm, motor_torque=functools.partial(profile_motor_torque, cm))
    a, b = AnalyticPlant(cm, control_dt=1e-3), AnalyticPlant(cm, control_dt=1e-3)
    x0 = np.array([0.0, 2.0, profile_alpha_ref(0.0), 0.0])
    a.reset(x0)
    b.reset(x0 + np.array([0.0, 0.0, eps, 0.0]))
    worst = 0.0
    for k in range(int(round(t_end / 1e-3))):
        t = k * 1e-3
        u = np.array(steer.call_scalar(t, a.state, alpha_sample(profile_alpha_ref(t))))
        a.step(u)
        try:
            b.step(u)
        except SimulationFailure:
            return math.inf
        worst = max(worst, abs(b.state[2] - a.state[2]) / eps)
    return worst


def rest_normal_forces(params: RobotParams, pipe: Pipe | str, *, gravity: bool = True, t_end: float = 0.2,
                       **plant_opts) -> np.ndarray:
    """Wheel normal forces (6,) [N] after ``t_end`` at rest (``x0 = 0``, zero inputs)."""
    plant = MujocoPlant(params, pipe=pipe, gravity=gravity, **plant_opts)
    plant.reset(np.zeros(4))
    for _ in range(int(round(t_end / plant.control_dt))):
        plant.step((0.0, 0.0))
    return plant.normal_forces()


def drag_torque_check(params: RobotParams, *, alpha: float = 0.5, phi_dot: float = 4.0, t_end: float = 0.6,
                      t_skip: float = 0.3, density: float | None = None, **plant_opts) -> dict:
    """Drive the rotor at constant ``phi_dot`` (PI speed loop) in a horizontal pipe without gravity,
    with and without Eq. 60 drag. Returns the mean extra motor torque, ``R tan(alpha) |d|`` at the
    measured mean drag, and the worst relative difference between the recorded drag and Eq. 60
    evaluated at the plant's ``z_dot`` at the instant the drag was computed."""
    drag = Eq60Drag(params, density=density)
    out = {}
    for label, loads in (("none", []), ("drag", [drag])):
        plant = MujocoPlant(params, pipe="horizontal", gravity=False, loads=loads, **plant_opts)
        cm = plant.analytic
        steer = SteeringHold(cm, omega=200.0).call_scalar
        hold = alpha_sample(alpha)
        plant.reset(np.array([0.0, phi_dot, alpha, 0.0]))
        kp, ki = 2.0, 200.0
        integ = 0.0
        tm, dd, worst = [], [], 0.0
        for _ in range(int(round(t_end / plant.control_dt))):
            x = plant.state
            z_dot_now = plant.z_dot
            err = phi_dot - x[1]
            integ += err * plant.control_dt
            u_m = kp * err + ki * integ
            plant.step((u_m, steer(plant.t, x, hold)[1]))
            if loads:
                rec = plant.channels()["drag_force"]
                expect = float(drag.axial_force(0.0, x, z_dot_now))
                worst = max(worst, abs(rec - expect) / abs(expect))
            if plant.t > t_skip:
                tm.append(u_m)
                dd.append(plant.channels()["drag_force"])
        out[label] = (float(np.mean(tm)), float(np.mean(dd)))
        if loads:
            out["recorded_vs_eq60_max_rel"] = worst
    extra = out["drag"][0] - out["none"][0]
    predicted = params.pipe_radius * math.tan(alpha) * (-out["drag"][1])
    return {"extra_torque": extra, "predicted": predicted, "rel_err": extra / predicted - 1.0,
            "mean_drag": out["drag"][1], "recorded_vs_eq60_max_rel": out["recorded_vs_eq60_max_rel"]}
