"""Time-optimal motion along a planned pitch path (phase-plane integration over z).

The path gives, along the axial position ``z``, the rotor's advance ``p(z) = dphi/dz`` [rad/m]
and the pitch ``alpha(z)``. With ``v = z_dot`` and ``a = z_ddot``::

    phi_dot   = p v                    alpha_dot   = alpha' v
    phi_ddot  = p' v^2 + p a           alpha_ddot  = alpha'' v^2 + alpha' a

Bounds ``|phi_dot| <= W``, ``|alpha_dot| <= A1`` (optionally ``v <= V``) cap ``v``;
``|alpha_ddot| <= A2`` and ``|phi_ddot| <= W2`` give, at each ``(z, v)``, an interval of allowed
``a``. The fastest profile starting and ending at rest is the lower envelope of the forward
integration at the largest ``a`` and the backward integration at the smallest ``a``
(``u = v^2``, ``du/dz = 2 a``), each under the largest ``v`` at which the interval of ``a`` is
not empty.
"""

from __future__ import annotations

import numpy as np

__all__ = ["time_optimal_profile"]


def _accel_interval(u, c, ok_bounds):
    """Allowed ``a`` at squared speeds ``u``: the intersection of ``|c1 u + c2 a| <= B``."""
    lo = np.full_like(u, -np.inf)
    hi = np.full_like(u, np.inf)
    for c1, c2, bound in ok_bounds:
        base = c1 * u
        nz = np.abs(c2) > 1e-12
        safe = np.where(nz, c2, 1.0)
        l1 = np.where(nz, (-bound - base) / safe, -np.inf)
        h1 = np.where(nz, (bound - base) / safe, np.inf)
        l1, h1 = np.minimum(l1, h1), np.maximum(l1, h1)
        # c2 = 0: no bound on a, but |c1| u <= bound must hold (folded into the speed limit)
        lo, hi = np.maximum(lo, l1), np.minimum(hi, h1)
    return lo, hi


def time_optimal_profile(z, p, dp, alpha1, alpha2, *, phi_rate_max, alpha_rate_max, alpha_acc_max,
                         phi_acc_max, z_rate_max=None):
    """Speeds ``v(z)`` [m/s] (shape of ``z``) of the fastest rest-to-rest motion, and the times [s].

    ``z`` (n,) stations [m]; ``p, dp`` the rotor advance dphi/dz [rad/m] and its z-derivative;
    ``alpha1, alpha2`` the pitch's first and second z-derivatives; bounds in rad/s, rad/s^2, m/s.
    Returns ``(v, t)``.
    """
    z = np.asarray(z, dtype=float)
    dz = np.diff(z)
    cons = [(dp, p, phi_acc_max), (alpha2, alpha1, alpha_acc_max)]
    umax = (phi_rate_max / np.abs(p)) ** 2
    a1 = np.abs(alpha1)
    cap = np.full_like(umax, np.inf)
    moving = a1 > 1e-12
    cap[moving] = (alpha_rate_max / a1[moving]) ** 2
    umax = np.minimum(umax, cap)
    if z_rate_max is not None:
        umax = np.minimum(umax, z_rate_max ** 2)
    # the largest u at which the interval of a is non-empty (bisection, 60 halvings)
    lo_u, hi_u = np.zeros_like(z), umax.copy()
    lo0, hi0 = _accel_interval(hi_u, None, cons)
    ok = lo0 <= hi0
    for _ in range(60):
        mid = 0.5 * (lo_u + hi_u)
        l, h = _accel_interval(mid, None, cons)
        good = l <= h
        lo_u = np.where(good, mid, lo_u)
        hi_u = np.where(good, hi_u, mid)
    umax = np.where(ok, umax, lo_u)
    n = z.size
    fwd = np.empty(n)
    fwd[0] = 0.0
    for i in range(n - 1):
        _, h = _accel_interval(np.array([fwd[i]]), None, [(c1[i:i + 1], c2[i:i + 1], b) for c1, c2, b in cons])
        fwd[i + 1] = min(umax[i + 1], max(fwd[i] + 2.0 * float(h[0]) * dz[i], 0.0))
    bwd = np.empty(n)
    bwd[-1] = 0.0
    for i in range(n - 1, 0, -1):
        l, _ = _accel_interval(np.array([bwd[i]]), None, [(c1[i:i + 1], c2[i:i + 1], b) for c1, c2, b in cons])
        bwd[i - 1] = min(umax[i - 1], max(bwd[i] - 2.0 * float(l[0]) * dz[i - 1], 0.0))
    u = np.minimum(fwd, bwd)
    v = np.sqrt(np.maximum(u, 0.0))
    vm = v[:-1] + v[1:]
    if np.any(vm <= 0):
        raise ValueError("the motion stalls: the speed is zero inside the path")
    t = np.concatenate([[0.0], np.cumsum(2.0 * dz / vm)])
    return v, t
