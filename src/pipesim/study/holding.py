"""Two measurements of the MuJoCo plant's contact: creep while holding still, and the kinetic
energy of a free coast.

* :func:`holding_creep`: the robot in a vertical pipe, the rotor held by the exact holding
  torque ``M g R tan(alpha)``, ``alpha`` held by :class:`~pipesim.controllers.SteeringHold`;
  the axial creep speed fitted over the second half of the hold, split into the part the
  rotor's turning explains (``R tan(alpha) phi_dot``) and the lateral slip of the wheels.
* :func:`coast_energy`: Eq. 13's axle friction, ``K_f`` and the steering damping off, zero
  gravity, the rotor coasting at ``omega`` with ``alpha`` held; the kinetic energy (MuJoCo's
  ``mj_energyVel``) against the stator's transverse amplitude (the whirl of steady screw
  motion, ``docs/stability.md``), the smallest wheel normal force and the work of the contact
  friction forces (``efc_force . efc_vel`` of the friction rows, an ``mj_forward`` after each
  interval).

``docs/holding.md`` gives the numbers; ``scripts/holding_energy.py`` makes them.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from pipesim.controllers import SteeringHold
from pipesim.params import RobotParams, with_overrides
from pipesim.plants.mujoco_plant import MujocoPlant

__all__ = ["holding_creep", "coast_energy"]

_STEER_OMEGA = 200.0   # bandwidth of the steering hold [rad/s] (as the slip test's)


def holding_creep(params: RobotParams, alpha: float, *, t_end: float = 2.0, **plant_options) -> dict:
    """Creep of a robot held still in a vertical pipe at ``alpha`` [rad] for ``t_end`` s.

    Returns ``z_dot`` [m/s] (fitted over the second half), ``screw`` (``R tan(alpha) phi_dot``,
    the rotor's share) and ``lateral`` (``z_dot - screw``: the wheels slipping along their
    axles), and ``cpu`` [s] of the run.
    """
    import time

    plant = MujocoPlant(params, pipe="vertical", check_failures=False, **plant_options)
    plant.reset(np.array([0.0, 0.0, alpha, 0.0]))
    model = plant.analytic
    p = model.params
    hold = p.translating_mass * model.axial_gravity * p.pipe_radius * math.tan(alpha)
    steer = SteeringHold(model, omega=_STEER_OMEGA)
    ref = np.array([0.0, 0.0, 0.0, alpha, 0.0, 0.0])
    n = int(round(t_end / plant.control_dt))
    t, z, phi = np.empty(n), np.empty(n), np.empty(n)
    c0 = time.process_time()
    for k in range(n):
        plant.step((hold, steer.call_scalar(plant.t, plant.state, ref)[1]))
        t[k], z[k], phi[k] = plant.t, plant.z, plant.state[0]
    cpu = time.process_time() - c0
    sel = t >= 0.5 * t_end
    z_dot = float(np.polyfit(t[sel], z[sel], 1)[0])
    screw = p.pipe_radius * math.tan(alpha) * float(np.polyfit(t[sel], phi[sel], 1)[0])
    return {"alpha": float(alpha), "z_dot": z_dot, "screw": screw, "lateral": z_dot - screw, "cpu": cpu}


def coast_energy(params: RobotParams, omega: float, alpha: float, *, t_end: float = 2.0, pipe="horizontal",
                 every: int = 50, **plant_options) -> dict:
    """A free coast at ``omega`` [rad/s], ``alpha`` [rad] held, without axle friction, ``K_f`` and
    steering damping, zero gravity: series every ``every`` intervals of ``t`` [s], ``energy``
    (kinetic energy over its start value), ``amplitude`` [m] (stator offset and tilt times the
    ring spacing), ``min_normal_force`` [N] and ``friction_work`` (the contact friction forces'
    work so far over the start energy; negative: dissipated)."""
    p = with_overrides(params, {"axle_friction": 0.0, "rotor_damping": 0.0, "steer_damping": 0.0})
    plant = MujocoPlant(p, pipe=pipe, gravity=False, check_failures=False, **plant_options)
    m, d = plant.model, plant.data
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    plant.reset(np.array([0.0, omega, alpha, 0.0]))
    steer = SteeringHold(plant.analytic, omega=_STEER_OMEGA)
    ref = np.array([0.0, 0.0, 0.0, alpha, 0.0, 0.0])
    a, L = plant.idx.stator_qpos, p.ring_spacing

    def kinetic() -> float:
        mujoco.mj_energyVel(m, d)
        return float(d.energy[1])

    e0 = kinetic()
    work = 0.0
    rows = []
    for k in range(int(round(t_end / plant.control_dt))):
        plant.step((0.0, steer.call_scalar(plant.t, plant.state, ref)[1]))
        mujoco.mj_forward(m, d)   # constraint forces and velocities of the state reached
        power = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            if c.efc_address >= 0:
                j = c.efc_address
                power += float(np.dot(d.efc_force[j + 1: j + c.dim], d.efc_vel[j + 1: j + c.dim]))
        work += power * plant.control_dt
        if (k + 1) % every == 0:
            q = d.qpos[a: a + 7]
            s = 2.0 if q[3] >= 0 else -2.0
            amp = math.sqrt(q[0] ** 2 + q[1] ** 2 + (L * s * q[4]) ** 2 + (L * s * q[5]) ** 2)
            rows.append((plant.t, kinetic() / e0, amp, float(plant.normal_forces().min()), work / e0))
    t, energy, amp, fmin, w = (np.array(c) for c in zip(*rows))
    return {"t": t, "energy": energy, "amplitude": amp, "min_normal_force": fmin, "friction_work": w,
            "energy0": e0}
