"""The tyre's rows for the native callback, and a single-wheel bench that measures the law in MuJoCo.

:func:`tyre_rows` writes the configuration of each wheel's tyre (:mod:`pipesim.tyres`) in the
layout the native callback reads (:data:`pipesim.multibody.native_walls.TYRE_FIELDS`); the MuJoCo
plant and the bench use it alike.

:class:`TyreBench` is one sphere wheel on a flat wall (the plane z = 0), pressed down by a constant
force, on a carriage whose lateral (x), longitudinal (y), yaw (spin about the normal) and wheel-spin
velocities are imposed by stiff velocity servos: so it imposes creepages and reads the forces the
wall puts on the wheel back from the servos' reactions (MuJoCo's dynamics, not the callback's own
numbers). :meth:`TyreBench.hold` instead pushes the standing wheel sideways with a constant force
and measures how fast it creeps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from pipesim.multibody.mjcf import TYRE_DIRECTIONS, tyre_gears
from pipesim.multibody.native_walls import MAGIC, NUSERDATA, OFFSETS, TYRE, TYRE_HEADER, TYRE_ROW, tyre_block_size
from pipesim.tyres import Tyre, tyre_of

__all__ = ["WHEEL_NAMES", "WALL_NAMES", "tyre_rows", "TyreBench", "BenchReading"]

WHEEL_NAMES = tuple(f"rotor_wheel_{k}" for k in range(3)) + tuple(f"stator_wheel_{k}" for k in range(3))
WALL_NAMES = tuple(f"wall_rotor_{k}" for k in range(3)) + tuple(f"wall_stator_{k}" for k in range(3))


def _row(model: mujoco.MjModel, wheel: str, refsite: str, tyre: Tyre, rolling_axis: int, normal_adr: int) -> np.ndarray:
    r = np.zeros(TYRE_ROW)
    for d in TYRE_DIRECTIONS:
        r[TYRE[f"act_{d}"]] = model.actuator(f"{wheel}_tyre_{d}").id
    r[TYRE["site"]] = model.site(f"{wheel}_centre").id
    r[TYRE["refsite"]] = model.site(refsite).id
    r[TYRE["rolling_axis"]] = rolling_axis
    r[TYRE["normal_adr"]] = normal_adr
    r[TYRE["c_lat"]], r[TYRE["c_long"]], r[TYRE["c_spin"]] = tyre.lateral, tyre.longitudinal, tyre.spin
    r[TYRE["sigma"]], r[TYRE["f_ref"]], r[TYRE["mu"]] = tyre.relaxation_length, tyre.normal_force, tyre.friction
    r[TYRE["pivot"]], r[TYRE["hertz"]] = tyre.pivot_length, float(tyre.hertz_scaling)
    return r


def _block(rows: list[np.ndarray]) -> np.ndarray:
    head = np.array([len(rows), math.nan])        # the time of the last call: none yet
    return np.concatenate([head, *rows])


def tyre_rows(model: mujoco.MjModel, params, *, wheels=WHEEL_NAMES, walls=WALL_NAMES) -> np.ndarray:
    """The tyre block ``(tyre_block_size(6),)`` of the robot's six wheels (rotor wheels roll along
    their wall frame's y, stator wheels along its x; the normal force is each wheel's wall-contact
    sensor, the previous step's)."""
    rows = []
    for wheel, wall in zip(wheels, walls):
        rotor = wheel.startswith("rotor")
        radius = params.wheel_radius if rotor else params.stator_wheel_radius
        tyre = tyre_of(params, wheel_radius=radius)
        adr = int(model.sensor(f"{wheel}_contact").adr[0]) + 1   # found, then the normal force
        rows.append(_row(model, wheel, f"{wall}_frame", tyre, 1 if rotor else 0, adr))
    out = _block(rows)
    assert out.size == tyre_block_size(len(rows))
    return out


@dataclass(frozen=True)
class BenchReading:
    """What the bench measured over the last ``window`` [s] of a run (means).

    ``creepages`` ``(nu_y, nu_x, psi)`` [-, -, 1/m] and ``speed`` ``V`` [m/s] from the wheel's
    velocities; ``forces`` ``(F_y, F_x, M_z)`` [N, N, N m] the wall's on the wheel, from the
    carriage's dynamics (``M qacc`` less the servos' forces; ``F_y, F_x`` NaN while a yaw rate is
    imposed, when the turning servo targets are not steady); ``callback_forces`` the same as the callback last applied them;
    ``normal_force`` [N]; ``creep_speed`` [m/s] the lateral speed (for :meth:`TyreBench.hold`).
    """

    creepages: tuple[float, float, float]
    speed: float
    forces: tuple[float, float, float]
    callback_forces: tuple[float, float, float]
    normal_force: float
    creep_speed: float


