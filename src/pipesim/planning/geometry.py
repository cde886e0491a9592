"""Wheels and deposits on the unrolled pipe wall: the (z, theta) plane.

A point of the wall is its axial position ``z`` [m] (pipe frame: the robot's stator origin starts
at ``z = 0``) and its azimuth ``theta`` [rad] (the frame of ``phi``). Distances on the wall are
measured in metres on the unrolled cylinder: ``dz`` axially and ``rho * dtheta`` around
(``rho`` the pipe radius); the wall's curvature across the wheel's footprint is neglected
(footprints of about 10 mm on a 110 mm radius: the chord differs from the arc by < 0.1 %).

Wheel layout (:class:`WheelLayout`, as the MJCF builder places the wheels): three rotor wheels
at one axial station ``ring_spacing`` ahead of the stator origin, at azimuths
``phi + 2 pi k / 3``; three stator wheels at the stator origin on fixed lines
``theta = 2 pi k / 3`` (the stator does not turn).

Footprints. A deposit covers, on the wall, an ellipse (``cap``, ``ellipsoid``) or a rectangle
(``box``) of axial size ``length`` and angular size ``width`` around its centre; it is treated as
``height`` tall over all of it (exact for the box, conservative for the cap and ellipsoid). The
wheel touches it when its rim at the deposit's height reaches the footprint: for a wheel of radius
``r`` (the MuJoCo plant's collision sphere) that is within ``reach(h) = sqrt(2 r h - h^2)`` of
the contact point (``r`` for ``h >= r``), in every direction along the wall. The **clearance** of
a wheel from a deposit is the wall distance from the contact point to the footprint minus that
reach (negative: the wheel overlaps the deposit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipesim.pipe import Deposit, Pipe

__all__ = ["WheelLayout", "wheel_reach", "deposit_distance", "clearance", "wrap_angle", "N_WHEELS"]

#: Wheels per ring (the MJCF model has three legs per ring, 120 degrees apart).
N_WHEELS = 3


def wrap_angle(a):
    """Angle(s) wrapped into [-pi, pi)."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class WheelLayout:
    """Where the wheels touch the wall.

    ``radius`` pipe radius rho [m] (the seated robot's ``R``), ``ring_spacing`` axial distance
    stator ring -> rotor ring [m], ``wheel_radius`` rotor wheel radius [m],
    ``stator_wheel_radius`` [m].
    """

    radius: float
    ring_spacing: float
    wheel_radius: float
    stator_wheel_radius: float

    @classmethod
    def of(cls, params, pipe: Pipe, *, where: str = "WheelLayout.of") -> "WheelLayout":
        """The layout of the robot ``params`` seated in ``pipe`` (its radius, or ``R = b + r``);
        ``where`` names the caller in a refusal of either."""
        from pipesim.checks import check_instance
        from pipesim.params import RobotParams

        check_instance(params, f"{where}(params=...)", RobotParams, "a RobotParams (load_params('table3'))")
        if params.n_wheels != N_WHEELS:
            from pipesim.errors import ParameterError

            raise ParameterError(f"{where}: the planner's robot has {N_WHEELS} wheels per ring (the MJCF's), got "
                                 f"n_wheels {params.n_wheels}")
        pipe = Pipe.parse(pipe, where=f"{where}(pipe=...)")
        return cls(radius=float(pipe.radius_for(params)), ring_spacing=float(params.ring_spacing),
                   wheel_radius=float(params.wheel_radius), stator_wheel_radius=float(params.stator_wheel_radius))

    @property
    def offsets(self) -> np.ndarray:
        """Azimuth offsets of the wheels of a ring, ``2 pi k / 3`` [rad], shape (3,)."""
        return 2.0 * math.pi * np.arange(N_WHEELS) / N_WHEELS

    def rotor_paths(self, z, phi) -> tuple[np.ndarray, np.ndarray]:
        """Rotor wheel contact points for stator positions ``z`` [m] and rotor angles ``phi`` [rad]
        (shape (n,)): ``(z_w, theta)`` each of shape (n, 3)."""
        z = np.asarray(z, dtype=float)
        phi = np.asarray(phi, dtype=float)
        return (np.repeat((z + self.ring_spacing)[:, None], N_WHEELS, axis=1),
                phi[:, None] + self.offsets[None, :])

    def stator_paths(self, z) -> tuple[np.ndarray, np.ndarray]:
        """Stator wheel contact points for stator positions ``z`` (n,): ``(z, theta)``, each (n, 3)."""
        z = np.asarray(z, dtype=float)
        return np.repeat(z[:, None], N_WHEELS, axis=1), np.broadcast_to(self.offsets, (z.size, N_WHEELS)).copy()


