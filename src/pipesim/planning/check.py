"""Clearance of the wheels from the deposits along a motion: the independent check of a reference,
and the same measure on recorded runs.

:func:`wheel_clearance` takes stator positions ``z`` and rotor angles ``phi`` (any source) and
returns, per wheel and per deposit, the smallest clearance and where it happens.
:func:`check_reference` is the planner's independent check: it uses only the reference's
``phi_d(t)``, ``alpha_d(t)`` (its :meth:`~pipesim.references.Reference.sample`), integrates Eq. 1
(``z_dot = rho tan(alpha) phi_dot``) numerically with the trapezoid rule on a dense grid, and
measures the clearance of the wheel paths that result, together with the bounds the reference
reaches (``|alpha|``, ``|alpha_dot|``, ``|alpha_ddot|``, ``|phi_dot|``, ``|phi_ddot|``).
:func:`recorded_clearance` measures a run's recorded ``z`` and ``phi``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pipesim.errors import ConfigError
from pipesim.pipe import Pipe
from pipesim.planning.geometry import N_WHEELS, WheelLayout, clearance

__all__ = ["WheelClearance", "wheel_clearance", "paths_clearance", "ReferenceCheck", "check_reference",
           "recorded_clearance", "WHEEL_NAMES"]

#: Most samples of one :func:`check_reference` (8 floats each per wheel and deposit: 1e7 is about a GB).
MAX_CHECK_SAMPLES = 1e7

WHEEL_NAMES = tuple(f"rotor_{k}" for k in range(N_WHEELS)) + tuple(f"stator_{k}" for k in range(N_WHEELS))


@dataclass
class WheelClearance:
    """Smallest clearances along a motion.

    ``per_wheel_deposit`` (6, D) smallest clearance [m] of wheel w (rotor_0..2, stator_0..2) from
    deposit d (inf with no deposit); ``index`` (6, D) the sample where it happens; ``minimum``
    [m], ``wheel`` (name) and ``deposit`` (index) of the overall smallest; ``paths``: the wheel
    contact points ``{"rotor": (z (n, 3), theta (n, 3)), "stator": (...)}``.
    """

    per_wheel_deposit: np.ndarray
    index: np.ndarray
    minimum: float
    wheel: str
    deposit: int
    paths: dict = field(default_factory=dict)

    def rotor_minimum(self) -> float:
        """Smallest clearance of the rotor wheels [m] (inf with no deposit)."""
        return float(self.per_wheel_deposit[:N_WHEELS].min(initial=math.inf))

    def stator_minimum(self) -> float:
        """Smallest clearance of the stator wheels [m]."""
        return float(self.per_wheel_deposit[N_WHEELS:].min(initial=math.inf))

    def touched(self) -> list[tuple[str, int, float]]:
        """``(wheel, deposit, clearance)`` of every wheel-deposit pair that overlaps (clearance < 0)."""
        out = []
        for w in range(2 * N_WHEELS):
            for d in range(self.per_wheel_deposit.shape[1]):
                c = float(self.per_wheel_deposit[w, d])
                if c < 0:
                    out.append((WHEEL_NAMES[w], d, c))
        return out


def wheel_clearance(layout: WheelLayout, deposits, z, phi, *, stator_roll=None) -> WheelClearance:
    """Clearance of the six wheels along stator positions ``z`` [m] and rotor angles ``phi`` [rad]
    (shape (n,)). ``stator_roll`` (n,) optional roll of the stator about the axis [rad] (turns
    both rings; 0 if None): the rotor wheels sit at ``roll + phi + 2 pi k/3``."""
    z = np.asarray(z, dtype=float)
    phi = np.asarray(phi, dtype=float)
    roll = np.zeros_like(z) if stator_roll is None else np.asarray(stator_roll, dtype=float)
    zr, thr = layout.rotor_paths(z, phi + roll)
    zs, ths = layout.stator_paths(z)
    ths = ths + roll[:, None]
    zs, ths = np.broadcast_to(zs, zr.shape), np.broadcast_to(ths, thr.shape)
    return paths_clearance(layout, deposits, np.concatenate([zr, zs], axis=1), np.concatenate([thr, ths], axis=1))


@dataclass
class ReferenceCheck:
    """The independent check of a reference: ``t`` (n,) [s], ``z`` (n,) from Eq. 1 [m], ``phi``
    (n,), ``clearance`` (:class:`WheelClearance`), ``peaks``: max ``|alpha|``, ``|alpha_dot|``,
    ``|alpha_ddot|``, ``|phi_dot|``, ``|phi_ddot|`` over the samples."""

    t: np.ndarray
    z: np.ndarray
    phi: np.ndarray
    alpha: np.ndarray
    clearance: WheelClearance
    peaks: dict

    @property
    def z_end(self) -> float:
        return float(self.z[-1])


def check_reference(reference, params, pipe, *, z_start: float = 0.0, t_end: float | None = None,
                    dt: float = 2.5e-4) -> ReferenceCheck:
    """Sample ``reference`` every ``dt`` [s] over ``[0, t_end]`` (default its end), integrate Eq. 1
    from ``z_start`` with the trapezoid rule, and measure the wheels' clearance (see module)."""
    from pipesim.checks import check_instance, check_number
    from pipesim.references import Reference

    check_instance(reference, "check_reference(reference=...)", Reference,
                   "a Reference (make_reference(...), a PlannedReference)")
    pipe = Pipe.parse(pipe, where="check_reference(pipe=...)")
    layout = WheelLayout.of(params, pipe, where="check_reference")
    z_start = check_number(z_start, "check_reference(z_start=...)")
    dt = check_number(dt, "check_reference(dt=...)", positive=True)
    if t_end is None:
        t_end = getattr(reference, "t1", None)
        if t_end is None:
            raise ConfigError(f"check_reference(t_end=...) is needed for a reference without an end "
                              f"({type(reference).__name__}), got None")
    t_end = check_number(t_end, "check_reference(t_end=...)", positive=True)
    if t_end / dt > MAX_CHECK_SAMPLES:
        raise ConfigError(f"check_reference: t_end / dt must be at most {MAX_CHECK_SAMPLES:g} samples, got "
                          f"{t_end:g} s / {dt:g} s = {t_end / dt:.3g}")
    n = max(int(math.ceil(t_end / dt)) + 1, 2)
    t = np.linspace(0.0, t_end, n)
    s = reference.sample(t)
    phi, phi_d, phi_dd, alpha, alpha_d, alpha_dd = (s[:, i] for i in range(6))
    zdot = layout.radius * np.tan(alpha) * phi_d
    z = z_start + np.concatenate([[0.0], np.cumsum(0.5 * (zdot[1:] + zdot[:-1]) * np.diff(t))])
    wc = wheel_clearance(layout, pipe.deposits, z, phi)
    peaks = {"alpha": float(np.abs(alpha).max()), "alpha_rate": float(np.abs(alpha_d).max()),
             "alpha_acc": float(np.abs(alpha_dd).max()), "phi_rate": float(np.abs(phi_d).max()),
             "phi_acc": float(np.abs(phi_dd).max()), "alpha_min": float(np.abs(alpha).min())}
    return ReferenceCheck(t, z, phi, alpha, wc, peaks)


