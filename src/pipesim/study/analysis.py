"""Quantities derived from run results, shared by the figures and the claims report.

Nothing here runs a simulation: every function maps recorded :class:`~pipesim.simulate.Result`
arrays (or a reference and a parameter set) to numbers or curves. Units: SI, radians.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "reference_axial", "wheel_wall_path", "wheel_path_error", "inverse_dynamics_inputs", "error_stats",
    "peak_input", "overshoot", "linear_fit_r2", "relative_rms", "mechanical_work", "screw_slip",
]


def reference_axial(ref_samples: np.ndarray, t: np.ndarray, pipe_radius: float, z0: float = 0.0):
    """Axial velocity and position of the reference: ``z_d' = R tan(alpha_d) phi_d'``, ``z_d`` by trapezoids.

    ``ref_samples`` (n, 6) as from :meth:`Reference.sample`; returns ``(z_dot_d (n,), z_d (n,))`` [m/s, m].
    """
    zd = pipe_radius * np.tan(ref_samples[:, 3]) * ref_samples[:, 1]
    z = z0 + np.concatenate([[0.0], np.cumsum(0.5 * (zd[1:] + zd[:-1]) * np.diff(t))])
    return zd, z


def wheel_wall_path(phi: np.ndarray, z: np.ndarray, pipe_radius: float):
    """A rotor wheel's contact point on the wall: ``(x, y, z, s)`` with ``s = R phi`` the unrolled arc [m].

    The wheel starts at azimuth 0; the stator does not spin, so the azimuth is ``phi``.
    """
    return pipe_radius * np.cos(phi), pipe_radius * np.sin(phi), z, pipe_radius * phi


def wheel_path_error(result, pipe_radius: float) -> np.ndarray:
    """Distance on the unrolled wall between the wheel and the reference wheel [m], shape (n,).

    ``sqrt((R (phi - phi_d))^2 + (z - z_d)^2)`` with ``z_d`` integrated from the reference's own
    ``z_d' = R tan(alpha_d) phi_d'`` from the run's initial ``z``.
    """
    _, zref = reference_axial(result.ref, result.t, pipe_radius, z0=float(result.channels["z"][0]))
    ds = pipe_radius * (result.x[:, 0] - result.ref[:, 0])
    dz = result.channels["z"] - zref
    return np.hypot(ds, dz)


def inverse_dynamics_inputs(params, model_name: str, reference, t: np.ndarray, *, pipe="vertical",
                            gravity: bool = True) -> np.ndarray:
    """Inputs ``(T_m, T_s)`` (n, 2) [N m] that make ``model_name`` follow ``reference`` exactly, no loads (Fig. 6)."""
    from pipesim.dynamics import make_model

    m = make_model(model_name, params, pipe=pipe, gravity=gravity)
    r = reference.sample(np.asarray(t, dtype=float))
    x = r[:, [0, 1, 3, 4]]
    return m.inverse_dynamics(x, r[:, [2, 5]])


def error_stats(result, *, t_from: float = 0.0) -> dict[str, float]:
    """RMS and max ``|e|`` of phi and alpha [rad] over ``t >= t_from`` (NaN if no samples)."""
    e = result.errors()
    sel = result.t >= t_from - 1e-12
    out = {}
    for k, nm in enumerate(("phi", "alpha")):
        ek = e[sel, k]
        ek = ek[np.isfinite(ek)]
        out[f"{nm}_rms"] = float(np.sqrt(np.mean(ek**2))) if ek.size else float("nan")
        out[f"{nm}_max"] = float(np.max(np.abs(ek))) if ek.size else float("nan")
    return out


def peak_input(result, channel: int, *, t_to: float | None = None) -> float:
    """max ``|u_channel|`` [N m] over ``t <= t_to`` (whole run if None)."""
    sel = np.ones_like(result.t, dtype=bool) if t_to is None else result.t <= t_to + 1e-12
    u = result.u[sel, channel]
    u = u[np.isfinite(u)]
    return float(np.max(np.abs(u))) if u.size else float("nan")


def overshoot(result, channel: str = "alpha") -> float:
    """Largest excursion of the state beyond its reference in the direction opposite to the initial error [rad].

    For a run starting on the reference: the largest ``e`` of the sign opposite to the first
    non-negligible error (an error that changes sign has overshot). 0 if the error never changes sign.
    """
    k = 0 if channel == "phi" else 1
    e = result.errors()[:, k]
    e = e[np.isfinite(e)]
    if e.size == 0:
        return float("nan")
    tol = 1e-3 * max(np.max(np.abs(e)), 1e-300)
    nz = np.nonzero(np.abs(e) > tol)[0]
    if nz.size == 0:
        return 0.0
    s0 = math.copysign(1.0, e[nz[0]])
    opp = -s0 * e
    return float(max(0.0, np.max(opp)))


def linear_fit_r2(t: np.ndarray, y: np.ndarray) -> float:
    """Coefficient of determination of a straight-line fit of ``y(t)`` (1 = exactly linear)."""
    sel = np.isfinite(y)
    t, y = t[sel], y[sel]
    if t.size < 3:
        return float("nan")
    A = np.column_stack([t, np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    ss_res = float(np.sum((y - A @ coef) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")


def relative_rms(a: np.ndarray, b: np.ndarray) -> float:
    """``rms(a - b) / rms(b)`` over the common finite samples (NaN if undefined)."""
    n = min(len(a), len(b))
    a, b = np.asarray(a[:n], dtype=float), np.asarray(b[:n], dtype=float)
    sel = np.isfinite(a) & np.isfinite(b)
    if not sel.any():
        return float("nan")
    den = float(np.sqrt(np.mean(b[sel] ** 2)))
    return float(np.sqrt(np.mean((a[sel] - b[sel]) ** 2))) / den if den > 0 else float("nan")


def mechanical_work(result) -> float:
    """``int |T_m phi'| + |T_s alpha'| dt`` [J] over the run (trapezoids on the control instants)."""
    p = np.abs(result.u[:, 0] * result.x[:, 1]) + np.abs(result.u[:, 1] * result.x[:, 3])
    return float(np.trapezoid(p, result.t)) if hasattr(np, "trapezoid") else float(np.trapz(p, result.t))


def screw_slip(result, pipe_radius: float) -> float:
    """Largest residual of Eq. 1, ``max |z' - R tan(alpha) phi'| / max |z'|`` (0 for exact screw kinematics).

    ``pipe_radius`` R [m]: the radius at which the wheels touch the wall.
    """
    zd = np.asarray(result.channels["z_dot"], dtype=float)
    slip = zd - pipe_radius * np.tan(result.x[:, 2]) * result.x[:, 1]
    return float(np.max(np.abs(slip)) / max(float(np.max(np.abs(zd))), 1e-12))
