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
==========================  ======  ==================================================================
"""

from __future__ import annotations

import numpy as np

from pipesim.multibody.mjcf import model_pipe_radius
from pipesim.plants.base import ChannelRecorder

__all__ = ["MujocoChannelRecorder", "derive_channels", "channel_units", "WHEELS"]

WHEELS = ("rotor_0", "rotor_1", "rotor_2", "stator_0", "stator_1", "stator_2")
_CONTACT_BLOCK = 7     # found (1), force (3: normal first), linvel (3: normal first) per wheel


def channel_units() -> dict[str, str]:
    """Every channel of the MuJoCo plant beyond the standard ones, in column order, with its unit."""
    u: dict[str, str] = {}
    u.update({f"normal_force_{w}": "N" for w in WHEELS})
    u.update({f"slip_speed_{w}": "m/s" for w in WHEELS})
    u.update({"steer_spread": "rad", "steer_input_error": "rad"})
    u.update({f"leg_compression_{w}": "m" for w in WHEELS})
    u.update({"stator_tilt": "rad", "stator_offset": "m", "screw_slip": "m/s", "motor_torque": "N m",
              "steer_torque": "N m"})
    return u


def _views(plant):
    """Live memoryviews of the raw values: ``qpos`` and the contiguous contact-sensor blocks."""
    ix = plant.idx
    a0 = int(ix.sensor_contact[0])
    return memoryview(plant.data.qpos), memoryview(plant.data.sensordata[a0: a0 + 6 * _CONTACT_BLOCK])


def derive_channels(plant, raw: np.ndarray, x: np.ndarray, z_dot: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
    """Channels of :func:`channel_units` from ``raw`` (m, nq + 42): rows of ``qpos`` then the
    contact-sensor blocks, with the state ``x`` (m, 4), ``z_dot`` (m,) and inputs ``u`` (m, 2)."""
    ix, model = plant.idx, plant.model
    nq = model.nq
    q, s = raw[:, :nq], raw[:, nq:]
    out: dict[str, np.ndarray] = {}
    for j, w in enumerate(WHEELS):
        out[f"normal_force_{w}"] = s[:, _CONTACT_BLOCK * j + 1].copy()
    for j, w in enumerate(WHEELS):
        b = _CONTACT_BLOCK * j
        out[f"slip_speed_{w}"] = np.hypot(s[:, b + 5], s[:, b + 6])
    steer = q[:, ix.steer_qpos]
    out["steer_spread"] = steer.max(axis=1) - steer.min(axis=1)
    out["steer_input_error"] = np.abs(steer - q[:, [ix.input_qpos]]).max(axis=1)
    slides = np.concatenate([ix.rotor_slide_qpos, ix.stator_slide_qpos])
    comp = model.qpos_spring[slides][None, :] - q[:, slides]
    for j, w in enumerate(WHEELS):
        out[f"leg_compression_{w}"] = comp[:, j].copy()
    a = ix.stator_qpos
    quat = q[:, a + 3: a + 7]
    # body z axis against world z: cos(tilt) = 1 - 2 (qx^2 + qy^2), i.e. sin(tilt / 2) = |(qx, qy)| / |q|
    half = np.hypot(quat[:, 1], quat[:, 2]) / np.linalg.norm(quat, axis=1)
    out["stator_tilt"] = 2.0 * np.arcsin(np.minimum(half, 1.0))
    out["stator_offset"] = np.hypot(q[:, a], q[:, a + 1])
    out["screw_slip"] = z_dot - model_pipe_radius(model) * np.tan(x[:, 2]) * x[:, 1]
    lo = np.where(model.actuator_forcelimited.astype(bool), model.actuator_forcerange[:, 0], -np.inf)
    hi = np.where(model.actuator_forcelimited.astype(bool), model.actuator_forcerange[:, 1], np.inf)
    g = model.actuator_gear[:, 0]
    torque = np.clip(u * g[None, :2], lo[None, :2], hi[None, :2])
    out["motor_torque"], out["steer_torque"] = torque[:, 0].copy(), torque[:, 1].copy()
    return out


def current_channels(plant) -> dict[str, float]:
    """The channels of :func:`channel_units` now (one row of :func:`derive_channels`)."""
    qv, sv = _views(plant)
    raw = np.frombuffer(qv.tobytes() + sv.tobytes(), dtype=np.float64)[None, :]
    x = np.array([plant.state_tuple()])
    zd = np.array([plant.data.qvel[plant.idx.stator_dof + 2]])
    u = np.array([[plant.data.ctrl[0], plant.data.ctrl[1]]])
    return {k: float(v[0]) for k, v in derive_channels(plant, raw, x, zd, u).items()}


class MujocoChannelRecorder(ChannelRecorder):
    """:class:`~pipesim.plants.base.ChannelRecorder` of a :class:`~pipesim.plants.mujoco_plant.MujocoPlant`."""

    def __init__(self, plant):
        self._plant = plant
        self.units = channel_units()
        qv, sv = _views(plant)
        self._row = qv.nbytes + sv.nbytes
        self._buf = bytearray()
        append = self._buf.__iadd__      # appends a buffer's bytes in place
        plant_sample = plant.sample

        def sample():
            append(qv)
            append(sv)
            return plant_sample()

        self.sample = sample

    def channels(self, m: int, x: np.ndarray, z_dot: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
        rows = len(self._buf) // self._row
        if rows < m:
            raise ValueError(f"recorded {rows} rows of raw channels, {m} needed")
        raw = np.frombuffer(self._buf, dtype=np.float64, count=m * self._row // 8).reshape(m, -1)
        return derive_channels(self._plant, raw, x[:m], z_dot[:m], u[:m])
