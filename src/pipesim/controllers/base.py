"""Controller interface: plant-agnostic, batched, with a float fast path.

A controller maps time, state and reference sample to the input::

    u = controller(t, x, r)        x (..., 4), r (..., 6) -> u (..., 2)  [N m]

with ``x = (phi, phi', alpha, alpha')`` and ``r = (phi_d, phi_d', phi_d'', alpha_d, alpha_d',
alpha_d'')`` (see :mod:`pipesim.references`). :meth:`Controller.call_scalar` is the same law for
Python floats (tuples), used by single runs for speed; tests check both paths agree.

Model-based controllers take the analytic model they use internally (``paper`` or
``corrected``, any :class:`~pipesim.dynamics.AnalyticModel`) as a parameter; it need not be the
plant's. Loads (drag, disturbance) are known to a controller only if it is given them with
``compensate=True``: it then subtracts its model's estimate of their generalized force
(the paper's SMC and FL include the Eq. 14 drag and ``d(t)`` in ``f``). Default: off.
"""

from __future__ import annotations

import functools
import math
import numbers
from abc import ABC, abstractmethod
from typing import Sequence

import numpy as np

from pipesim.checks import as_float, check_bool, check_instance, found
from pipesim.loads.laws import Load, check_loads
from pipesim.errors import ConfigError
from pipesim.loads.evaluate import array_load_fn, load_terms, scalar_load_fn

__all__ = ["Controller", "ModelBasedController", "as_pair"]


def as_pair(value, *, name: str, positive: bool = True) -> tuple[float, float]:
    """``value`` (a number or a pair) as a pair of floats, one per channel (phi, alpha)."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
        pair = (value, value)
    elif isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes)) and np.ndim(value) == 1 \
            and len(value) == 2 and all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))
                                        for v in value):
        pair = tuple(value)
    else:
        raise ConfigError(f"{name} must be a number or a pair (phi, alpha), got {found(value)}")
    out = (as_float(pair[0]), as_float(pair[1]))
    if not all(math.isfinite(v) for v in out) or (positive and not all(v > 0 for v in out)):
        raise ConfigError(f"{name} must be {'positive and ' if positive else ''}finite, got {value!r}")
    return out


class Controller(ABC):
    """Abstract controller (see module docstring)."""

    name: str = "abstract"

    @abstractmethod
    def __call__(self, t: float, x: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Input ``(T_m, T_s)`` [N m], shape ``x.shape[:-1] + (2,)``."""

    def call_scalar(self, t: float, x: Sequence[float], r: Sequence[float]) -> tuple[float, float]:
        """The law for floats: ``x`` 4 floats, ``r`` 6 floats -> ``(T_m, T_s)``. Default: via numpy."""
        u = self(t, np.asarray(x, dtype=float), np.asarray(r, dtype=float))
        return float(u[0]), float(u[1])

    def reset(self) -> None:
        """Forget any internal state (none by default)."""

    def describe(self) -> dict:
        """Options of this controller, for manifests."""
        return {"controller": self.name}


class ModelBasedController(Controller):
    """A controller built on an internal analytic model, optionally compensating known loads.

    Parameters
    ----------
    model : AnalyticModel
        The model the controller uses internally.
    loads : sequence of Load
        Loads the controller is told about; used only when ``compensate`` is True.
    compensate : bool
        Subtract the model's estimate of the loads' generalized force from ``u`` (default False).
    """

    def __init__(self, model, *, loads: Sequence[Load] = (), compensate: bool = False):
        from pipesim.dynamics.base import AnalyticModel

        cls = type(self).__name__
        check_instance(model, f"{cls}(model=...)", AnalyticModel,
                       "an analytic model (e.g. make_model('corrected', params))")
        loads = check_loads(loads, f"{cls}(loads=...)")
        compensate = check_bool(compensate, f"{cls}(compensate=...)")
        self.model = model
        self.compensate = bool(compensate)
        self.loads = tuple(loads) if compensate else ()
        # the model's equations once for both namespaces: (m_phi, h_phi, h_alpha); m_alpha is constant
        self._terms = model._terms
        self._m_alpha = float(model.mass(np.zeros(4))[1])
        # ``ops -> fn(t, phid, a, ad, m_phi) -> (Q_phi, Q_alpha, F_axial)``, or None without compensation
        sload = scalar_load_fn(self.loads, model)
        self._load_fn = {math: sload, np: array_load_fn(self.loads, model)} if sload is not None else None
        # the float path straight into the law (a partial costs less than a method calling it)
        self.call_scalar = functools.partial(self._law, math)

    @abstractmethod
    def _law(self, ops, t, x, r):
        """The control law, once: ``(T_m, T_s)`` [N m].

        ``ops`` is :mod:`math` (``x`` 4 floats, ``r`` 6 floats; returns two floats) or numpy
        (``x`` an array (4, ...) and ``r`` (6, ...), i.e. the components first; returns arrays).
        """

    def __call__(self, t, x, r):
        x = np.asarray(x, dtype=float)
        r = np.asarray(r, dtype=float)
        u0, u1 = self._law(np, t, np.moveaxis(x, -1, 0), np.moveaxis(r, -1, 0))
        shape = np.broadcast_shapes(x.shape[:-1], r.shape[:-1])
        return np.stack([np.broadcast_to(u0, shape), np.broadcast_to(u1, shape)], axis=-1)

    def call_scalar(self, t, x, r):
        """The law for floats (replaced per instance by a partial of :meth:`_law` with :mod:`math`)."""
        return self._law(math, t, x, r)

    def _apply(self, ops, t, phid, a, ad, a_cmd0, a_cmd1):
        """``u = M(x) a_cmd + h(x) - Q_est`` [N m] at ``(phi', alpha, alpha')`` for commanded
        accelerations ``a_cmd`` [rad/s^2]; floats or arrays as ``ops``."""
        m_phi, h_phi, h_a = self._terms(ops, phid, a, ad)
        u0 = m_phi * a_cmd0 + h_phi
        u1 = self._m_alpha * a_cmd1 + h_a
        if self._load_fn is not None:
            qp, qa, _ = self._load_fn[ops](t, phid, a, ad, m_phi)
            u0 = u0 - qp
            u1 = u1 - qa
        return u0, u1

    def load_estimate(self, t: float, x: np.ndarray) -> np.ndarray | None:
        """Estimated ``q_ext`` (..., 2) [N m] of the known loads, or None without compensation."""
        if not self.loads:
            return None
        return load_terms(self.loads, self.model, t, x)[0]

    def describe(self) -> dict:
        return {
            "controller": self.name,
            "internal_model": self.model.describe(),
            "compensate": self.compensate,
            "compensated_loads": [ld.describe() for ld in self.loads],
        }