def wheel_reach(wheel_radius: float, height: float) -> float:
    """How far along the wall [m] a wheel of radius ``wheel_radius`` reaches a deposit ``height`` tall:
    ``sqrt(2 r h - h^2)``, or ``r`` when ``h >= r``."""
    h = min(height, wheel_radius)
    return math.sqrt(max(2.0 * wheel_radius * h - h * h, 0.0))


def _ellipse_distance(y0: np.ndarray, y1: np.ndarray, e0: float, e1: float) -> np.ndarray:
    """Unsigned distance from points ``(y0, y1)`` (first quadrant, arrays) to the ellipse of
    semi-axes ``e0 >= e1`` (Eberly's method: bisection on the Lagrange parameter, 64 halvings)."""
    d = np.empty_like(y0)
    both = (y0 > 0) & (y1 > 0)
    if both.any():
        a0, a1 = y0[both], y1[both]
        z0, z1 = a0 / e0, a1 / e1
        g = z0 * z0 + z1 * z1 - 1.0
        r0 = (e0 / e1) ** 2
        n0 = r0 * z0
        s0 = z1 - 1.0
        s1 = np.where(g < 0, 0.0, np.hypot(n0, z1) - 1.0)
        for _ in range(64):
            s = 0.5 * (s0 + s1)
            ratio0, ratio1 = n0 / (s + r0), z1 / (s + 1.0)
            gs = ratio0 * ratio0 + ratio1 * ratio1 - 1.0
            pos = gs > 0
            s0 = np.where(pos, s, s0)
            s1 = np.where(pos, s1, s)
        s = 0.5 * (s0 + s1)
        x0 = r0 * a0 / (s + r0)
        x1 = a1 / (s + 1.0)
        d[both] = np.hypot(x0 - a0, x1 - a1)
    on0 = (~both) & (y1 > 0)          # y0 == 0
    d[on0] = np.abs(y1[on0] - e1)
    on1 = (~both) & ~(y1 > 0)          # y1 == 0
    if on1.any():
        a0 = y0[on1]
        lim = (e0 * e0 - e1 * e1) / e0
        x0 = np.minimum(e0 * e0 * a0 / (e0 * e0 - e1 * e1) if e0 > e1 else np.full_like(a0, e0), e0)
        inner = a0 < lim
        x1 = e1 * np.sqrt(np.clip(1.0 - (x0 / e0) ** 2, 0.0, None))
        d[on1] = np.where(inner, np.hypot(x0 - a0, x1), np.abs(a0 - e0))
    return d


#: Distance from a footprint [m] within which the distance to an elliptic footprint is exact.
EXACT_WITHIN = 0.05


def deposit_distance(dep: Deposit, z, theta, radius: float) -> np.ndarray:
    """Signed wall distance [m] from points ``(z, theta)`` to the footprint of ``dep``
    (negative inside), for a pipe of radius ``radius``. Any array shapes that broadcast.
    Exact up to :data:`EXACT_WITHIN` from an elliptic footprint, a lower bound beyond."""
    z, theta = np.broadcast_arrays(np.asarray(z, dtype=float), np.asarray(theta, dtype=float))
    u = np.abs(z - dep.z).ravel()
    v = np.abs(radius * wrap_angle(theta - dep.angle)).ravel()
    a, b = 0.5 * dep.length, 0.5 * radius * dep.width
    if dep.shape == "box":
        out = np.hypot(np.maximum(u - a, 0.0), np.maximum(v - b, 0.0))
        inside = (u < a) & (v < b)
        out = np.where(inside, -np.minimum(a - u, b - v), out)
    else:
        # exact (Eberly) near the footprint; beyond EXACT_WITHIN the distance to the bounding
        # rectangle, a lower bound (the ellipse lies inside it)
        out = np.hypot(np.maximum(u - a, 0.0), np.maximum(v - b, 0.0))
        near = out < EXACT_WITHIN
        un, vn = u[near], v[near]
        dist = _ellipse_distance(un, vn, a, b) if a >= b else _ellipse_distance(vn, un, b, a)
        inside = (un / a) ** 2 + (vn / b) ** 2 < 1.0
        out[near] = np.where(inside, -dist, dist)
    return out.reshape(z.shape)


def clearance(deposits, z, theta, radius: float, wheel_radius: float) -> np.ndarray:
    """Clearance [m] of wheel contact points ``(z, theta)`` (shape S) from each deposit:
    shape ``(len(deposits),) + S``; distance to the footprint minus the wheel's reach at the
    deposit's height (see the module docstring). Empty deposits: shape ``(0,) + S``."""
    z, theta = np.broadcast_arrays(np.asarray(z, dtype=float), np.asarray(theta, dtype=float))
    out = np.empty((len(deposits),) + z.shape)
    for i, dep in enumerate(deposits):
        out[i] = deposit_distance(dep, z, theta, radius) - wheel_reach(wheel_radius, dep.height)
    return out
