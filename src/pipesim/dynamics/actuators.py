"""The motors' limits: a DC motor's torque-speed line behind a gear, at the joint.

A drive of gear ratio ``n`` with a motor of stall torque ``T_stall`` and no-load speed ``w_0``
(:class:`~pipesim.params.RobotParams` ``*_stall_torque``, ``*_no_load_speed``) gives at the joint,
``T_max = n T_stall`` and ``q_dot_0 = w_0 / n``. At full supply voltage the motor's torque runs
along the line ``T = T_max (1 - q_dot / q_dot_0)``, and its current limit is taken as the stall
current, so the torque the drive can give at joint speed ``q_dot`` is the band::

    max(-T_max, -T_max (1 + q_dot / q_dot_0))  <=  T  <=  min(T_max, T_max (1 - q_dot / q_dot_0))

(the box ``|T| <= T_max`` cut by the voltage line: driving with the motion the torque falls to
zero at the no-load speed; braking against it the full ``T_max`` is there). Without a no-load
speed the band is the box; without a stall torque the drive is unlimited. ``phi_dot`` is the
rotor drive's joint speed, ``alpha_dot`` the steering drive's.

Both plants apply these limits to every input they are given (at the state the interval starts
from) and count the intervals at the edge of the band (``plant.saturated``: clipped by the plant
or already by the runner; and ``motor_limits`` in their
``describe()``, hence in a run's manifest); :func:`pipesim.simulate.simulate` applies the same
band before the plant does and records the demand and each clipped sample (``T_m_demand``,
``T_m_saturated``, ...). Nothing is clipped unrecorded.
"""

from __future__ import annotations

import math

import numpy as np

from pipesim.params import RobotParams

__all__ = ["MotorLimits"]


class MotorLimits:
    """Torque bands of the two drives of ``params`` (module docstring).

    ``torque`` ``(T_m_max, T_s_max)`` [N m] and ``speed`` ``(phi_dot_0, alpha_dot_0)`` [rad/s]
    (``inf``: none). ``extra_box`` (a pair or None) intersects a further symmetric box (the
    runner's ``torque_limits``).
    """

    def __init__(self, params: RobotParams, extra_box: tuple[float, float] | None = None):
        tm, ts = params.torque_limits
        if extra_box is not None:
            tm, ts = min(tm, extra_box[0]), min(ts, extra_box[1])
        self.torque = (float(tm), float(ts))
        self.speed = tuple(float(v) for v in params.speed_limits)
        self.has_speed_line = any(math.isfinite(v) for v in self.speed)

    @property
    def active(self) -> bool:
        """Whether any limit applies."""
        return any(math.isfinite(v) for v in self.torque)

    def band_scalar(self, phid: float, ad: float) -> tuple[float, float, float, float]:
        """``(lo_m, hi_m, lo_s, hi_s)`` [N m] at joint speeds ``phid``, ``ad`` (floats)."""
        out = []
        for tmax, q0, qd in ((self.torque[0], self.speed[0], phid), (self.torque[1], self.speed[1], ad)):
            lo, hi = -tmax, tmax
            if q0 != math.inf:
                hi = min(hi, tmax * (1.0 - qd / q0))
                lo = max(lo, -tmax * (1.0 + qd / q0))
            out += [lo, hi]
        return out[0], out[1], out[2], out[3]

    def apply_scalar(self, x, u) -> tuple[float, float]:
        """``u`` (T_m, T_s) clipped to the bands at state ``x`` (phi, phi_dot, alpha, alpha_dot)."""
        lo0, hi0, lo1, hi1 = self.band_scalar(x[1], x[3])
        return min(max(u[0], lo0), hi0), min(max(u[1], lo1), hi1)

    def clip_scalar(self, x, u) -> tuple[float, float, bool, bool]:
        """``(T_m, T_s, at_m, at_s)``: :meth:`apply_scalar` and whether each input is at the edge of
        its band (saturated: clipped here, or already clipped to it by the caller)."""
        lo0, hi0, lo1, hi1 = self.band_scalar(x[1], x[3])
        a0, a1 = min(max(u[0], lo0), hi0), min(max(u[1], lo1), hi1)
        return a0, a1, not lo0 < a0 < hi0, not lo1 < a1 < hi1

    def _bands(self, x: np.ndarray):
        for tmax, q0, qd in ((self.torque[0], self.speed[0], x[..., 1]), (self.torque[1], self.speed[1], x[..., 3])):
            lo, hi = np.full(qd.shape, -tmax), np.full(qd.shape, tmax)
            if q0 != math.inf:
                hi = np.minimum(hi, tmax * (1.0 - qd / q0))
                lo = np.maximum(lo, -tmax * (1.0 + qd / q0))
            yield lo, hi

    def at_edge_array(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Whether each input of ``u`` (n, 2) at states ``x`` (n, 4) is at the edge of its band, (n, 2)."""
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        return np.stack([~((lo < u[..., j]) & (u[..., j] < hi)) for j, (lo, hi) in enumerate(self._bands(x))], axis=-1)

    def apply_array(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The same for a batch: ``x`` (n, 4), ``u`` (n, 2) -> (n, 2)."""
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        out = np.empty(np.broadcast_shapes(u.shape, x.shape[:-1] + (2,)))
        for j, (lo, hi) in enumerate(self._bands(x)):
            out[..., j] = np.clip(u[..., j], lo, hi)
        return out

    def describe(self) -> dict:
        """For manifests: joint-side torque limits [N m] and no-load speeds [rad/s] (None: none)."""
        f = (lambda v: v if math.isfinite(v) else None)
        return {"torque_max": [f(v) for v in self.torque], "no_load_speed": [f(v) for v in self.speed]}
