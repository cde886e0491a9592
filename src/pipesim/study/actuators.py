"""What the actuator and contact-patch options change (``docs/actuators.md``, ``scripts/actuators_study.py``).

Three questions, each for a parameter set with and without the options:

* :func:`steering_growth`: the open-loop steering's growth rate in the corrected model. With the
  rotor speed ``omega`` and the steering torque held at the value that holds ``alpha``
  (``T_s = h_alpha(omega, alpha, 0)``), a small change ``d alpha`` obeys
  ``m_alpha d'' + c d' - k d = 0`` with the gyroscopic stiffness
  ``k = -d h_alpha / d alpha = d/d alpha [Gamma omega^2 sin a (I_d cos a - I_s c(a))]`` and the
  scrub law's creep slope ``c = Gamma T_sc / omega_s`` (0 without patches), so the growth rate is
  ``(-c + sqrt(c^2 + 4 m_alpha k)) / (2 m_alpha)``: ``sqrt(k / m_alpha)`` without scrub, about
  ``k / c`` when the creep dominates. A dry patch (no creep) would hold any ``d alpha`` below the
  breakaway ``Gamma T_sc / k``.
* :func:`steering_growth_mujoco`: the same measured on the MuJoCo plant: rotor speed held by the
  envelope's PI loop, ``T_s`` fixed at the holding value, ``alpha(0)`` moved by ``delta``; the
  rate is the slope of ``log |alpha - alpha_0|`` while the departure grows from 3 ``delta`` to
  0.1 rad (or over the run's second half if it stays below that).
* :func:`controller_budget`: the ADAMS study (Table 3, Eq. 61 over 4 s, vertical pipe, Eq. 60
  drag with the fluid flowing down at 4 m/s, unknown to the controllers) with SMC or FL on the
  MuJoCo plant: peak and RMS ``T_s`` and ``T_m``, tracking RMS, clipped samples.
"""

from __future__ import annotations

import math
import time

import numpy as np

from pipesim.dynamics import CorrectedModel
from pipesim.errors import SimulationFailure
from pipesim.params import RobotParams

__all__ = ["steering_growth", "steering_growth_mujoco", "controller_budget"]


def steering_growth(params: RobotParams, omega: float, alpha: float, *, scrub_velocity: float | None = None,
                    eps: float = 1e-6) -> dict:
    """The corrected model's open-loop steering about ``(omega, alpha)`` (module docstring), horizontal,
    no gravity (the steering equation has none). ``scrub_velocity``: the patches' creep (None: the
    model's default). Returns ``k`` [N m/rad], ``m_alpha`` [kg m^2], ``c`` [N m s/rad],
    ``growth`` [1/s] (with the creep), ``growth_no_scrub`` [1/s] and ``breakaway`` [rad]
    (``Gamma T_sc / k``; 0 without patches)."""
    kw = {} if scrub_velocity is None else {"scrub_velocity": scrub_velocity}
    cm = CorrectedModel(params, pipe="horizontal", gravity=False, **kw)

    def h(a, ad=0.0):
        return float(cm.bias(np.array([0.0, omega, a, ad]))[1])

    k = -(h(alpha + eps) - h(alpha - eps)) / (2 * eps)
    m = float(cm.mass(np.zeros(4))[1])
    scrub = params.n_wheels * params.scrub_torque_max
    c = scrub / cm.scrub_velocity if scrub > 0 else 0.0
    grow = (-c + math.sqrt(c * c + 4 * m * k)) / (2 * m) if k > 0 else 0.0
    return {"k": k, "m_alpha": m, "c": c, "growth": grow,
            "growth_no_scrub": math.sqrt(k / m) if k > 0 else 0.0,
            "breakaway": scrub / k if (scrub > 0 and k > 0) else 0.0}


