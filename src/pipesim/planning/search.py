"""Graph search for a rotor-wheel corridor on the unrolled wall (dynamic programming on a lattice).

The three rotor wheels sit ``2 pi / 3`` apart, so the rotor as a whole is free at ``(z, theta)``
when ``theta mod 2 pi / 3`` is free of every deposit's obstacle for every wheel: the search runs
on that reduced strip. The lattice: axial steps ``dz``, azimuth bins ``dtheta``; a move from
``z_i`` to ``z_i + dz`` advances the rotor angle by ``m dtheta`` (an integer ``m``), which is a pitch
``alpha = atan(dz / (rho m dtheta))`` (Eq. 1: ``dz = rho tan(alpha) dphi``). The state is
``(z_i, theta bin, m)``; a move from ``m`` to ``m'`` is allowed when the pitch changes by at most
``dalpha_max(alpha)`` over ``dz`` (the steering's rate bound at the cruising speed). The cost of a
step is its time at the cruising speed, ``dz / v(alpha)``: the search minimises the time to goal
at cruise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Lattice", "SearchResult", "search_corridor"]


@dataclass(frozen=True)
class Lattice:
    """The discretised corridor: ``z`` (N+1,) axial stations [m], ``dtheta`` bin [rad], ``bins``
    (M) bins around the reduced strip ``2 pi / 3``, ``moves`` (K,) integer advances ``m``,
    ``alpha`` (K,) their pitches [rad]."""

    z: np.ndarray
    dtheta: float
    bins: int
    moves: np.ndarray
    alpha: np.ndarray


@dataclass
class SearchResult:
    """``theta`` (N+1,) unwrapped rotor angle at each station [rad] (None if no path), ``alpha``
    (N,) pitch of each step [rad], ``cost`` [s], ``reached`` index of the last station any
    state reached (N if the goal was reached)."""

    theta: np.ndarray | None
    alpha: np.ndarray | None
    cost: float
    reached: int


def search_corridor(lattice: Lattice, free: np.ndarray, theta0: float, *, step_cost: np.ndarray,
                    band: np.ndarray) -> SearchResult:
    """Least-cost lattice path from ``(z_0, theta0)`` to the last station.

    Parameters
    ----------
    free : bool array (N+1, M)
        Whether the rotor is clear of every deposit at station i, reduced bin j.
    theta0 : float
        Start rotor angle [rad] (its bin is the start; the path is returned from ``theta0``).
    step_cost : (K,) array
        Cost of one step with move k [s].
    band : int array (K, 2)
        Move k2 may follow the moves ``band[k2, 0] .. band[k2, 1]`` (inclusive; the moves are
        ordered so that the pitch changes monotonically with the index).
    """
    z, M, moves = lattice.z, lattice.bins, lattice.moves
    N, K = z.size - 1, moves.size
    period = 2.0 * math.pi / 3.0
    j0 = int(round((theta0 % period) / lattice.dtheta)) % M
    if not free[0, j0]:
        return SearchResult(None, None, math.inf, -1)
    cost = np.full((M, K), np.inf)
    cost[j0, :] = 0.0                      # any first pitch
    back = np.zeros((N, M, K), dtype=np.int16)
    width = int((band[:, 1] - band[:, 0]).max()) + 1
    gather = np.minimum(band[:, :1] + np.arange(width)[None, :], band[:, 1:2])    # (K, width) predecessor moves
    src = (np.arange(M)[:, None] - moves[None, :]) % M                             # (M, K) bin before move k2
    cols = np.arange(K)[None, :]
    reached = 0
    for i in range(N):
        prev = cost[:, gather]                                  # (M, K, width)
        w = np.argmin(prev, axis=2)                             # (M, K)
        kbest = np.take_along_axis(gather[None, :, :].repeat(M, axis=0), w[:, :, None], axis=2)[:, :, 0]
        best = np.take_along_axis(prev, w[:, :, None], axis=2)[:, :, 0] + step_cost[None, :]
        new = best[src, cols]
        back[i] = kbest[src, cols]
        cost = np.where(free[i + 1][:, None], new, np.inf)
        if not np.isfinite(cost).any():
            return SearchResult(None, None, math.inf, reached)
        reached = i + 1
    j, k = np.unravel_index(int(np.argmin(cost)), cost.shape)
    total = float(cost[j, k])
    ks = np.empty(N, dtype=int)
    for i in range(N - 1, -1, -1):
        ks[i] = k
        kprev = int(back[i, j, k])
        j = (j - int(moves[k])) % M
        k = kprev
    theta = theta0 + np.concatenate([[0.0], np.cumsum(moves[ks] * lattice.dtheta)])
    return SearchResult(theta, lattice.alpha[ks], total, N)
