"""The MuJoCo plant in steady screw motion with the rotor speed and the steering angle held.

:class:`HeldScrew` wraps a :class:`~pipesim.plants.mujoco_plant.MujocoPlant` and makes its
closed loop autonomous, inside the engine, so that a physics step is a smooth map of the state
``(qpos, qvel)`` alone (what a linearisation needs):

* rotor speed: the rotor motor becomes a velocity servo ``T_m = k_v (u - phi_dot)`` with
  ``k_v = speed_bandwidth * m_phi`` (MuJoCo's implicit integrator handles the damping-like gain)
  and the feed-forward ``u = omega + h_phi / k_v`` from the corrected model, so the steady speed
  is ``omega`` (to 1e-5 relative, measured);
* steering: the three leg steering joints are held at ``alpha`` by the differential's own joint
  equalities, rewritten from ``steer_k = input`` to ``steer_k = alpha`` (same stiff ``solref``).
  A PD servo on the differential's input gear (1e-8 kg m^2 on Table 3) is not used: any gain
  stiff enough to hold ``alpha`` against the gyroscopic torque is explicit in MuJoCo's
  integrator and unstable on that inertia at 5e-4 s. The input gear is then free (a neutral
  direction of the linearisation).

The wall planes move with the state: :meth:`HeldScrew.set_state` places them on the wheels of
the state it sets (as the plant's per-step update does) before any step; during steps the
plant's wall update (the native callback by default) moves them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from pipesim.errors import ConfigError
from pipesim.params import RobotParams
from pipesim.plants.mujoco_plant import MujocoPlant

__all__ = ["HeldScrew", "OperatingPoint"]


@dataclass(frozen=True)
class OperatingPoint:
    """Steady screw motion: rotor speed ``omega`` [rad/s] and steering angle ``alpha`` [rad] held.

    ``alpha < 0`` screws the robot the other way (towards -z, stator ring leading) for the same
    rotor sense; the rotor speed is positive (the physics is symmetric under reversing both).

    ``pipe`` and ``gravity`` as for :class:`~pipesim.plants.mujoco_plant.MujocoPlant`.
    """

    omega: float
    alpha: float
    pipe: str | float = "horizontal"
    gravity: bool = False

    def __post_init__(self):
        from pipesim.checks import check_bool, check_number
        from pipesim.pipe import Pipe

        check_number(self.omega, "OperatingPoint(omega=...)")
        check_number(self.alpha, "OperatingPoint(alpha=...)")
        Pipe.parse(self.pipe, where="OperatingPoint(pipe=...)")
        check_bool(self.gravity, "OperatingPoint(gravity=...)")
        if not (math.isfinite(self.omega) and self.omega > 0):
            raise ConfigError(f"speed must be a finite rotor speed > 0 rad/s, got {self.omega}")
        if not (math.isfinite(self.alpha) and abs(self.alpha) < 0.5 * math.pi - 1e-3):
            raise ConfigError(f"alpha must lie in (-pi/2, pi/2) rad, got {self.alpha}")


@dataclass
class HeldScrew:
    """A MuJoCo plant at an :class:`OperatingPoint`, speed and steering held in the engine.

    Parameters
    ----------
    params : RobotParams
    point : OperatingPoint
    speed_bandwidth : float
        ``k_v / m_phi`` of the speed servo [1/s].
    plant_options : dict
        Extra keyword arguments of :class:`MujocoPlant` (``contact``, ``timestep``, ``wall_update``...).
    model_edit : callable, optional
        ``model_edit(model)`` is called once the hold is configured (sensitivity studies: e.g.
        scale the leg damping ``model.dof_damping``).
    """

    params: RobotParams
    point: OperatingPoint
    speed_bandwidth: float = 50.0
    plant_options: dict = field(default_factory=dict)
    model_edit: object = None

    def __post_init__(self):
        from pipesim.checks import check_instance, check_mapping, check_number

        check_instance(self.params, "HeldScrew(params=...)", RobotParams, "a RobotParams (e.g. load_params('table3'))")
        check_instance(self.point, "HeldScrew(point=...)", OperatingPoint, "an OperatingPoint(omega, alpha, ...)")
        self.speed_bandwidth = check_number(self.speed_bandwidth, "HeldScrew(speed_bandwidth=...)", positive=True)
        self.plant_options = check_mapping(self.plant_options, "HeldScrew(plant_options=...)")
        if self.model_edit is not None and not callable(self.model_edit):
            raise ConfigError(f"HeldScrew(model_edit=...) must be a function of the MjModel or None, "
                              f"got {self.model_edit!r}")
        opts = {"check_failures": False, **self.plant_options}
        self.plant = MujocoPlant(self.params, pipe=self.point.pipe, gravity=self.point.gravity, **opts)
        pl, m = self.plant, self.plant.model
        self.model, self.data, self.idx = m, pl.data, pl.idx
        w, a = self.point.omega, self.point.alpha
        m_phi, _, h_phi, _ = pl.analytic.terms_scalar(w, a, 0.0)
        kv = self.speed_bandwidth * m_phi
        m.actuator_gaintype[0] = mujoco.mjtGain.mjGAIN_FIXED
        m.actuator_gainprm[0, 0] = kv
        m.actuator_biastype[0] = mujoco.mjtBias.mjBIAS_AFFINE
        m.actuator_biasprm[0, :3] = (0.0, 0.0, -kv)
        # joint equalities steer_k = polycoef[0] + polycoef[1] * input: hold steer_k = alpha
        for k in range(3):
            e = m.equality(f"steer_{k}_follow").id
            m.eq_data[e, 0], m.eq_data[e, 1] = a, 0.0
        self._ctrl = (w + h_phi / kv, 0.0)
        self.dt = float(m.opt.timestep)
        if self.model_edit is not None:
            self.model_edit(m)

    # ------------------------------------------------------------------------------------------
    def start(self, settle: float | None = None, *, max_offset: float = 1e-6) -> None:
        """Reset to rolling at the operating point and run ``settle`` seconds [s] to steady motion.

        Default ``settle = min(0.3, max(0.05, 2 / omega))``: the leg (about 460 rad/s) and speed
        servo (50 1/s) transients are gone after 0.05 s, while the whirl, growing at about
        ``0.5 omega`` (alpha 0.3) to ``omega`` (alpha 0.8) 1/s, must not grow out of the linear
        range meanwhile. Raises ``ValueError`` if the stator's offset and tilt moved by more than
        ``max_offset`` [m] (:meth:`amplitude` of the change; under gravity the robot starts from
        its settled sag) during the settle: the motion is then not the steady one.
        """
        w, a = self.point.omega, self.point.alpha
        if settle is None:
            settle = min(0.3, max(0.05, 2.0 / w))
        self.plant.reset(np.array([0.0, w, a, 0.0]))
        self.plant._set_friction(a)          # Eq. 13 axle friction for the held alpha (constant)
        self.data.ctrl[:2] = self._ctrl
        start = self.transverse()
        self.advance(int(round(settle / self.dt)))
        amp = self.amplitude(start)
        if not amp <= max_offset:
            raise ValueError(f"steady screw motion not reached at {w:.4g} rad/s, alpha {a:g}: transverse "
                             f"amplitude {amp:.3g} m > {max_offset:g} m after {settle:g} s")

    def amplitude(self, ref: np.ndarray | None = None) -> float:
        """``sqrt(x^2 + y^2 + (L theta_x)^2 + (L theta_y)^2)`` [m]: stator offset and tilt (minus
        ``ref``, a :meth:`transverse` vector), ``L`` the ring spacing."""
        x, y, rx, ry = self.transverse() - (0.0 if ref is None else ref)
        L = self.params.ring_spacing
        return float(math.sqrt(x * x + y * y + (L * rx) ** 2 + (L * ry) ** 2))

    def advance(self, n: int) -> None:
        """``n`` physics steps (the plant's wall update moves the planes)."""
        pl, m, d = self.plant, self.model, self.data
        d.ctrl[:2] = self._ctrl
        if pl.wall_update == "native":
            mujoco.mj_step(m, d, n)
        else:
            for _ in range(n):
                pl._stale = True
                pl._place_walls(0.0)
                mujoco.mj_step(m, d)
        pl._stale = True

    def get_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """``(qpos, qvel, qacc_warmstart, time)`` copies."""
        d = self.data
        return d.qpos.copy(), d.qvel.copy(), d.qacc_warmstart.copy(), float(d.time)

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray, warm: np.ndarray | None = None,
                  time: float | None = None) -> None:
        """Set the state and place the wall planes on its wheels (the planes are not state)."""
        d = self.data
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        if warm is not None:
            d.qacc_warmstart[:] = warm
        if time is not None:
            d.time = time
        d.ctrl[:2] = self._ctrl
        self.plant._stale = True
        self.plant._place_walls(0.0)

    # ---- a tyre's tread (pipesim.tyres): state beside qpos, qvel --------------------------------
    def tread_slots(self) -> np.ndarray:
        """``userdata`` indices of the tread deflections (lateral, longitudinal, spin of each wheel,
        rotor wheels 0..2 then stator wheels; empty without a tyre)."""
        adr = self.plant._tyre_adr
        if adr is None:
            return np.zeros(0, dtype=int)
        from pipesim.multibody.native_walls import TYRE, TYRE_HEADER, TYRE_ROW

        return np.array([adr + TYRE_HEADER + TYRE_ROW * k + TYRE[f] for k in range(6)
                         for f in ("y_lat", "y_long", "y_spin")], dtype=int)

    def tread_labels(self) -> list[str]:
        """Labels of :meth:`tread_slots`, ``y:<wheel>:<direction>``."""
        if self.plant._tyre_adr is None:
            return []
        wheels = [f"rotor_wheel_{k}" for k in range(3)] + [f"stator_wheel_{k}" for k in range(3)]
        return [f"y:{w}:{f}" for w in wheels for f in ("lat", "long", "spin")]

    def tread(self) -> np.ndarray:
        """The tread deflections (as they wait for the next step to finish them) [m, m, rad]."""
        return self.data.userdata[self.tread_slots()].copy()

    def tread_snapshot(self) -> tuple[np.ndarray, np.ndarray]:
        """The whole ``userdata`` and ``sensordata`` (the law reads the last step's contact forces)."""
        return self.data.userdata.copy(), self.data.sensordata.copy()

    def restore_tread(self, snapshot: tuple[np.ndarray, np.ndarray], tread: np.ndarray) -> None:
        """``userdata`` and ``sensordata`` of ``snapshot``, the deflections replaced by ``tread``."""
        ud, sd = snapshot
        self.data.userdata[:] = ud
        self.data.sensordata[:] = sd
        self.data.userdata[self.tread_slots()] = tread
        self.plant._counter_end = self.data.userdata[self.plant._counter]

    def creep_coefficients(self) -> np.ndarray:
        """MuJoCo's viscous creep of each wheel's friction [N s/m] (6,: rotor wheels 0..2, stator
        wheels 0..2) at the current state: ``B / R`` of the contact's first friction row.

        MuJoCo's soft friction constraint asks for the acceleration ``a_ref = -B v`` with
        regulariser ``R``; in steady slip (constraint acceleration zero) its force is
        ``f = R^-1 a_ref = -(B / R) v``: a viscous creep law. (Both friction rows of a contact
        have the same ``B`` and ``R``.)"""
        m, d, ix = self.model, self.data, self.idx
        mujoco.mj_forward(m, d)
        self.plant._stale = False
        out = np.full(6, np.nan)
        for i in range(d.ncon):
            con = d.contact[i]
            b0, b1 = m.geom_bodyid[con.geom[0]], m.geom_bodyid[con.geom[1]]
            body = b0 if b0 in ix.wheel_bodies else b1
            k = int(np.flatnonzero(ix.wheel_bodies == body)[0])
            row = con.efc_address + 1
            out[k] = d.efc_KBIP[row, 1] / d.efc_R[row]
        return out

    # ------------------------------------------------------------------------------------------
    def transverse(self) -> np.ndarray:
        """Stator offset and tilt (4,): ``x, y`` [m] of the stator origin, tilt about world x, y [rad]."""
        q = self.data.qpos[self.idx.stator_qpos: self.idx.stator_qpos + 7]
        w, qx, qy, qz = q[3:7]
        # small-angle rotation vector of the stator quaternion
        s = 2.0 * math.copysign(1.0, w) if w != 0 else 2.0
        return np.array([q[0], q[1], s * qx, s * qy])