def recorded_clearance(result, params, pipe) -> WheelClearance:
    """Clearance of the wheels along a run's recorded paths: the plant's ``wheel_z_<wheel>`` and
    ``wheel_angle_<wheel>`` channels where it records them (the MuJoCo plant: the wheel centres,
    whose contact points share their axial position and azimuth), else the recorded ``z`` and
    ``phi`` through the wheel layout (the analytic plant)."""
    from pipesim.checks import check_instance
    from pipesim.results.result import Result

    check_instance(result, "recorded_clearance(result=...)", Result, "a Result (of a run: execute(...), load_result)")
    pipe = Pipe.parse(pipe, where="recorded_clearance(pipe=...)")
    layout = WheelLayout.of(params, pipe, where="recorded_clearance")
    ch = getattr(result, "channels", None) or {}
    if all(f"wheel_z_{w}" in ch and f"wheel_angle_{w}" in ch for w in WHEEL_NAMES):
        return paths_clearance(layout, pipe.deposits,
                               np.stack([np.asarray(ch[f"wheel_z_{w}"], dtype=float) for w in WHEEL_NAMES], axis=1),
                               np.stack([np.asarray(ch[f"wheel_angle_{w}"], dtype=float) for w in WHEEL_NAMES], axis=1))
    return wheel_clearance(layout, pipe.deposits, np.asarray(ch["z"], dtype=float),
                           np.asarray(result.x[:, 0], dtype=float))


def paths_clearance(layout: WheelLayout, deposits, z, theta) -> WheelClearance:
    """Clearance of six wheel paths given directly: ``z``, ``theta`` of shape (n, 6) in the order
    rotor_0..2, stator_0..2."""
    z = np.asarray(z, dtype=float)
    theta = np.asarray(theta, dtype=float)
    D = len(deposits)
    per = np.full((2 * N_WHEELS, D), math.inf)
    idx = np.zeros((2 * N_WHEELS, D), dtype=int)
    if D and z.shape[0]:
        for off, rw in ((0, layout.wheel_radius), (N_WHEELS, layout.stator_wheel_radius)):
            c = clearance(deposits, z[:, off:off + N_WHEELS], theta[:, off:off + N_WHEELS], layout.radius, rw)
            am = c.argmin(axis=1)
            for d in range(D):
                for k in range(N_WHEELS):
                    per[off + k, d] = c[d, am[d, k], k]
                    idx[off + k, d] = am[d, k]
    if D:
        w, d = np.unravel_index(int(np.argmin(per)), per.shape)
        minimum, wheel, dep = float(per[w, d]), WHEEL_NAMES[w], int(d)
    else:
        minimum, wheel, dep = math.inf, "", -1
    return WheelClearance(per, idx, minimum, wheel, dep,
                          {"rotor": (z[:, :N_WHEELS], theta[:, :N_WHEELS]), "stator": (z[:, N_WHEELS:], theta[:, N_WHEELS:])})