class TyreBench:
    """One wheel of radius ``wheel_radius`` [m] with ``tyre`` on a flat wall (see the module docstring).

    The callback is the plant's (:mod:`pipesim.multibody.native_walls`); it must be available.
    """

    def __init__(self, tyre: Tyre, *, wheel_radius: float, timestep: float = 5e-4, servo_gain: float = 1e5):
        from pipesim.multibody import native_walls

        ok, why = native_walls.available()
        if not ok:
            raise RuntimeError(f"the tyre bench needs the native callback: {why}")
        self.tyre, self.r = tyre, float(wheel_radius)
        spec = mujoco.MjSpec()
        spec.option.timestep = timestep
        spec.option.gravity = [0.0, 0.0, 0.0]
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        wb = spec.worldbody
        wb.add_geom(name="wall", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], condim=1,
                    solref=[0.001, 1.0])
        # the wall's frame sits under the wheel and turns with its heading (a mocap body, moved
        # before each step), as the robot's wall planes follow their legs: x the axle, y the rolling
        # direction; its origin is the contact point, whose speed is the rolling speed
        wb.add_body(name="wall_frame_body", mocap=True).add_site(name="wall_frame", pos=[0, 0, 0])
        car = wb.add_body(name="carriage", pos=[0, 0, self.r])
        car.mass, car.inertia = 0.5, [1e-4, 1e-4, 1e-4]
        for name, kind, axis in (("bench_x", "slide", [1, 0, 0]), ("bench_y", "slide", [0, 1, 0]),
                                 ("bench_z", "slide", [0, 0, 1]), ("bench_yaw", "hinge", [0, 0, 1])):
            car.add_joint(name=name, type=getattr(mujoco.mjtJoint, f"mjJNT_{kind.upper()}"), axis=axis)
        wheel = car.add_body(name="wheel")
        wheel.mass, wheel.inertia = 0.01, [1e-7, 1e-7, 1e-7]
        wheel.add_joint(name="bench_spin", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1, 0, 0])
        wheel.add_geom(name="wheel", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[self.r, 0, 0], condim=1,
                       solref=[0.001, 1.0])
        wheel.add_site(name="wheel_centre", pos=[0, 0, 0])
        spec.add_actuator(name="press", target="bench_z", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        for j in ("bench_x", "bench_y", "bench_yaw", "bench_spin"):
            a = spec.add_actuator(name=f"drive_{j[6:]}", target=j, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            gain = servo_gain * (self.r**2 if j in ("bench_yaw", "bench_spin") else 1.0)
            a.gainprm = [gain] + [0.0] * 9
            a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
            a.biasprm = [0.0, 0.0, -gain] + [0.0] * 7
        for d, gear in tyre_gears(self.r, axle_along_x=True).items():
            a = spec.add_actuator(name=f"wheel_tyre_{d}", trntype=mujoco.mjtTrn.mjTRN_SITE, target="wheel_centre",
                                  refsite="wall_frame", gear=gear)
            a.gainprm = [0.0] * 10
            a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        spec.add_sensor(name="wheel_contact", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=mujoco.mjtObj.mjOBJ_GEOM,
                        objname="wheel", reftype=mujoco.mjtObj.mjOBJ_GEOM, refname="wall", intprm=[3, 0, 1])
        spec.nuserdata = NUSERDATA + tyre_block_size(1)
        self.model = m = spec.compile()
        self.data = mujoco.MjData(m)
        self._ud = np.zeros(m.nuserdata)
        self._ud[OFFSETS["magic"]] = MAGIC
        self._ud[OFFSETS["tyres"]] = NUSERDATA
        adr = int(m.sensor("wheel_contact").adr[0]) + 1
        self._ud[NUSERDATA:] = _block([_row(m, "wheel", "wall_frame", tyre, 1, adr)])
        self._row = NUSERDATA + TYRE_HEADER
        self._act = {n: m.actuator(n).id for n in ("press", "drive_x", "drive_y", "drive_yaw", "drive_spin",
                                                    "wheel_tyre_lat", "wheel_tyre_long", "wheel_tyre_spin")}
        self._dof = {n: int(m.joint(n).dofadr[0]) for n in ("bench_x", "bench_y", "bench_z", "bench_yaw", "bench_spin")}

    def _reset(self, normal_force: float) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.userdata[:] = self._ud
        d.ctrl[self._act["press"]] = -normal_force
        # seated: the sphere sinks into the soft wall until the contact carries the press force
        for _ in range(400):
            mujoco.mj_step(m, d)

    def _read(self, window: float, steps: int, *, follow: tuple[float, float] | None = None) -> BenchReading:
        """Step ``steps`` times; with ``follow = (v_lat, V)`` the x/y servos' targets turn with the
        wheel's heading (yaw angle ``theta``), so the imposed speeds are the wheel frame's."""
        m, d, dof, act = self.model, self.data, self._dof, self._act
        yaw_q = int(m.joint("bench_yaw").qposadr[0])
        x_q = int(m.joint("bench_x").qposadr[0])          # bench_y follows it
        M = np.zeros((m.nv, m.nv))
        # while the wheel turns, the x/y servos' targets turn and their implicit forces are not
        # steady: the lateral and longitudinal reactions are then not read (NaN), the moment is
        turning = d.ctrl[act["drive_yaw"]] != 0.0
        rows = []
        for _ in range(steps):
            # the heading at the end of the step, where the implicit servos meet their targets
            th = d.qpos[yaw_q] + m.opt.timestep * d.qvel[dof["bench_yaw"]]
            c, s = math.cos(th), math.sin(th)
            if follow is not None:
                d.ctrl[act["drive_x"]] = follow[0] * c - follow[1] * s
                d.ctrl[act["drive_y"]] = follow[0] * s + follow[1] * c
            h0 = 0.5 * d.qpos[yaw_q]
            d.mocap_quat[0] = [math.cos(h0), 0.0, 0.0, math.sin(h0)]
            d.mocap_pos[0] = [d.qpos[x_q], d.qpos[x_q + 1], 0.0]    # under the wheel: the contact point
            mujoco.mj_step(m, d)
            th = d.qpos[yaw_q]
            c, s = math.cos(th), math.sin(th)
            vx, vy, w_n, w_s = (d.qvel[dof[k]] for k in ("bench_x", "bench_y", "bench_yaw", "bench_spin"))
            v_lat, v_roll = vx * c + vy * s, -vx * s + vy * c
            slip_long = v_roll + w_s * self.r          # the wheel's material at the contact, along the heading
            # the wall's force from the carriage's dynamics: M qacc less the servos' forces as the
            # implicit step applied them, gain (target - v+) (the press and the normal contact act along z)
            mujoco.mj_fullM(m, d, M)
            tau = M @ d.qacc
            servo = {}
            for k in ("bench_x", "bench_y", "bench_yaw"):
                i = act[f"drive_{k[6:]}"]
                servo[k] = (m.actuator_gainprm[i, 0] * d.ctrl[i] + m.actuator_biasprm[i, 0]
                            + m.actuator_biasprm[i, 2] * d.qvel[dof[k]])
            fx, fy = tau[dof["bench_x"]] - servo["bench_x"], tau[dof["bench_y"]] - servo["bench_y"]
            f_lat, f_long = (fx * c + fy * s, -fx * s + fy * c) if follow is None or not turning else (math.nan,) * 2
            m_z = tau[dof["bench_yaw"]] - servo["bench_yaw"]
            cb = d.userdata[self._row + np.array([TYRE["f_lat"], TYRE["f_long"], TYRE["m_spin"]])]
            rows.append([v_lat, slip_long, w_n, abs(v_roll), f_lat, f_long, m_z, *cb,
                         d.userdata[self._row + TYRE["normal"]]])
        a = np.mean(np.array(rows)[-max(1, int(round(window / m.opt.timestep))):], axis=0)
        V = a[3]
        cr = (a[0] / V, a[1] / V, a[2] / V) if V > 0 else (math.nan,) * 3
        return BenchReading(creepages=tuple(float(c) for c in cr), speed=float(V),
                            forces=(float(a[4]), float(a[5]), float(a[6])),
                            callback_forces=(float(a[7]), float(a[8]), float(a[9])),
                            normal_force=float(a[10]), creep_speed=float(a[0]))

    def roll(self, creepages, *, speed: float, normal_force: float, duration: float = 0.1,
             window: float = 0.02) -> BenchReading:
        """Roll at ``speed`` [m/s] along y with imposed ``creepages`` ``(nu_y, nu_x, psi)``: lateral speed
        ``nu_y V``, wheel spin ``-(1 - nu_x) V / r`` (so the contact slips at ``nu_x V``), yaw rate
        ``psi V``; pressed with ``normal_force`` [N]. Means over the last ``window`` s of ``duration``."""
        nu_y, nu_x, psi = (float(c) for c in creepages)
        self._reset(normal_force)
        d, act = self.data, self._act
        d.ctrl[act["drive_yaw"]] = psi * speed
        d.ctrl[act["drive_spin"]] = -(1.0 - nu_x) * speed / self.r
        return self._read(window, int(round(duration / self.model.opt.timestep)), follow=(nu_y * speed, speed))

    def hold(self, side_force: float, *, normal_force: float, duration: float = 1.0, window: float = 0.5) -> BenchReading:
        """The standing wheel pushed along its axle by ``side_force`` [N] (the lateral servo off, the
        others holding zero speed): ``creep_speed`` is its mean lateral speed over the last ``window`` s."""
        self._reset(normal_force)
        m, act = self.model, self._act
        i = act["drive_x"]
        gain, bias = m.actuator_gainprm[i].copy(), m.actuator_biasprm[i].copy()
        m.actuator_gainprm[i, 0] = 0.0                    # the lateral servo becomes a constant force
        m.actuator_biasprm[i, :3] = [side_force, 0.0, 0.0]
        try:
            return self._read(window, int(round(duration / m.opt.timestep)))
        finally:
            m.actuator_gainprm[i], m.actuator_biasprm[i] = gain, bias


def bench_of(params, *, ring: str = "rotor", **kwargs) -> TyreBench:
    """A bench with the tyre of a parameter set's rotor (or stator) wheels."""
    r = params.wheel_radius if ring == "rotor" else params.stator_wheel_radius
    tyre = tyre_of(params, wheel_radius=r)
    if tyre is None:
        raise ValueError(f"parameter set {params.name!r} has tyre_law 'rigid': no tyre to put on the bench")
    return TyreBench(tyre, wheel_radius=r, **kwargs)
