"""The MuJoCo plant's further channels: wheel forces and slips, steering spread, legs, stator pose.

One definition serves both :meth:`MujocoPlant.channels` (the current values) and the columns of
a run's results (:class:`MujocoChannelRecorder`): at every control instant the recorder copies
the raw values (``qpos`` and the six wheels' contact-sensor blocks, 528 bytes on the shipped
model) into one growing buffer; :func:`derive_channels` computes every channel from the stacked
copies with numpy after the run.

Channels (``R``: the model's pipe radius; wheels ``rotor_0..2`` and ``stator_0..2``):

==========================  ======  ==================================================================
``normal_force_<wheel>``    N       normal force of the wheel's contact (contact sensor, last physics step)
``slip_speed_<wheel>``      m/s     tangential speed of the wheel's contact point relative to the wall
``steer_spread``            rad     max - min of the three steering angles (the differential's spread)
``steer_input_error``       rad     max over the legs of ``|steering angle - input angle alpha|``
``leg_compression_<leg>``   m       compression of the leg spring from its free length (k times it is
                                    the spring force; ``F_N / k`` at rest in a pipe of the nominal radius)
``stator_tilt``             rad     angle between the stator's axis and the pipe axis (world z)
``stator_offset``           m       distance of the stator origin from the pipe axis
``screw_slip``              m/s     axial slip ``z_dot - R tan(alpha) phi_dot`` (Eq. 1's rolling residual)
``motor_torque``            N m     torque the rotor motor applies for the interval starting there
``steer_torque``            N m     torque the steering motor applies (both after the plant's actuator limits)
``wheel_angle_<wheel>``     rad     azimuth of the wheel centre about the pipe axis (the frame of a
                                    deposit's ``angle``), unwrapped along the run
``wheel_z_<wheel>``         m       axial position of the wheel centre (the wheel paths)
==========================  ======  ==================================================================

In a pipe with deposits or weld beads, also (per wheel, from its strongest obstacle contact):

==========================  ======  ==================================================================
``obstacle_force_<wheel>``  N       normal force of the wheel on a deposit or bead (0: no contact)
``deposit_<wheel>``         1       index (in the pipe file) of the deposit touched, -1 if none
``bead_<wheel>``            1       index of the weld bead touched, -1 if none
==========================  ======  ==================================================================

In a pipe with friction zones, also:

==========================  ======  ==================================================================
``wall_friction_<wheel>``   1       friction coefficient of the wheel's wall contact (the zone under
                                    the plane's anchor point; the robot's ``wall_friction`` elsewhere),
                                    as last written (native update: for the next physics step;
                                    Python update: for the last one)
==========================  ======  ==================================================================

The wheel positions and forces come from sensors, which after ``mj_step`` describe the state
one physics step before the control instant (as the normal forces always did).
"""

from __future__ import annotations

import weakref

import numpy as np

from pipesim.multibody.mjcf import model_pipe_radius
from pipesim.plants.base import ChannelRecorder

__all__ = ["MujocoChannelRecorder", "derive_channels", "channel_units", "WHEELS"]

WHEELS = ("rotor_0", "rotor_1", "rotor_2", "stator_0", "stator_1", "stator_2")
_CONTACT_BLOCK = 7     # found (1), force (3: normal first), linvel (3: normal first) per wheel
_OBSTACLE_BLOCK = 7    # found (1), force (3: normal first), pos (3: world) per wheel


def channel_units(obstacles: bool = False, zones: bool = False) -> dict[str, str]:
    """Every channel of the MuJoCo plant beyond the standard ones, in column order, with its unit
    (``obstacles``: a pipe with deposits or weld beads; ``zones``: with friction zones)."""
    u: dict[str, str] = {}
    u.update({f"normal_force_{w}": "N" for w in WHEELS})
    u.update({f"slip_speed_{w}": "m/s" for w in WHEELS})
    u.update({"steer_spread": "rad", "steer_input_error": "rad"})
    u.update({f"leg_compression_{w}": "m" for w in WHEELS})
    u.update({"stator_tilt": "rad", "stator_offset": "m", "screw_slip": "m/s", "motor_torque": "N m",
              "steer_torque": "N m"})
    u.update({f"wheel_angle_{w}": "rad" for w in WHEELS})
    u.update({f"wheel_z_{w}": "m" for w in WHEELS})
    if obstacles:
        u.update({f"obstacle_force_{w}": "N" for w in WHEELS})
        u.update({f"deposit_{w}": "1" for w in WHEELS})
        u.update({f"bead_{w}": "1" for w in WHEELS})
    if zones:
        u.update({f"wall_friction_{w}": "1" for w in WHEELS})
    return u


