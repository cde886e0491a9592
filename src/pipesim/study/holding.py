"""Two measurements of the MuJoCo plant's contact: creep while holding still, and the kinetic
energy of a free coast.

* :func:`holding_creep`: the robot in a vertical pipe, the rotor held by the exact holding
  torque ``M g R tan(alpha)``, ``alpha`` held by :class:`~pipesim.controllers.SteeringHold`;
  the axial creep speed fitted over the second half of the hold, split into the part the
  rotor's turning explains (``R tan(alpha) phi_dot``) and the lateral slip of the wheels.
* :func:`oscillation_energy`: the free alpha-phi oscillation (no friction, no damping, a soft
  steering spring) physics step by physics step: the energy lost against the work of the tyres'
  forces (the tread actuators' force as the implicit step applies it, over the step's mean
  velocity), of the legs' dampers and of every constraint row. Nothing runs between the steps: an
  ``mj_forward`` there would run the native callback, which leaves the wall planes a step ahead
  of the wheels (the plant's own ``step`` puts them back; a bare loop must not call it).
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

__all__ = ["holding_creep", "coast_energy", "oscillation_energy"]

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


def oscillation_energy(params: RobotParams, omega: float = 20.0, alpha: float = 0.6, *, spring: float = 0.01,
                       t_end: float = 2.0, timestep: float | None = None, pipe="horizontal") -> dict:
    """The free alpha-phi oscillation at ``omega`` [rad/s] from ``alpha`` [rad]: Eq. 13's friction,
    ``K_f`` and the steering damping off, zero gravity, ``T_s = -spring (alpha - alpha_0)`` [N m/rad],
    ``T_m = 0``, ``t_end`` s of physics steps (the native callback moves the walls). Returns the
    energy at the start and the end [J] (kinetic, the joints' springs, the steering spring, the
    treads' springs), the work of the tyres' forces, of the legs' dampers and of the constraint rows
    [J] (negative: dissipated) and ``residual`` = energy change less that work [J]."""
    from pipesim.multibody.native_walls import TYRE, TYRE_HEADER, TYRE_ROW
    from pipesim.tyres import tyre_of

    p = with_overrides(params, {"axle_friction": 0.0, "rotor_damping": 0.0, "steer_damping": 0.0})
    opts = {} if timestep is None else {"timestep": timestep}
    plant = MujocoPlant(p, pipe=pipe, gravity=False, check_failures=False, **opts)
    if plant.wall_update != "native":
        raise RuntimeError("oscillation_energy steps MuJoCo itself: it needs the native wall callback")
    m, d = plant.model, plant.data
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    plant.reset(np.array([0.0, omega, alpha, 0.0]))
    iq = plant.idx.input_qpos
    wheels = [f"{r}_wheel_{k}" for r in ("rotor", "stator") for k in range(3)]
    tyre = plant.tyre is not None
    ids = np.array([m.actuator(f"{w}_tyre_{x}").id for w in wheels for x in ("lat", "long", "spin")]) if tyre else []
    legs = np.concatenate([plant.idx.rotor_slide_dof, plant.idx.stator_slide_dof])
    c_leg = m.dof_damping[legs].copy()
    rows = [plant._tyre_adr + TYRE_HEADER + TYRE_ROW * i for i in range(6)] if tyre else []

    def tread_energy() -> float:
        e = 0.0
        for a in rows:
            r = d.userdata[a: a + TYRE_ROW]
            fn = r[TYRE["normal"]]
            if fn > 0:
                s = (fn / r[TYRE["f_ref"]]) ** (1.0 / 3.0) if r[TYRE["hertz"]] else 1.0
                sig = r[TYRE["sigma"]] * s
                for c, y in ((r[TYRE["c_lat"]] * s * s, r[TYRE["y_lat"]]), (r[TYRE["c_long"]] * s * s, r[TYRE["y_long"]]),
                             (r[TYRE["c_spin"]] * s**4, r[TYRE["y_spin"]])):
                    e += 0.5 * c / sig * y * y
        return e

    def energy() -> float:
        mujoco.mj_forward(m, d)     # (the callback finishes the treads' last update here)
        return float(d.energy[0] + d.energy[1]) + 0.5 * spring * (d.qpos[iq] - alpha) ** 2 + tread_energy()

    e0 = energy()
    h = m.opt.timestep
    w_tyre = w_leg = w_efc = 0.0
    moment = np.zeros((m.nu, m.nv))
    # no mj_forward between the steps (it would run the callback and recompute qacc, and so change
    # the run): the work is taken from each step's own arrays, the actuator velocity at the step's
    # end as its moment (from the step's start) times the new qvel
    for _ in range(int(round(t_end / h))):
        d.ctrl[0], d.ctrl[1] = 0.0, -spring * (d.qpos[iq] - alpha)
        mujoco.mj_step(m, d)
        if tyre:
            b0, b2 = m.actuator_biasprm[ids, 0], m.actuator_biasprm[ids, 2]
            mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
            v_end = moment[ids] @ d.qvel
            v_start = d.actuator_velocity[ids]
            # the force as the implicit step applied it (at the end velocity) over the step's mean velocity
            w_tyre += h * float(np.dot(b0 + b2 * v_end, 0.5 * (v_start + v_end)))
        w_leg -= h * float(np.sum(c_leg * d.qvel[legs] ** 2))
        w_efc += h * float(np.dot(d.efc_force, d.efc_vel))
    e1 = energy()
    return {"energy0": e0, "energy1": e1, "lost": (e0 - e1) / e0, "tyre_work": w_tyre, "leg_work": w_leg,
            "constraint_work": w_efc, "residual": (e1 - e0) - (w_tyre + w_leg + w_efc), "timestep": h,
            "alpha_end": float(d.qpos[iq]), "tyre": tyre_of(p) is not None}