def steering_growth_mujoco(params: RobotParams, omega: float, alpha: float, *, delta: float = 1e-3,
                           t_end: float = 3.0, pipe: str = "horizontal", gravity: bool = False) -> dict:
    """The open-loop steering's growth measured on the MuJoCo plant (module docstring).

    Returns ``growth`` [1/s], ``t_fit`` (start, end) [s], ``departure_end`` [rad] (the largest
    ``|alpha - alpha_0|`` reached), ``failure`` (cause or ""), ``failure_time`` [s] and ``t``,
    ``alpha`` (the run)."""
    from pipesim.plants.mujoco_plant import MujocoPlant

    plant = MujocoPlant(params, pipe=pipe, gravity=gravity)
    cm = plant.analytic
    t_hold = float(cm.bias(np.array([0.0, omega, alpha, 0.0]))[1])
    plant.reset(np.array([0.0, omega, alpha + delta, 0.0]))
    dt = plant.control_dt
    n = int(round(t_end / dt))
    ts, al = [], []
    integ = 0.0
    cause, f_time = "", math.nan
    try:
        for _ in range(n):
            x = plant.state
            e = omega - x[1]
            integ += e * dt
            m_phi, _, h_phi, _ = cm.terms_scalar(x[1], x[2], x[3])
            plant.step((h_phi + m_phi * (50.0 * e + 600.0 * integ), t_hold))
            ts.append(plant.t)
            al.append(plant.state[2])
            if abs(al[-1] - alpha) > 0.3:
                break
    except SimulationFailure as exc:
        cause, f_time = exc.cause, float(exc.time)
    t, a = np.array(ts), np.array(al)
    dev = np.abs(a - alpha)
    grow, fit = math.nan, (math.nan, math.nan)
    if len(t) > 10:
        lo = np.flatnonzero(dev > 3 * delta)
        hi = np.flatnonzero(dev > 0.1)
        i0 = int(lo[0]) if lo.size else len(t) // 2
        i1 = int(hi[0]) if hi.size else len(t) - 1
        if i1 - i0 >= 5:
            sl = slice(i0, i1 + 1)
            grow = float(np.polyfit(t[sl], np.log(np.maximum(dev[sl], 1e-300)), 1)[0])
            fit = (float(t[i0]), float(t[i1]))
    return {"growth": grow, "t_fit": fit, "departure_end": float(dev.max()) if dev.size else math.nan,
            "failure": cause, "failure_time": f_time, "t": t, "alpha": a}


def controller_budget(params: RobotParams, controller: str, *, scrub_velocity: float | None = None,
                      t_end: float = 4.0) -> dict:
    """The ADAMS study (module docstring) with ``controller`` (``smc`` or ``fl``) on MuJoCo.

    The controller's model is the corrected model of ``params``; with contact patches its scrub law
    has ``scrub_velocity`` (None: the plant's own, the like-for-like case). Returns the run's
    status, peak and RMS of ``|T_s|`` and ``|T_m|`` [N m] as applied, RMS tracking errors of
    ``phi`` and ``alpha`` [rad], the clipped samples of each input and the CPU seconds."""
    from pipesim.controllers import make_controller
    from pipesim.loads.laws import make_drag
    from pipesim.plants.mujoco_plant import MujocoPlant
    from pipesim.references import make_reference
    from pipesim.simulate import simulate

    c0 = time.process_time()
    plant = MujocoPlant(params, pipe="vertical", loads=[make_drag("eq60", params, flow_speed=4.0)], control_dt=1e-3)
    sv = scrub_velocity if scrub_velocity is not None else (plant.scrub_velocity if params.contact_patch_radius > 0
                                                             else None)
    model = CorrectedModel(params, pipe="vertical", **({} if sv is None else {"scrub_velocity": sv}))
    res = simulate(plant, make_controller(controller, model=model), make_reference("eq61"), t_end=t_end)
    err = res.errors()
    u = res.u[:-1]          # the last row's input is not applied
    sat = res.channels.get("T_m_saturated"), res.channels.get("T_s_saturated")
    return {
        "params": params.name, "controller": controller, "status": res.status,
        "failure": res.failure_cause, "t_last": float(res.t[-1]),
        "Ts_peak": float(np.abs(u[:, 1]).max()), "Ts_rms": float(np.sqrt(np.mean(u[:, 1] ** 2))),
        "Tm_peak": float(np.abs(u[:, 0]).max()), "Tm_rms": float(np.sqrt(np.mean(u[:, 0] ** 2))),
        "phi_err_rms": float(np.sqrt(np.mean(err[:, 0] ** 2))), "alpha_err_rms": float(np.sqrt(np.mean(err[:, 1] ** 2))),
        "Tm_clipped": int(sat[0][:-1].sum()) if sat[0] is not None else 0,
        "Ts_clipped": int(sat[1][:-1].sum()) if sat[1] is not None else 0,
        "scrub_velocity": math.nan if sv is None else float(sv), "cpu": time.process_time() - c0,
    }