def _views(plant):
    """Live memoryviews of the raw values: ``qpos``, the contiguous contact-sensor blocks and, in a
    pipe with friction zones, the six wall coefficients (in ``userdata``)."""
    ix = plant.idx
    a0 = int(ix.sensor_contact[0])
    views = [memoryview(plant.data.qpos), memoryview(plant.data.sensordata[a0:])]
    adr = getattr(plant, "_zone_mu_adr", None)
    if adr is not None:
        views.append(memoryview(plant.data.userdata[adr: adr + 6]))
    return views


class _Layout:
    """Addresses and constants of one plant's model that the channels need (computed once)."""

    def __init__(self, plant):
        ix, model = plant.idx, plant.model
        self.nq = model.nq
        self.steer = np.asarray(ix.steer_qpos, dtype=np.intp)
        self.input = int(ix.input_qpos)
        self.slides = np.concatenate([ix.rotor_slide_qpos, ix.stator_slide_qpos]).astype(np.intp)
        self.spring = model.qpos_spring[self.slides].copy()
        self.stator = int(ix.stator_qpos)
        self.radius = model_pipe_radius(model)
        limited = model.actuator_forcelimited[:2].astype(bool)
        self.lo = np.where(limited, model.actuator_forcerange[:2, 0], -np.inf)
        self.hi = np.where(limited, model.actuator_forcerange[:2, 1], np.inf)
        self.gear = model.actuator_gear[:2, 0].copy()
        a0 = int(ix.sensor_contact[0])
        self.pos0 = int(model.sensor("rotor_wheel_0_pos").adr[0]) - a0
        self.obstacles = plant.pipe.deposits or plant.pipe.weld_beads
        self.obs0 = int(model.sensor("rotor_wheel_0_obstacle").adr[0]) - a0 if self.obstacles else -1
        self.pipe, self.params = plant.pipe, plant.params
        self.zones = getattr(plant, "_zone_mu_adr", None) is not None


