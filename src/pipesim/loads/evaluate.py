"""Evaluation of loads (:mod:`pipesim.loads.laws`) in the form an analytic model consumes.

Two paths with one meaning, checked against each other by ``tests/test_simulate.py``:

* :func:`load_terms` -- numpy, batched: ``(q_ext (..., 2), F_axial (...))`` for states ``x (..., 4)``;
* :func:`scalar_load_fn` -- a closure over Python floats for the single-run fast path (numpy on
  scalars costs more than the physics), and :func:`array_load_fn`, the same for numpy arrays
  (batch fast path). Both call each load's :meth:`~pipesim.loads.laws.Load.terms`, where
  the law's formula lives once, shared with the load's numpy methods.

``q_ext = R tan(alpha) F_axial + Q`` is the generalized force ``(Q_phi, Q_alpha)`` [N m] of the
load on the 2-DOF model; ``F_axial`` [N, along +z] is what results record as ``drag_force``.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, Sequence

import numpy as np

from pipesim.loads.laws import Load, NoLoad

__all__ = ["load_terms", "scalar_load_fn", "array_load_fn", "ScalarLoadFn"]

#: ``fn(t, phi_dot, alpha, alpha_dot, m_phi) -> (Q_phi, Q_alpha, F_axial)``
ScalarLoadFn = Callable[[float, float, float, float, float], tuple[float, float, float]]


def load_terms(loads: Sequence[Load], model, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Total ``(q_ext, F_axial)`` of ``loads`` at time ``t`` [s] and states ``x`` (..., 4).

    ``z_dot`` is taken from the screw kinematics of ``model`` (``R tan(alpha) phi_dot``).
    Shapes ``(..., 2)`` [N m] and ``(...)`` [N].
    """
    x = np.asarray(x, dtype=float)
    q = np.zeros(x.shape[:-1] + (2,))
    f = np.zeros(x.shape[:-1])
    if not loads:
        return q, f
    z_dot = model.axial_velocity(x)
    for load in loads:
        fa = load.axial_force(t, x, z_dot)
        f = f + fa
        q = q + load.generalized_force(t, x, z_dot, model)
    q = q + model.axial_force_to_generalized(x, f)
    return q, f


def scalar_load_fn(loads: Sequence[Load], model) -> ScalarLoadFn | None:
    """A float-only evaluator of the total load, or None when there is no load."""
    return _load_fn(loads, model, math)


def array_load_fn(loads: Sequence[Load], model):
    """The same evaluator for numpy arrays ``phi_dot, alpha, alpha_dot`` of shape ``(n,)`` (batch path)."""
    return _load_fn(loads, model, np)


def _load_fn(loads, model, ops):
    """``fn(t, phid, a, ad, m_phi) -> (Q_phi, Q_alpha, F_axial)``; ``ops`` is :mod:`math` or numpy.

    Each load's own :meth:`~pipesim.loads.laws.Load.terms` holds its formula.
    """
    R = model.params.pipe_radius
    parts: list[ScalarLoadFn] = []
    for load in loads:
        if isinstance(load, NoLoad) or type(load) is Load:
            continue
        parts.append(functools.partial(_bound_terms, load, ops, R))
    if not parts:
        return None
    if len(parts) == 1:
        return parts[0]

    def total(t, phid, a, ad, m_phi):
        qp = qa = fa = 0.0
        for fn in parts:
            dq = fn(t, phid, a, ad, m_phi)
            qp = qp + dq[0]
            qa = qa + dq[1]
            fa = fa + dq[2]
        return qp, qa, fa

    return total


def _bound_terms(load, ops, R, t, phid, a, ad, m_phi):
    return load.terms(ops, t, phid, a, ad, m_phi, R)
