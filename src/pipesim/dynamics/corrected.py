"""The corrected analytic model: Lagrange-d'Alembert with the screw constraint kept nonholonomic.

Derivation (checked symbolically by ``tests/test_derivation.py`` against
:mod:`pipesim.dynamics.derivation`, which builds the same system with
``sympy.physics.mechanics.KanesMethod``).

Coordinates ``phi`` (rotor about the pipe axis), ``alpha`` (steering), ``z`` (axial position),
``theta_k`` (spin of rotor wheel k about its axle, relative to its fork), ``sigma_k`` (spin of
stator wheel k). Rolling without slip of rotor wheel k at the wall, contact at radius ``R = b + r``
on the leg axis, gives two velocity constraints that cannot be integrated while ``alpha`` varies::

    z_dot     = R tan(alpha) phi_dot                 (lateral no-slip, Eq. 1)
    theta_dot = -(R / r) phi_dot / cos(alpha)         (rolling, Eq. 2)
    sigma_dot = z_dot / r_s                           (stator wheels roll along z)

The wheel's angular velocity has components ``theta_dot + phi_dot cos(alpha)`` (axle),
``alpha_dot`` (leg) and ``phi_dot sin(alpha)`` (rolling direction). Projecting the unconstrained
Lagrange equations onto the admissible velocities (d'Alembert) gives, with
``c(alpha) = cos(alpha) - (R/r) sec(alpha)`` (axle rate per unit ``phi_dot``)::

    m_phi(a) phi''  = T_m - C(a) a' phi' - R tan(a) (M g_ax - F_ax) - K_f phi' - T_f(a, phi')
    m_alpha  a''    = T_s + Gamma phi'^2 sin(a) (I_d cos(a) - I_s c(a)) - c_s a'

    m_phi(a) = I_0 + Gamma I_d sin^2 a + Gamma I_s c^2 + M_e R^2 tan^2 a
    C(a)     = Gamma I_s c (c' - sin a) + 2 Gamma I_d sin a cos a + M_e R^2 tan a sec^2 a
    m_alpha  = Gamma I_wheel + I_input

``I_0`` is :attr:`RobotParams.rotor_base_inertia`, ``M_e`` the translating mass plus stator-wheel
spin inertia over ``r_s^2``, ``M`` the translating mass (gravity acts on mass only), ``I_s`` and
``I_d`` the wheel's spin and diametral inertias. ``C = m_phi'(a)/2 + Gamma(I_d s c - I_s c s)``:
the coefficient of ``M_e R^2 tan sec^2`` is 1, where the paper's substitution into the
Lagrangian gives 2. The steering equation has no gravity and no ``phi_dot`` term: the wall's
forces act on the leg axis. With ``T_f = K_f = c_s = 0`` the energy
``m_phi phi'^2 / 2 + m_alpha a'^2 / 2 + M g_ax z`` is conserved.

Actuators and contact patch (:class:`~pipesim.params.RobotParams` options, off by default):
the motors' reflected inertias ``J_phi = n^2 J_m`` (rotor drive) and ``J_alpha`` (steering
drive) add to ``I_0`` and ``m_alpha`` (MuJoCo's joint ``armature``: energy ``J q_dot^2 / 2`` in
the joint's own rate, no gyroscopic coupling of the motor rotor), and each rotor wheel's contact
patch adds a scrub torque about its steering axis. The wheel turns about its contact normal (the
leg axis) at exactly ``alpha_dot`` (the rotor's rate ``phi_dot`` is about the pipe axis, normal
to it; the wheel's spin is about the axle, in the wall's tangent plane), so the patch opposes
``alpha_dot`` alone::

    m_alpha a'' = ... - Gamma T_sc sat(a' / omega_s),    T_sc = (2/3) mu a F_N,   sat(v) = max(-1, min(1, v))

(:attr:`RobotParams.scrub_torque_max`): a Coulomb law regularised by a linear creep below the
bound, which is what MuJoCo's torsional friction is (a soft constraint: measured on Table 3 with
a 1 mm patch, ``T_s = c alpha_dot`` to 4 digits from 0.005 to 0.044 N m, ``c = sum_k B / R_k``
of the torsional rows, up to the friction cone's bound). ``omega_s`` (``scrub_velocity``) is the rate
at which the bound is reached, ``Gamma T_sc / c``; a plant's MuJoCo value is
:attr:`pipesim.plants.mujoco_plant.MujocoPlant.scrub_velocity` (0.478 rad/s on
``table3_actuated``; MuJoCo's ``c`` grows with ``impratio`` and the square of the torsional
coefficient), which a run on MuJoCo gives the controller's model too. The default 0.05 rad/s
stands nearer dry friction. The elliptic friction cone
shares the bound with the wheel's tangential forces, which this model ignores (exact where the
wheels carry no axial load, e.g. zero gravity).

Tyres (``tyre_law = "creep"``, :mod:`pipesim.tyres`): the rotor wheels creep along their axles
under the axial load. Quasi-steady and linear (Kalker's ``F = -C_y v_slip / V``, ``V = R |phi'| /
cos(a)``), with the load taken as its static part ``Q = M g_ax`` (gravity along the pipe; the
robot's own axial inertia and the drag left out of the creep), each wheel carries ``Q / (Gamma
cos a)`` along its axle and slips at ``v = Q V / (Gamma C_y cos a)``, so the screw advances less
than Eq. 1::

    z_dot = R tan(a) phi' - q sec^3(a) |phi'|,    q = R M g_ax / (Gamma C_y)

(``|phi'|`` as ``phi' tanh(phi' / omega_f)``, the axle friction's regularisation). The wall's
force still turns the rotor through the lever ``R tan(a)`` (its direction is the axle's), so the
gravity term is unchanged while the translating mass enters through the advance:
``M_e R^2 tan^2 a`` becomes ``M_e R tan(a) (R tan(a) - q sec^3 a sgn(phi'))`` in ``m_phi`` and
``M_e R^2 tan a sec^2 a`` becomes ``M_e R tan(a) (R sec^2 a - 3 q sin(a) sec^4(a) sgn(phi'))`` in
``C``; the power ``R tan(a) Q phi'`` less ``Q z_dot`` is the creep's dissipation. Not in it: the
tread's relaxation (fast: ``sigma / V``), the stator wheels' creep under the reaction torque (the
stator rolls back about 0.4 % of ``phi'``), the longitudinal creep (free wheels carry almost no
longitudinal force) and the spin moment on the steering.

Axle friction follows Eq. 13 in magnitude, ``T_f = Gamma b mu F_N |sin(alpha)|``, but opposes
the rotor's motion, ``T_f tanh(phi_dot / omega_f)``; the paper's constant-sign torque would
turn a resting rotor.
"""

