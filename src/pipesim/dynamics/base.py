"""Common interface of the analytic models: control-affine form ``xdot = f(x) + g(x) u + w``.

State ``x = (phi, phi_dot, alpha, alpha_dot)`` [rad, rad/s, rad, rad/s]; input
``u = (T_m, T_s)`` [N m]. Both models have a diagonal mass matrix in ``(phi, alpha)``::

    m_phi(alpha) * phi_ddot   = T_m - h_phi(x) + Q_phi
    m_alpha      * alpha_ddot = T_s - h_alpha(x) + Q_alpha

``h`` collects velocity-product, gravity, friction and damping terms (the *bias*), ``Q`` the
external generalized forces (drag, disturbances). Every method broadcasts over leading
dimensions: ``x`` of shape ``(..., 4)`` gives ``mass`` and ``bias`` of shape ``(..., 2)``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from pipesim.checks import check_bool, check_instance
from pipesim.params import RobotParams
from pipesim.pipe import Pipe

__all__ = ["AnalyticModel", "axial_generalized_force"]

def axial_generalized_force(params: RobotParams, x: np.ndarray, force: np.ndarray | float) -> np.ndarray:
    """Generalized forces ``(Q_phi, Q_alpha)`` of an axial force ``force`` [N, along +z] on the robot.

    By virtual work through the screw constraint ``dz = R tan(alpha) dphi`` (Eq. 1):
    ``Q_phi = R tan(alpha) F``, ``Q_alpha = 0``. Shape ``(..., 2)``.
    """
    x = np.asarray(x, dtype=float)
    f = np.asarray(force, dtype=float)
    q_phi = params.pipe_radius * np.tan(x[..., 2]) * f
    return np.stack([q_phi, np.zeros_like(q_phi)], axis=-1)


class AnalyticModel(ABC):
    """Abstract analytic model of the robot in control-affine form.

    Parameters
    ----------
    params : RobotParams
        The parameter set (the robot at its nominal leg length).
    pipe : Pipe or any spelling of :meth:`pipesim.pipe.Pipe.parse`
        Default ``"vertical"`` (the paper's climbing case). Only the axial component of gravity,
        ``g sin(inclination)``, enters the 4-state model. A radius ``rho`` other than
        ``R = b + r`` is represented by the robot seated in it
        (:meth:`~pipesim.pipe.Pipe.seated_params`: ``R`` becomes ``rho`` in the kinematics and
        inertias, ``F_N`` becomes ``F_N + k (R - rho)`` in Eq. 13's friction); a radius profile,
        deposits, weld beads or friction zones are refused.
    gravity : bool
        Set False to switch gravity off (zero-g comparisons).

    Attributes
    ----------
    params : RobotParams
        The robot seated in the pipe (what the equations use); ``nominal_params`` the one given.
    pipe : Pipe
    """

    name: str = "abstract"

    def __init__(self, params: RobotParams, *, pipe: Pipe | str | float = "vertical", gravity: bool = True):
        cls = type(self).__name__
        check_instance(params, f"{cls}(params=...)", RobotParams, "a RobotParams (e.g. load_params('table1'))")
        gravity = check_bool(gravity, f"{cls}(gravity=...)")
        self.pipe = Pipe.parse(pipe)
        self.pipe.refuse_features("the analytic models", "a straight pipe of one radius")
        self.nominal_params = params
        self.params = self.pipe.seated_params(params)
        self.inclination = self.pipe.inclination
        self.axial_gravity = params.gravity * math.sin(self.inclination) if gravity else 0.0

    # --- to implement -------------------------------------------------------------------------
    #: Inertia of the steering degree of freedom [kg m^2] (constant in both models).
    _m_alpha: float

    @abstractmethod
    def _terms(self, ops, phid, a, ad):
        """``(m_phi, h_phi, h_alpha)`` from ``phi_dot``, ``alpha``, ``alpha_dot``.

        The model's equations, written once: ``ops`` is numpy (arrays of any shape) or
        :mod:`math` (Python floats, the single-run fast path; numpy on scalars costs more than
        the physics).
        """

    # --- the equations in the forms callers need -------------------------------------------------
    def mass(self, x: np.ndarray) -> np.ndarray:
        """Diagonal of the mass matrix ``(m_phi, m_alpha)`` [kg m^2], shape ``(..., 2)``."""
        x = np.asarray(x, dtype=float)
        m_phi, _, _ = self._terms(np, x[..., 1], x[..., 2], x[..., 3])
        return np.stack([m_phi, np.full_like(m_phi, self._m_alpha)], axis=-1)

    def bias(self, x: np.ndarray) -> np.ndarray:
        """Bias generalized forces ``(h_phi, h_alpha)`` [N m], shape ``(..., 2)``."""
        x = np.asarray(x, dtype=float)
        _, h_phi, h_alpha = self._terms(np, x[..., 1], x[..., 2], x[..., 3])
        return np.stack([h_phi, h_alpha], axis=-1)

    def terms_array(self, phid: np.ndarray, a: np.ndarray, ad: np.ndarray):
        """``(m_phi, m_alpha, h_phi, h_alpha)`` for arrays in one pass (batch fast path; ``m_alpha`` a float)."""
        m_phi, h_phi, h_alpha = self._terms(np, phid, a, ad)
        return m_phi, self._m_alpha, h_phi, h_alpha

    def terms_scalar(self, phid: float, a: float, ad: float) -> tuple[float, float, float, float]:
        """``(m_phi, m_alpha, h_phi, h_alpha)`` for Python floats (fast path of single runs)."""
        m_phi, h_phi, h_alpha = self._terms(math, phid, a, ad)
        return m_phi, self._m_alpha, h_phi, h_alpha

    # --- derived ------------------------------------------------------------------------------
    def accel(self, x: np.ndarray, u: np.ndarray, q_ext: np.ndarray | None = None) -> np.ndarray:
        """``(phi_ddot, alpha_ddot)`` [rad/s^2] for input ``u`` (..., 2) and external forces ``q_ext``."""
        x = np.asarray(x, dtype=float)
        rhs = np.asarray(u, dtype=float) - self.bias(x)
        if q_ext is not None:
            rhs = rhs + q_ext
        return rhs / self.mass(x)

    def f(self, x: np.ndarray, q_ext: np.ndarray | None = None) -> np.ndarray:
        """Drift ``f(x)`` of ``xdot = f(x) + g(x) u``, shape ``(..., 4)``."""
        x = np.asarray(x, dtype=float)
        a = self.accel(x, np.zeros(x.shape[:-1] + (2,)), q_ext)
        return np.stack([x[..., 1], a[..., 0], x[..., 3], a[..., 1]], axis=-1)

    def g(self, x: np.ndarray) -> np.ndarray:
        """Input matrix ``g(x)``, shape ``(..., 4, 2)``."""
        x = np.asarray(x, dtype=float)
        m = self.mass(x)
        out = np.zeros(x.shape[:-1] + (4, 2))
        out[..., 1, 0] = 1.0 / m[..., 0]
        out[..., 3, 1] = 1.0 / m[..., 1]
        return out

    def xdot(self, x: np.ndarray, u: np.ndarray, q_ext: np.ndarray | None = None) -> np.ndarray:
        """State derivative, shape ``(..., 4)``."""
        x = np.asarray(x, dtype=float)
        a = self.accel(x, u, q_ext)
        return np.stack([x[..., 1], a[..., 0], x[..., 3], a[..., 1]], axis=-1)

    def inverse_dynamics(self, x: np.ndarray, accel: np.ndarray, q_ext: np.ndarray | None = None) -> np.ndarray:
        """Input ``(T_m, T_s)`` that produces ``accel`` (..., 2) at state ``x`` [N m]."""
        x = np.asarray(x, dtype=float)
        u = self.mass(x) * np.asarray(accel, dtype=float) + self.bias(x)
        if q_ext is not None:
            u = u - q_ext
        return u

    def _screw_speed(self, ops, phid, a):
        """``z_dot`` [m/s] of the screw at ``phi_dot``, ``alpha`` (floats with :mod:`math`, arrays with
        numpy): Eq. 1, ``R tan(alpha) phi_dot``; a model with tyres adds their creep."""
        return self.params.pipe_radius * ops.tan(a) * phid

    def axial_velocity(self, x: np.ndarray) -> np.ndarray:
        """``z_dot`` [m/s] of the screw (:meth:`_screw_speed`; Eq. 1 without tyres), shape ``(...)``."""
        x = np.asarray(x, dtype=float)
        return self._screw_speed(np, x[..., 1], x[..., 2])

    def axial_force_to_generalized(self, x: np.ndarray, force: np.ndarray | float) -> np.ndarray:
        """See :func:`axial_generalized_force`."""
        return axial_generalized_force(self.params, x, force)

    def describe(self) -> dict:
        """Options of this model, for manifests."""
        return {"model": self.name, "inclination_rad": self.inclination, "axial_gravity": self.axial_gravity,
                "pipe": self.pipe.as_dict()}
