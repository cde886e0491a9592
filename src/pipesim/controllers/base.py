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

from abc import ABC, abstractmethod
from typing import Sequence

import numpy as np

from pipesim.loads.laws import Load
from pipesim.errors import ConfigError
from pipesim.loads.evaluate import array_load_fn, load_terms, scalar_load_fn

__all__ = ["Controller", "ModelBasedController", "as_pair"]


def as_pair(value, *, name: str, positive: bool = True) -> tuple[float, float]:
    """``value`` (a number or a pair) as a pair of floats, one per channel (phi, alpha)."""
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.shape == (1,):
        arr = np.repeat(arr, 2)
    if arr.shape != (2,):
        raise ConfigError(f"{name} must be a number or a pair (phi, alpha), got {value!r}")
    if not np.all(np.isfinite(arr)) or (positive and np.any(arr <= 0)):
        raise ConfigError(f"{name} must be {'positive and ' if positive else ''}finite, got {value!r}")
    return float(arr[0]), float(arr[1])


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
        self.model = model
        self.compensate = bool(compensate)
        self.loads = tuple(loads) if compensate else ()
        self._terms = model.terms_scalar
        self._sload = scalar_load_fn(self.loads, model) if self.compensate else None
        self._aload = array_load_fn(self.loads, model) if self.compensate else None

    def _apply(self, t, x, a_cmd0, a_cmd1) -> np.ndarray:
        """``u = M(x) a_cmd + h(x) - Q_est`` for arrays: ``x`` (..., 4), ``a_cmd*`` (...) -> (..., 2)."""
        phid, a, ad = x[..., 1], x[..., 2], x[..., 3]
        m_phi, m_a, h_phi, h_a = self.model.terms_array(phid, a, ad)
        u0 = m_phi * a_cmd0 + h_phi
        u1 = m_a * a_cmd1 + h_a
        if self._aload is not None:
            qp, qa, _ = self._aload(t, phid, a, ad, m_phi)
            u0 = u0 - qp
            u1 = u1 - qa
        u0, u1 = np.broadcast_arrays(u0, u1)
        return np.stack([u0, u1], axis=-1)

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