from __future__ import annotations

import functools

import numpy as np

from pipesim.params import RobotParams
from pipesim.pipe import Pipe
from pipesim.dynamics.base import AnalyticModel

__all__ = ["CorrectedModel"]


class CorrectedModel(AnalyticModel):
    """Corrected model of the robot (see module docstring for the equations).

    Parameters
    ----------
    params, pipe, gravity
        See :class:`~pipesim.dynamics.base.AnalyticModel`.
    friction_velocity : float
        ``omega_f`` [rad/s] of the smooth sign ``tanh(phi_dot / omega_f)`` in the axle friction.
        Below it the friction torque falls linearly to zero.
    scrub_velocity : float
        ``omega_s`` [rad/s]: below it the contact patches' scrub torque falls linearly to zero
        (used only with ``contact_patch_radius > 0``).
    """

    name = "corrected"

    def __init__(
        self,
        params: RobotParams,
        *,
        pipe: Pipe | str | float = "vertical",
        gravity: bool = True,
        friction_velocity: float = 1e-2,
        scrub_velocity: float = 0.05,
    ):
        super().__init__(params, pipe=pipe, gravity=gravity)
        # from here on self.params: the robot seated in the pipe
        if not friction_velocity > 0:
            raise ValueError(f"friction_velocity must be > 0 rad/s, got {friction_velocity}")
        self.friction_velocity = float(friction_velocity)
        if not scrub_velocity > 0:
            raise ValueError(f"scrub_velocity must be > 0 rad/s, got {scrub_velocity}")
        self.scrub_velocity = float(scrub_velocity)
        p = self.params
        self._gamma = p.n_wheels
        self._R = p.pipe_radius
        self._rho = p.radius_ratio
        self._I0 = p.rotor_base_inertia + p.rotor_armature
        self._Is = p.wheel_spin_inertia
        self._Id = p.wheel_diametral_inertia
        self._Me = p.effective_translating_mass
        self._M = p.translating_mass
        self._m_alpha = p.steer_total_inertia + p.steer_armature
        self._scrub = self._gamma * p.scrub_torque_max      # Gamma T_sc [N m]; 0: point contacts
        #: Rate [1/s] of the scrub law's linear creep, ``Gamma T_sc / (omega_s m_alpha)`` (0: none).
        self.scrub_rate = self._scrub / (self.scrub_velocity * self._m_alpha)
        self._Tf_max = p.axle_friction_torque_max
        # products of constants in the order _terms multiplies them (same rounding, fewer lookups)
        g = self._gamma
        self._gId, self._gIs, self._g2Id = g * self._Id, g * self._Is, 2.0 * g * self._Id
        self._MeR2 = self._Me * self._R**2
        self._Kf, self._cs = p.rotor_damping, p.steer_damping
        # tyres (pipesim.tyres): the rotor wheels' steady lateral creep under the axial load
        # M g_ax, q = R M g_ax / (Gamma C_y) [m] (module docstring, "Tyres"); 0 without
        self._creep = 0.0
        if p.tyre_law == "creep":
            from pipesim.tyres import tyre_of

            self._creep = self._R * self._M * self.axial_gravity / (self._gamma * tyre_of(p).lateral)

    @functools.cached_property
    def friction_rate(self) -> float:
        """Largest rate [1/s] of the axle friction's creep near ``phi_dot = 0``, the stiffest of the
        model's laws: max over alpha of ``T_f |sin alpha| / (omega_f m_phi(alpha))`` (0: no friction;
        1.21e4 on Table 1 at alpha 0.12, 1.07e4 on Table 3 at the default omega_f = 1e-2 rad/s).
        Computed when first asked (220 us: a plant's default substeps need it, a re-seated model
        in a radius profile does not)."""
        a = np.linspace(-1.5, 1.5, 3001)
        return float(np.max(self._Tf_max * np.abs(np.sin(a)) / (self.friction_velocity * self.mass_phi(a))))

    # -- the equations, once, for any math namespace (numpy arrays or Python floats) -------
    def _terms(self, ops, phid, a, ad):
        """``(m_phi, h_phi, h_alpha)`` of the module docstring; ``ops`` is numpy or :mod:`math`."""
        s, co = ops.sin(a), ops.cos(a)
        sec = 1.0 / co
        t = s * sec
        rho, gIs, MeR2 = self._rho, self._gIs, self._MeR2   # Gamma I_s, M_e R^2
        c = co - rho * sec                       # axle rate per unit phi_dot
        dc = -s - rho * sec * t                  # dc/dalpha
        if self._creep:     # the screw advances lam = R tan(a) - q sec^3(a) sgn(phid) per radian
            q = self._creep * ops.tanh(phid / self.friction_velocity)
            R = self._R
            m_phi = self._I0 + self._gId * s * s + gIs * c * c + self._Me * R * t * (R * t - q * sec**3)
            coriolis = (gIs * c * (dc - s) + self._g2Id * s * co
                        + self._Me * R * t * (R * sec * sec - 3.0 * q * s * sec**4))
        else:
            m_phi = self._I0 + self._gId * s * s + gIs * c * c + MeR2 * t * t
            coriolis = gIs * c * (dc - s) + self._g2Id * s * co + MeR2 * t * sec * sec
        friction = self._Tf_max * abs(s) * ops.tanh(phid / self.friction_velocity)
        h_phi = coriolis * ad * phid + self._R * t * self._M * self.axial_gravity + self._Kf * phid + friction
        h_alpha = -self._gamma * phid * phid * s * (self._Id * co - self._Is * c) + self._cs * ad
        if self._scrub:
            v = ad / self.scrub_velocity            # saturated linear: the bound from |alpha_dot| >= omega_s
            h_alpha = h_alpha + self._scrub * (ops.minimum(ops.maximum(v, -1.0), 1.0) if ops is np
                                               else min(max(v, -1.0), 1.0))
        return m_phi, h_phi, h_alpha

    def _screw_speed(self, ops, phid, a):
        """``z_dot`` [m/s]: Eq. 1, less the tyres' creep ``q sec^3(a) |phi_dot|`` (module docstring)."""
        zd = self._R * ops.tan(a) * phid
        if self._creep:
            zd = zd - self._creep * phid * ops.tanh(phid / self.friction_velocity) / ops.cos(a) ** 3
        return zd

    # -- pieces, each (...,) ----------------------------------------------------------------
    def axle_rate_factor(self, alpha: np.ndarray) -> np.ndarray:
        """``c(alpha) = cos(alpha) - (R/r) / cos(alpha)``: wheel axle angular rate per unit ``phi_dot``."""
        return np.cos(alpha) - self._rho / np.cos(alpha)

    def mass_phi(self, alpha: np.ndarray) -> np.ndarray:
        """``m_phi(alpha)`` [kg m^2]."""
        alpha = np.asarray(alpha, dtype=float)
        z = np.zeros_like(alpha)
        return self._terms(np, z, alpha, z)[0]

    def axle_friction(self, x: np.ndarray) -> np.ndarray:
        """Eq. 13 friction torque on the rotor, opposing ``phi_dot`` [N m], shape ``(...)``."""
        x = np.asarray(x, dtype=float)
        return self._Tf_max * np.abs(np.sin(x[..., 2])) * np.tanh(x[..., 1] / self.friction_velocity)


    def energy(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Kinetic plus gravitational energy [J] at state ``x`` (..., 4) and axial position ``z`` (...)."""
        x = np.asarray(x, dtype=float)
        m = self.mass(x)
        kin = 0.5 * m[..., 0] * x[..., 1] ** 2 + 0.5 * m[..., 1] * x[..., 3] ** 2
        return kin + self._M * self.axial_gravity * np.asarray(z, dtype=float)

    def describe(self) -> dict:
        d = super().describe()
        d["friction_velocity"] = self.friction_velocity
        if self.params.tyre_law == "creep":   # the screw's creep q [m] (module docstring, "Tyres")
            d["tyre_creep_q_m"] = self._creep
        if self._scrub:
            d["scrub_velocity"] = self.scrub_velocity
        return d