def identify_obstacles(pipe, params, pos: np.ndarray, found: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(deposit index, bead index)`` arrays (shape of ``found``; -1: none) of obstacle contacts at
    world points ``pos`` (..., 3) [m] where ``found > 0``: the deposit or bead whose footprint, in
    units of its half extents, is nearest the contact point (deposits never overlap)."""
    shape = found.shape
    dep = np.full(shape, -1, dtype=float)
    bead = np.full(shape, -1, dtype=float)
    hit = found > 0
    if not hit.any():
        return dep, bead
    p = pos[hit]
    ang, z = np.arctan2(p[:, 1], p[:, 0]), p[:, 2]
    best = np.full(ang.shape, np.inf)
    which = np.full(ang.shape, -1)
    kind = np.zeros(ang.shape, dtype=int)
    for i, d in enumerate(pipe.deposits):
        da = np.remainder(ang - d.angle + np.pi, 2 * np.pi) - np.pi
        dist = np.hypot((z - d.z) / (0.5 * d.length), da / (0.5 * d.width))
        better = dist < best
        best[better], which[better], kind[better] = dist[better], i, 0
    for i, b in enumerate(pipe.weld_beads):
        dist = np.abs(z - b.z) / (0.5 * b.width)
        better = dist < best
        best[better], which[better], kind[better] = dist[better], i, 1
    dv, bv = dep[hit], bead[hit]
    dv[kind == 0] = which[kind == 0]
    bv[kind == 1] = which[kind == 1]
    dep[hit], bead[hit] = dv, bv
    return dep, bead


_LAYOUTS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _layout(plant) -> _Layout:
    lay = _LAYOUTS.get(plant)
    if lay is None:
        lay = _LAYOUTS[plant] = _Layout(plant)
    return lay


def derive_channels(plant, raw: np.ndarray, x: np.ndarray, z_dot: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
    """Channels of :func:`channel_units` from ``raw`` (m, nq + 42): rows of ``qpos`` then the
    contact-sensor blocks, with the state ``x`` (m, 4), ``z_dot`` (m,) and inputs ``u`` (m, 2)."""
    lay = _layout(plant)
    m = raw.shape[0]
    q = raw[:, :lay.nq]
    sens = raw[:, lay.nq: raw.shape[1] - 6 if lay.zones else raw.shape[1]]
    s = sens[:, :6 * _CONTACT_BLOCK].reshape(m, len(WHEELS), _CONTACT_BLOCK)
    wpos = sens[:, lay.pos0: lay.pos0 + 18].reshape(m, len(WHEELS), 3)
    normal = s[:, :, 1].copy()
    slip = np.hypot(s[:, :, 5], s[:, :, 6])
    steer = q[:, lay.steer]
    comp = lay.spring - q[:, lay.slides]
    a = lay.stator
    quat = q[:, a + 3: a + 7]
    # body z axis against world z: cos(tilt) = 1 - 2 (qx^2 + qy^2), i.e. sin(tilt / 2) = |(qx, qy)| / |q|
    half = np.hypot(quat[:, 1], quat[:, 2]) / np.sqrt(np.einsum("ij,ij->i", quat, quat))
    torque = np.clip(u * lay.gear, lay.lo, lay.hi)
    out: dict[str, np.ndarray] = {}
    for j, w in enumerate(WHEELS):
        out[f"normal_force_{w}"] = normal[:, j]
    for j, w in enumerate(WHEELS):
        out[f"slip_speed_{w}"] = slip[:, j]
    out["steer_spread"] = steer.max(axis=1) - steer.min(axis=1)
    out["steer_input_error"] = np.abs(steer - q[:, lay.input, None]).max(axis=1)
    for j, w in enumerate(WHEELS):
        out[f"leg_compression_{w}"] = comp[:, j]
    out["stator_tilt"] = 2.0 * np.arcsin(np.minimum(half, 1.0))
    out["stator_offset"] = np.hypot(q[:, a], q[:, a + 1])
    out["screw_slip"] = z_dot - lay.radius * np.tan(x[:, 2]) * x[:, 1]
    out["motor_torque"], out["steer_torque"] = torque[:, 0], torque[:, 1]
    ang = np.unwrap(np.arctan2(wpos[:, :, 1], wpos[:, :, 0]), axis=0)
    for j, w in enumerate(WHEELS):
        out[f"wheel_angle_{w}"] = ang[:, j]
    for j, w in enumerate(WHEELS):
        out[f"wheel_z_{w}"] = wpos[:, j, 2].copy()
    if lay.obstacles:
        ob = sens[:, lay.obs0: lay.obs0 + 6 * _OBSTACLE_BLOCK].reshape(m, len(WHEELS), _OBSTACLE_BLOCK)
        dep, bead = identify_obstacles(lay.pipe, lay.params, ob[:, :, 4:7], ob[:, :, 0])
        for j, w in enumerate(WHEELS):
            out[f"obstacle_force_{w}"] = ob[:, j, 1].copy()
        for j, w in enumerate(WHEELS):
            out[f"deposit_{w}"] = dep[:, j]
        for j, w in enumerate(WHEELS):
            out[f"bead_{w}"] = bead[:, j]
    if lay.zones:
        for j, w in enumerate(WHEELS):
            out[f"wall_friction_{w}"] = raw[:, raw.shape[1] - 6 + j].copy()
    return out


def current_channels(plant) -> dict[str, float]:
    """The channels of :func:`channel_units` now (one row of :func:`derive_channels`)."""
    raw = np.frombuffer(b"".join(v.tobytes() for v in _views(plant)), dtype=np.float64)[None, :]
    x = np.array([plant.state_tuple()])
    zd = np.array([plant.data.qvel[plant.idx.stator_dof + 2]])
    u = plant.data.ctrl[None, :2]
    return {k: v.item() for k, v in derive_channels(plant, raw, x, zd, u).items()}


class MujocoChannelRecorder(ChannelRecorder):
    """:class:`~pipesim.plants.base.ChannelRecorder` of a :class:`~pipesim.plants.mujoco_plant.MujocoPlant`."""

    def __init__(self, plant):
        self._plant = plant
        self.units = channel_units(bool(plant.pipe.deposits or plant.pipe.weld_beads),
                                   getattr(plant, "_zone_mu_adr", None) is not None)
        views = _views(plant)
        self._row = sum(v.nbytes for v in views)
        self._buf = bytearray()
        append = self._buf.__iadd__      # appends a buffer's bytes in place
        plant_sample = plant.sample
        if len(views) == 2:
            qv, sv = views

            def sample():
                append(qv)
                append(sv)
                return plant_sample()
        else:
            qv, sv, fv = views

            def sample():
                append(qv)
                append(sv)
                append(fv)
                return plant_sample()

        self.sample = sample

    def channels(self, m: int, x: np.ndarray, z_dot: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
        rows = len(self._buf) // self._row
        if rows < m:
            raise ValueError(f"recorded {rows} rows of raw channels, {m} needed")
        raw = np.frombuffer(self._buf, dtype=np.float64, count=m * self._row // 8).reshape(m, -1)
        return derive_channels(self._plant, raw, x[:m], z_dot[:m], u[:m])
