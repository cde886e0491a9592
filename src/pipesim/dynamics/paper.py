"""The paper's model: Eqs. 14-16 as printed (drag term separated, see below).

Readings taken where the print is ambiguous or inconsistent:

* The ``alpha_dot phi_dot`` term: Eq. 14 prints ``2 R^2 alpha_M S/C^3``, Eq. 16/17/24/27 print
  ``2 R^2 alpha_M S`` (the ``/C^3`` lost), Eqs. 35/41 restore ``S/C^3``. We take Eq. 14's
  ``2 R^2 alpha_M tan(a) sec^2(a)``.
* The gravity terms ``+lambda R g (1 + tan^2 a) a'`` (Eq. 14) and ``-lambda R g (1 + tan^2 a) phi'``
  (Eq. 15) are kept with the printed signs. ``lambda`` is the sum of the masses the paper counts,
  ``M_m + M_h + Gamma m``. For a pipe that is not vertical ``g`` is replaced by ``g sin(inclination)``
  (the paper treats only the vertical pipe).
* Eq. 13's friction ``Gamma mu b F_N sin(a)`` enters with constant sign, as printed.
* ``I_wheels`` of Eqs. 15-16 is ``I_wheel`` of Table 1 (one wheel about its leg).
* The drag term of Eq. 14, ``A C_D b rho sin(a) (R phi' sin(a) + v)^2 / 2``, is an external
  torque; it lives in :class:`pipesim.loads.laws.Eq14Drag` so that any model can be run with
  any drag law. The paper's plant is ``PaperModel`` plus ``Eq14Drag``.

The mass "matrix" is ``diag(Gamma alpha_m b^2 + I_B + R^2 alpha_M tan^2 a, Gamma I_wheel)``.
"""

from __future__ import annotations

from pipesim.params import RobotParams
from pipesim.pipe import Pipe
from pipesim.dynamics.base import AnalyticModel

__all__ = ["PaperModel"]


class PaperModel(AnalyticModel):
    """Eqs. 14-16 of the paper as printed (see module docstring for the readings taken)."""

    name = "paper"

    def __init__(self, params: RobotParams, *, pipe: Pipe | str | float = "vertical", gravity: bool = True):
        super().__init__(params, pipe=pipe, gravity=gravity)
        # from here on self.params: the robot seated in the pipe
        p = self.params
        self._R = p.pipe_radius
        self._aM = p.paper_alpha_M
        self._am = p.paper_alpha_m
        self._lam = p.paper_lambda
        self._den0 = p.n_wheels * p.paper_alpha_m * p.leg_length**2 + p.rotor_polar_inertia
        self._m_alpha = p.n_wheels * p.steer_inertia
        self._Tf_max = p.axle_friction_torque_max

    def _terms(self, ops, phid, a, ad):
        """``(m_phi, h_phi, h_alpha)``; ``ops`` is numpy or :mod:`math`."""
        t = ops.tan(a)
        sec2 = 1.0 + t * t
        lrg = self._lam * self._R * self.axial_gravity
        m_phi = self._den0 + self._R**2 * self._aM * t * t
        # Eq. 14 numerator N (without drag); h = -N
        h_phi = (
            -lrg * sec2 * ad
            + 2.0 * self._R**2 * self._aM * t * sec2 * ad * phid
            + self._Tf_max * ops.sin(a)
            + self.params.rotor_damping * phid
        )
        # Eq. 15: Gamma I_w a'' = R^2 alpha_M (tan + tan^3) phi'^2 - lambda R g (1 + tan^2) phi' + T_s
        h_alpha = -self._R**2 * self._aM * t * sec2 * phid * phid + lrg * sec2 * phid
        return m_phi, h_phi, h_alpha

