"""The independent *dynamic* 3-D model: Kane's method, stator free in six degrees of freedom.

Where :mod:`pipesim.stability.rolling` keeps only the kinematics (and, for creep, the springs
without inertia), this model has every body of the MJCF with its mass and inertia, taken from
the same parameter set (read off the compiled MJCF, :func:`body_data`, so the numbers are the
MuJoCo plant's):

* the stator (free: position ``X``, orientation ``R_s``), the rotor turning by ``phi`` about
  the stator axis ``e`` with the differential's input gear on the axis, three steered rotor legs
  (fork + slider, steering angle ``alpha`` about each leg's radial axis, all equal through the
  differential) with their wheels spinning about the axle ``a = cos(alpha) e - sin(alpha) t``,
  three stator legs with wheels spinning about the tangential axle ``t``;
* every leg a radial slide whose length is set by its wheel touching the cylinder of radius
  ``R`` (holonomic, :meth:`~pipesim.stability.rolling.RollingGeometry.wheels_at`, the same
  geometry as the kinematic model: sphere wheels, the contact point moving on the wheel), with
  the spring ``F = F_N - k s - c s_dot`` (preload, stiffness, the MJCF's damping) between the
  leg's parent and the wheel;
* gravity at any inclination, the motor torque ``T_m`` with the rotor damping ``K_f`` and
  Eq. 13's axle friction (smooth sign, as :mod:`pipesim.dynamics.corrected`), the steering
  torque ``T_s`` with ``c_s``.

Generalized speeds ``w`` (14): stator velocity ``V`` and angular velocity ``Omega`` (world),
``phi_dot``, ``alpha_dot``, the rotor wheels' spin rates relative to their forks and the stator
wheels'. Every body's velocity is linear in ``w`` (Jacobians built from the geometry, the leg
rates ``rho_dot`` from ``d|p_xy|/dt = 0``). The wheel's material point at the contact moves at
``v_c + omega_wheel x r e_r``; two contact variants constrain it:

* ``contact="rolling"``: no slip at all (both tangential components zero, 12 nonholonomic
  constraints): the independent speeds are ``(phi_dot, alpha_dot)``;
* ``contact="creep"``: no slip along the rolling direction (6 constraints: the spin rates), a
  viscous lateral creep force ``F_i = -c_i (v_P . l_i) l_i`` along the axle's direction in the
  wall's tangent plane (``c_i`` per wheel, as :func:`pipesim.stability.rolling.creep_matrix`):
  the independent speeds are ``(V, Omega, phi_dot, alpha_dot)``.

Kane's equations: with ``w = N(q) u`` (``N`` the constraint null space, dependent speeds solved
from the constraints), partial velocities ``v_r = J_v N``, ``omega_r = J_omega N`` and

    sum_b v_r . m_b a_b + omega_r . (I_b alpha_b + omega_b x I_b omega_b) = N^T Q_w

where ``a_b = v_r u_dot + d/dt(J_v N)|_u u`` (the velocity-product part by centred differences
along the motion, Richardson-extrapolated: relative error about 1e-12) and ``Q_w`` the active
forces' generalized forces in ``w`` (virtual power). :meth:`Kane3D.equations` returns the mass
matrix ``M_u`` and the forcing; on the axis with ``contact="rolling"`` they are the corrected
4-state model's ``diag(m_phi, m_alpha)`` and ``(T_m - h_phi, T_s - h_alpha)`` (test, 1e-10).

Steady screw motion (:meth:`Kane3D.screw`): ``alpha`` held (``alpha_dot = 0``, the steering
torque whatever it takes, as the held MuJoCo plant's joint equalities) and the rotor speed held
either by the MuJoCo hold's velocity servo ``T_m = k_v (omega - phi_dot) + T_0`` (``k_v =
speed_bandwidth * m_phi``) or exactly (``speed_bandwidth=inf``). The steady state (on the axis,
or off it where gravity acts across the pipe and creep lets the robot sag) is found by Newton
iterations; the linearisation is centred differences of the full nonlinear state equations
(positions ``X``, rotation vector ``theta``, ``phi``, speeds), with the cyclic ``z`` and ``phi``
removed. The differential's input gear turns with the rotor when ``alpha`` is held (in MuJoCo it
is free; it is isotropic, 1e-8 kg m^2, and carries no mode).

Where gravity acts across the pipe the steady motion is strictly a periodic orbit (the three
rotor legs turn past gravity); it is taken as the equilibrium at rotor angle ``phi``: on Table
3 at 2 rad/s, ``alpha`` 0.3, the leading exponent changes by 4e-5 (relative) and the sag by
0.4 % between ``phi`` = 0, 0.5 and 1 rad (1e-7 and 0.1 % at 10 rad/s). The legs' travel is not
a force here: the steady state reports whether every leg is within it (``within_travel``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from pipesim.errors import ConfigError
from pipesim.params import RobotParams
from pipesim.stability.rolling import RollingGeometry, _rot

__all__ = ["BodyData", "body_data", "Kane3D", "ScrewLinearisation", "CONTACTS"]

CONTACTS = ("rolling", "creep")
_N = 3
NW = 14                    # V (3), Omega (3), phi_dot, alpha_dot, rotor spins (3), stator spins (3)
_PHI, _ALPHA = 6, 7
W_LABELS = ("V_x", "V_y", "V_z", "Omega_x", "Omega_y", "Omega_z", "phi_dot", "alpha_dot",
            "spin_r0", "spin_r1", "spin_r2", "spin_s0", "spin_s1", "spin_s2")


def _cross(a, b) -> np.ndarray:
    """``a x b`` of two 3-vectors (numpy's cross costs ten times more on these)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _log_rot(R: np.ndarray) -> np.ndarray:
    """Rotation vector of the rotation matrix ``R`` (angles below pi)."""
    c = max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0)))
    ang = math.acos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if ang < 1e-6:
        return 0.5 * v
    return ang / (2.0 * math.sin(ang)) * v


def _left_jacobian_inverse(theta: np.ndarray) -> np.ndarray:
    """``theta_dot = J_l^-1(theta) Omega`` for ``R = exp(theta^)`` and world angular velocity ``Omega``."""
    a = float(np.linalg.norm(theta))
    K = _skew(theta)
    if a < 1e-5:
        return np.eye(3) - 0.5 * K + (K @ K) / 12.0
    return np.eye(3) - 0.5 * K + (1.0 / a**2 - (1.0 + math.cos(a)) / (2.0 * a * math.sin(a))) * (K @ K)


@dataclass(frozen=True)
class BodyData:
    """Masses [kg], principal inertias [kg m^2] and leg spring/damper constants of the bodies,
    as in the compiled MJCF. Inertias: stator and rotor ``(transverse, axial)``, wheels ``(spin,
    diametral)``, legs and the input gear isotropic."""

    stator: tuple
    rotor: tuple
    gear: tuple
    rotor_leg: tuple
    rotor_wheel: tuple
    stator_leg: tuple
    stator_wheel: tuple
    leg_damping: tuple          # (rotor legs, stator legs) [N s/m]
    rotor_damping: float        # K_f [N m s]
    steer_damping: float        # c_s [N m s]
    rotor_armature: float = 0.0  # motor inertia reflected to phi [kg m^2] (joint armature)
    steer_armature: float = 0.0  # ... to alpha [kg m^2]

    def total_mass(self) -> float:
        return (self.stator[0] + self.rotor[0] + self.gear[0]
                + _N * (self.rotor_leg[0] + self.rotor_wheel[0] + self.stator_leg[0] + self.stator_wheel[0]))


@functools.lru_cache(maxsize=16)
def body_data(params: RobotParams) -> BodyData:
    """Masses and inertias read off the MJCF compiled for ``params`` (one source of truth with the
    MuJoCo plant). Refuses a model whose bodies do not have the symmetry this model assumes."""
    from pipesim.multibody.mjcf import build_model

    m = build_model(params, visual_pipe=False)

    def body(name):
        b = m.body(name)
        if not np.allclose(b.iquat, [1.0, 0.0, 0.0, 0.0]) or not np.allclose(b.ipos, 0.0):
            raise ConfigError(f"body {name} of the MJCF has a rotated or offset inertial frame; the 3-D "
                              "model expects principal axes along the body frame at its origin")
        return float(b.mass[0]), np.asarray(b.inertia, dtype=float)

    def iso(name):
        ms, inert = body(name)
        if not np.allclose(inert, inert[0], rtol=1e-12):
            raise ConfigError(f"body {name} of the MJCF is not isotropic: {inert}")
        return ms, float(inert[0])

    ms, Is = body("stator")
    mr, Ir = body("rotor")
    mw, Iw = body("rotor_wheel_0")
    msw, Isw = body("stator_wheel_0")
    for nm, I, (i_eq, j_eq) in (("stator", Is, (0, 1)), ("rotor", Ir, (0, 1)), ("rotor_wheel_0", Iw, (1, 2)),
                                ("stator_wheel_0", Isw, (0, 2))):
        if not math.isclose(I[i_eq], I[j_eq], rel_tol=1e-12):
            raise ConfigError(f"body {nm} of the MJCF is not axisymmetric: {I}")

    def dof_damping(joint):
        return float(m.dof_damping[m.joint(joint).dofadr[0]])

    return BodyData(
        stator=(ms, float(Is[0]), float(Is[2])),
        rotor=(mr, float(Ir[0]), float(Ir[2])),
        gear=iso("steer_input"),
        rotor_leg=iso("rotor_leg_0"),
        rotor_wheel=(mw, float(Iw[0]), float(Iw[1])),
        stator_leg=iso("stator_leg_0"),
        stator_wheel=(msw, float(Isw[1]), float(Isw[0])),
        leg_damping=(dof_damping("rotor_leg_0_slide"), dof_damping("stator_leg_0_slide")),
        rotor_damping=dof_damping("rotor_hinge"),
        steer_damping=dof_damping("steer_input_hinge"),
        rotor_armature=float(m.dof_armature[m.joint("rotor_hinge").dofadr[0]]),
        steer_armature=float(m.dof_armature[m.joint("steer_input_hinge").dofadr[0]]),
    )


@dataclass
class _Frame:
    """Everything at one configuration: body Jacobians in ``w`` and contact rows."""

    bodies: list          # (mass, Jv (3, 14), Jw (3, 14), I_world (3, 3))
    contact: list         # (J_P (3, 14), l (3,), m (3,)) per wheel: contact point velocity, lateral, rolling dirs
    normal_rate: list     # (14,) per wheel: the wheel's angular velocity about the contact normal e_r
    legs: list            # (J_rho (14,), extension s [m], kind 0 rotor / 1 stator)


@dataclass
class ScrewLinearisation:
    """Linearisation of steady screw motion of :class:`Kane3D`.

    ``rates`` (complex, [1/s], fastest growth first) with eigenvectors ``vectors`` (columns, over
    ``labels``: ``x, y`` [mm], ``L theta_x, L theta_y, L theta_z`` [mm], then the speeds [mm/s]:
    ``V``, ``L Omega``, ``R phi_dot``) and a name each (``kinds``): ``speed`` (the rotor speed
    and the axial speed through the screw) or ``axial`` (the axial speed alone: its creep) where
    those carry more than the positions' rates, else ``roll`` (nine tenths of the position part
    in the stator's roll) or ``offset/tilt`` (the whirls, and with creep the fast relaxations of
    the lateral slips, -1e4 to -1e6 1/s), ``neutral`` (``|rate| < 1e-6`` 1/s). ``A`` is the state matrix over
    ``labels``. ``steady``: stator offset ``(x, y)`` [m], tilt ``(theta_x, theta_y)`` [rad],
    roll rate [rad/s], axial speed [m/s], the holding torque ``T_m`` [N m], the leg extensions
    (6,) [m], whether they are within the leg travel, and the lateral slips (6,) [m/s] of the
    steady motion.
    """

    contact: str
    omega: float
    alpha: float
    rates: np.ndarray
    vectors: np.ndarray
    kinds: list
    labels: list
    A: np.ndarray
    steady: dict = field(default_factory=dict)

    def transverse(self) -> np.ndarray:
        """Exponents of the offset/tilt modes, fastest growth first (the four whirls, then, with
        creep, the lateral slips' fast relaxations)."""
        return self.rates[[i for i, k in enumerate(self.kinds) if k == "offset/tilt"]]

    def largest_growth(self) -> float:
        """Largest real part among the non-neutral exponents [1/s]."""
        return float(max(r.real for r, k in zip(self.rates, self.kinds) if k != "neutral"))

    def mode_table(self, i: int) -> list[tuple[str, complex]]:
        """Mode ``i``'s position part scaled to 1 mm of its largest entry: ``(label, amplitude)``."""
        v = self.vectors[:, i]
        npos = 5
        big = v[np.argmax(np.abs(v[:npos]))] if np.abs(v[:npos]).max() > 0 else v[np.argmax(np.abs(v))]
        v = v / big
        return [(lab, complex(x)) for lab, x in zip(self.labels, v)]


class Kane3D:
    """The 3-D model (module docstring).

    Parameters
    ----------
    params : RobotParams
        Three wheels per ring (the MJCF's).
    contact : {"rolling", "creep"}
    creep : float or sequence of 6 floats
        ``contact="creep"``: lateral creep coefficients [N s/m] (rotor wheels 0..2, stator wheels
        0..2; one value for all).
    pipe, gravity
        As for the plants: the pipe axis is the world z axis, gravity
        ``(-g cos(incl), 0, -g sin(incl))`` (the MJCF scene's).
    friction_velocity : float
        ``omega_f`` of Eq. 13's smooth sign [rad/s] (the corrected model's default).
    scrub_velocity : float
        ``omega_s`` of the contact patches' scrub law [rad/s] (the corrected model's default; the
        patch, ``params.contact_patch_radius > 0``, acts on all six wheels as in the MJCF). The
        motors' reflected inertias (``params`` actuator options) are the MJCF's joint armature.
    """

    def __init__(self, params: RobotParams, *, contact: str = "rolling", creep=None,
                 pipe: str | float = "horizontal", gravity: bool = False, friction_velocity: float = 1e-2,
                 scrub_velocity: float = 0.05):
        from pipesim.checks import check_bool, check_instance, check_number
        from pipesim.stability.analysis import check_pipe

        check_instance(params, "Kane3D(params=...)", RobotParams, "a RobotParams (e.g. load_params('table3'))")
        if contact not in CONTACTS:
            raise ConfigError(f"contact must be one of {', '.join(CONTACTS)}, got {contact!r}")
        gravity = check_bool(gravity, "Kane3D(gravity=...)")
        friction_velocity = check_number(friction_velocity, "Kane3D(friction_velocity=...)", positive=True)
        if params.n_wheels != _N:
            raise ConfigError(f"the 3-D model has three legs per ring (the MJCF's), got n_wheels {params.n_wheels}")
        self.params = params
        self.contact = contact
        if contact == "creep":
            if creep is None:
                raise ConfigError("contact 'creep' needs creep coefficients [N s/m] (creep=...)")
            c = np.broadcast_to(np.asarray(creep, dtype=float), (2 * _N,)).copy()
            if not np.all(np.isfinite(c) & (c > 0)):
                raise ConfigError(f"creep coefficients must be finite and > 0 N s/m, got {c}")
            self.creep = c
        else:
            self.creep = None
        self.pipe = check_pipe(pipe, params, ("kane",), "Kane3D(pipe=...)")   # features and radius: refused
        incl = self.pipe.inclination
        g = params.gravity if gravity else 0.0
        self.gravity = np.array([-g * math.cos(incl), 0.0, -g * math.sin(incl)])
        self.gravity[np.abs(self.gravity) < 1e-12] = 0.0
        self.friction_velocity = float(friction_velocity)
        if not (math.isfinite(scrub_velocity) and scrub_velocity > 0):
            raise ConfigError(f"scrub_velocity must be a finite rate > 0 rad/s, got {scrub_velocity}")
        self.scrub_velocity = float(scrub_velocity)
        self._scrub = params.scrub_torque_max if params.contact_patch_radius > 0 else 0.0
        self.geo = RollingGeometry.from_params(params)
        self.bd = body_data(params)
        self._rho0 = (params.pipe_radius - params.wheel_radius, params.pipe_radius - params.stator_wheel_radius)

    # ---- kinematics ---------------------------------------------------------------------------
    def frame(self, X: np.ndarray, Rs: np.ndarray, phi: float, alpha: float) -> _Frame:
        """Body Jacobians, contact rows and leg rows at a configuration."""
        bd = self.bd
        e = Rs[:, 2]
        I3 = np.eye(3)
        Jv_s = np.zeros((3, NW))
        Jv_s[:, 0:3] = I3
        Jw_s = np.zeros((3, NW))
        Jw_s[:, 3:6] = I3
        Jw_r = Jw_s.copy()
        Jw_r[:, _PHI] = e
        bodies = []
        ms, itr, iax = bd.stator
        bodies.append((ms, Jv_s, Jw_s, itr * I3 + (iax - itr) * np.outer(e, e)))
        mr, rtr, rax = bd.rotor
        lever = self.geo.L * e
        Jv_r = Jv_s.copy()
        Jv_r[:, 3:6] = -_skew(lever)
        bodies.append((mr, Jv_r, Jw_r, rtr * I3 + (rax - rtr) * np.outer(e, e)))
        contact, legs, normal_rate = [], [], []
        wheels = self.geo.wheels_at(X, Rs, phi, alpha)
        n0 = wheels[0][1]
        mg, jg = bd.gear
        Jw_g = Jw_r.copy()
        Jw_g[:, _ALPHA] = n0
        bodies.append((mg, Jv_r, Jw_g, jg * I3))
        for i, (p, n, a, lev, r, is_rotor, _) in enumerate(wheels):
            k = i % _N
            J0 = Jv_s.copy()
            J0[:, 3:6] = -_skew(lev)
            if is_rotor:
                J0[:, _PHI] = _cross(e, lev)
            pxy = np.array([p[0], p[1], 0.0])
            Jrho = -(pxy @ J0) / (pxy @ n)
            Jc = J0 + np.outer(n, Jrho)
            if is_rotor:
                Jw_leg = Jw_r.copy()
                Jw_leg[:, _ALPHA] = n
                Jw_wh = Jw_leg.copy()
                Jw_wh[:, 8 + k] = a
                ml, jl = bd.rotor_leg
                mw, i_sp, i_d = bd.rotor_wheel
            else:
                Jw_leg = Jw_s
                Jw_wh = Jw_s.copy()
                Jw_wh[:, 11 + k] = a
                ml, jl = bd.stator_leg
                mw, i_sp, i_d = bd.stator_wheel
            bodies.append((ml, Jc, Jw_leg, jl * I3))
            bodies.append((mw, Jc, Jw_wh, i_d * I3 + (i_sp - i_d) * np.outer(a, a)))
            er = pxy / math.hypot(p[0], p[1])
            JP = Jc - _skew(r * er) @ Jw_wh
            lat = a - (a @ er) * er
            lat /= np.linalg.norm(lat)
            contact.append((JP, lat, _cross(er, lat)))
            normal_rate.append(er @ Jw_wh)
            legs.append((Jrho, float(lev @ n) - self._rho0[0 if is_rotor else 1], 0 if is_rotor else 1))
        return _Frame(bodies=bodies, contact=contact, legs=legs, normal_rate=normal_rate)

    def _independent(self, alpha_free: bool) -> list[int]:
        ind = [_PHI] + ([_ALPHA] if alpha_free else [])
        return (list(range(6)) + ind) if self.contact == "creep" else ind

    def null_space(self, fr: _Frame, alpha_free: bool) -> np.ndarray:
        """``N`` (14, nu): ``w = N u`` satisfies the contact constraints (dependent speeds solved)."""
        rows = []
        for JP, lat, roll in fr.contact:
            if self.contact == "rolling":
                rows.append(lat @ JP)
            rows.append(roll @ JP)
        B = np.array(rows)
        ind = self._independent(alpha_free)
        held = [] if alpha_free else [_ALPHA]
        dep = [j for j in range(NW) if j not in ind and j not in held]
        N = np.zeros((NW, len(ind)))
        N[ind, range(len(ind))] = 1.0
        N[dep, :] = -np.linalg.solve(B[:, dep], B[:, ind])
        return N

    def _velocities(self, X, Rs, phi, alpha, u, alpha_free):
        fr = self.frame(X, Rs, phi, alpha)
        w = self.null_space(fr, alpha_free) @ u
        return np.concatenate([np.concatenate([Jv @ w, Jw @ w]) for _, Jv, Jw, _ in fr.bodies] + [w])

    # ---- Kane's equations ---------------------------------------------------------------------
    def equations(self, X, Rs, phi: float, alpha: float, u: np.ndarray, *, T_m: float = 0.0, T_s: float = 0.0,
                  alpha_free: bool = True):
        """Kane's equations ``M_u u_dot = f_u`` at a configuration and independent speeds ``u``.

        Returns ``(M_u, f_u, w, frame)``: ``u`` is ``(phi_dot[, alpha_dot])`` (rolling) or
        ``(V, Omega, phi_dot[, alpha_dot])`` (creep); ``alpha_dot`` only with ``alpha_free``.
        """
        X = np.asarray(X, dtype=float)
        u = np.asarray(u, dtype=float)
        fr = self.frame(X, Rs, phi, alpha)
        N = self.null_space(fr, alpha_free)
        w = N @ u
        # velocity-product accelerations: d/dt of every body's (v, omega) at fixed u along the motion
        a0 = self._rate_along(X, Rs, phi, alpha, w, lambda *c: self._velocities(*c, u, alpha_free))
        bd = self.bd
        nu = len(u)
        M = np.zeros((nu, nu))
        f = np.zeros(nu)
        Qw = np.zeros(NW)
        for b, (m, Jv, Jw, I) in enumerate(fr.bodies):
            Pv, Pw = Jv @ N, Jw @ N
            av, aw = a0[6 * b: 6 * b + 3], a0[6 * b + 3: 6 * b + 6]
            om = Jw @ w
            M += m * Pv.T @ Pv + Pw.T @ I @ Pw
            f -= m * Pv.T @ av + Pw.T @ (I @ aw + _cross(om, I @ om))
            Qw += m * (Jv.T @ self.gravity)
        p = self.params
        for Jrho, s, kind in fr.legs:
            force = p.normal_force - p.spring_stiffness * s - bd.leg_damping[kind] * (Jrho @ w)
            Qw += force * Jrho
        phid, alphad = w[_PHI], w[_ALPHA]
        Tf = p.axle_friction_torque_max * abs(math.sin(alpha)) * math.tanh(phid / self.friction_velocity)
        Qw[_PHI] += T_m - bd.rotor_damping * phid - Tf
        Qw[_ALPHA] += T_s - bd.steer_damping * alphad
        if self.contact == "creep":
            for c, (JP, lat, _) in zip(self.creep, fr.contact):
                Qw -= c * (lat @ JP @ w) * (JP.T @ lat)
        # the motors' reflected inertias: energy J q_dot^2 / 2 in the joint's own rate (armature)
        wd0 = a0[6 * len(fr.bodies):]                   # d/dt (N u) at fixed u
        for j, arm in ((_PHI, bd.rotor_armature), (_ALPHA, bd.steer_armature)):
            if arm:
                M += arm * np.outer(N[j], N[j])
                f -= arm * N[j] * wd0[j]
        # contact patches: scrub torque about each contact normal, the corrected model's
        # saturated-linear law (bound T_sc at omega_s)
        if self._scrub:
            for Jn in fr.normal_rate:
                wn = (Jn @ w) / self.scrub_velocity
                Qw -= self._scrub * min(1.0, max(-1.0, wn)) * Jn
        f += N.T @ Qw
        return M, f, w, fr

    @staticmethod
    def _rate_along(X, Rs, phi, alpha, w, fun):
        """Time derivative of ``fun(X, Rs, phi, alpha)`` along the motion with speeds ``w``
        (centred differences, Richardson-extrapolated)."""
        scale = max(np.abs(w[0:3]).max() / 0.1, np.abs(w[3:8]).max())
        if scale == 0.0:
            return np.zeros_like(fun(X, Rs, phi, alpha))
        h = 2e-3 / scale

        def at(t):
            return fun(X + t * w[0:3], _rot(t * w[3:6]) @ Rs, phi + t * w[_PHI], alpha + t * w[_ALPHA])

        d1 = (at(h) - at(-h)) / (2.0 * h)
        d2 = (at(0.5 * h) - at(-0.5 * h)) / h
        return (4.0 * d2 - d1) / 3.0

    # ---- steady screw motion -------------------------------------------------------------------
    def _state_rhs(self, x, alpha, T_m, hold):
        """``x = (X (3), theta (3), phi, u)``; ``hold``: ("servo", k_v, omega) or ("prescribed", omega)."""
        X, th, phi, u = x[0:3], x[3:6], x[6], x[7:]
        Rs = _rot(th)
        if hold[0] == "prescribed":
            u = u.copy()
            u[-1] = hold[1]
            M, f, w, _ = self.equations(X, Rs, phi, alpha, u, T_m=0.0, alpha_free=False)
            ud = np.zeros_like(u)
            if len(u) > 1:
                ud[:-1] = np.linalg.solve(M[:-1, :-1], f[:-1])
        else:
            _, kv, om = hold
            tm = T_m + kv * (om - u[-1])
            M, f, w, _ = self.equations(X, Rs, phi, alpha, u, T_m=tm, alpha_free=False)
            ud = np.linalg.solve(M, f)
        return np.concatenate([w[0:3], _left_jacobian_inverse(th) @ w[3:6], [w[_PHI]], ud])

    def screw(self, omega: float, alpha: float, *, speed_bandwidth: float = 50.0, phi: float = 0.0,
              newton: int = 8) -> ScrewLinearisation:
        """Linearisation about steady screw motion at rotor speed ``omega`` [rad/s] and ``alpha``
        [rad] held (module docstring). ``speed_bandwidth`` ``k_v / m_phi`` [1/s] of the speed
        servo (the held MuJoCo plant's 50), ``inf``: the speed prescribed."""
        from pipesim.checks import check_number

        omega = check_number(omega, "Kane3D.screw(omega=...)")
        alpha = check_number(alpha, "Kane3D.screw(alpha=...)")
        if not (math.isfinite(omega) and omega > 0):
            raise ConfigError(f"speed must be a finite rotor speed > 0 rad/s, got {omega}")
        if not (math.isfinite(alpha) and abs(alpha) < 0.5 * math.pi - 1e-3):
            raise ConfigError(f"alpha must lie in (-pi/2, pi/2) rad, got {alpha}")
        creep = self.contact == "creep"
        nu = 7 if creep else 1
        x = np.zeros(7 + nu)
        x[6] = phi
        x[-1] = omega
        if creep:                                  # start from rolling on the axis
            x[7 + 2] = self.params.pipe_radius * math.tan(alpha) * omega
        if math.isinf(speed_bandwidth):
            hold = ("prescribed", omega)
        else:
            if not speed_bandwidth > 0:
                raise ConfigError(f"speed_bandwidth must be > 0 1/s or inf, got {speed_bandwidth}")
            from pipesim.dynamics.corrected import CorrectedModel

            # the held MuJoCo plant's gain: k_v = speed_bandwidth * m_phi of the corrected model
            m_phi = float(CorrectedModel(self.params, pipe="horizontal", gravity=False).mass_phi(alpha))
            hold = ("servo", speed_bandwidth * m_phi, omega)
        across = bool(np.abs(self.gravity[:2]).max() > 0)
        # unknowns: x, y, theta (3), the speeds but phi_dot, the holding torque; residuals: the
        # rates of x, y, theta_x, theta_y (and theta_z where gravity acts across), all accelerations
        unk = [0, 1, 3, 4, 5] + [7 + j for j in range(nu - 1)]
        res_idx = [0, 1, 3, 4] + ([5] if across else []) + list(range(7, 7 + nu))

        def residual(y):
            xx = x.copy()
            xx[unk] = y[:-1]
            xx[-1] = omega
            r = self._state_rhs(xx, alpha, y[-1], hold)
            return r[res_idx], xx

        def scaled_jac(y, r0):
            J = np.zeros((len(r0), len(y)))
            for j in range(len(y)):
                h = 1e-7 if j < len(y) - 1 else 1e-7 * max(1.0, abs(y[-1]))
                yp, ym = y.copy(), y.copy()
                yp[j] += h
                ym[j] -= h
                J[:, j] = (residual(yp)[0] - residual(ym)[0]) / (2 * h)
            return J

        y = np.concatenate([x[unk], [0.0]])
        if hold[0] == "servo":             # the holding torque: the rotor's acceleration is affine in it
            a0, a1 = residual(y)[0][-1], residual(y + np.eye(len(y))[-1])[0][-1]
            y[-1] = -a0 / (a1 - a0)
        r0, xs = residual(y)
        tm_index = len(y) - 1
        for _ in range(newton):
            if np.abs(r0).max() < 1e-9:       # [m/s, rad/s, m/s^2, rad/s^2]: the differences' noise
                break
            J = scaled_jac(y, r0)
            if hold[0] == "prescribed":
                J[:, tm_index] = 0.0
            step = np.linalg.lstsq(J, -r0, rcond=1e-12)[0]
            y = y + step
            r0, xs = residual(y)
            if np.abs(step[:-1]).max() < 1e-13:
                break
        steady_res = float(np.abs(r0).max())
        # linearisation: centred differences of the full state equations
        n = len(xs)
        A = np.zeros((n, n))
        steps = np.array([1e-7] * 3 + [1e-6] * 3 + [1e-6] + [1e-6] * nu)
        for j in range(n):
            xp, xm = xs.copy(), xs.copy()
            xp[j] += steps[j]
            xm[j] -= steps[j]
            A[:, j] = (self._state_rhs(xp, alpha, y[-1], hold) - self._state_rhs(xm, alpha, y[-1], hold)) / (2 * steps[j])
        keep = [j for j in range(n) if j not in (2, 6)]          # z and phi are cyclic
        L = self.geo.L
        R = self.params.pipe_radius
        S = np.diag(([1e3, 1e3] + [1e3 * L] * 3) + ([1e3, 1e3, 1e3] + [1e3 * L] * 3 if creep else []) + [1e3 * R])
        Ak = A[np.ix_(keep, keep)]
        ev, vec = np.linalg.eig(Ak)
        vec = S @ vec
        labels = ["x", "y", "L theta_x", "L theta_y", "L theta_z"]
        if creep:
            labels += ["V_x", "V_y", "V_z", "L Omega_x", "L Omega_y", "L Omega_z"]
        labels += ["R phi_dot"]
        kinds = [self._classify(vec[:, i], ev[i], labels) for i in range(len(ev))]
        order = np.argsort(-ev.real)
        Xs, Rs = xs[0:3], _rot(xs[3:6])
        _, _, w, fr = self.equations(Xs, Rs, xs[6], alpha, xs[7:], alpha_free=False)
        steady = {"offset": xs[0:2].copy(), "tilt": xs[3:5].copy(), "roll_rate": float(w[5]),
                  "axial_speed": float(w[2]), "T_m": float(y[-1]) if hold[0] == "servo" else float("nan"),
                  "leg_extensions": np.array([s for _, s, _ in fr.legs]),
                  "lateral_slips": np.array([lat @ JP @ w for JP, lat, _ in fr.contact]),
                  "within_travel": bool(all(abs(s) <= self.params.leg_travel for _, s, _ in fr.legs)),
                  "residual": steady_res}
        return ScrewLinearisation(contact=self.contact, omega=omega, alpha=alpha, rates=ev[order].astype(complex),
                                  vectors=vec[:, order], kinds=[kinds[i] for i in order], labels=labels,
                                  A=Ak, steady=steady)

    @staticmethod
    def _classify(v: np.ndarray, rate: complex, labels: list) -> str:
        """Name a mode: the positions' velocities are ``rate`` times the positions, so the
        position part (times ``|rate|``, at least the speed servo's 50 1/s) is weighed against
        the speeds that are not positions' rates (the rotor speed, the axial speed)."""
        if abs(rate) < 1e-6:
            return "neutral"
        w = np.abs(v) ** 2
        pos = float(w[:5].sum()) * max(abs(rate), 50.0) ** 2
        w_phi = float(w[labels.index("R phi_dot")])
        w_z = float(w[labels.index("V_z")]) if "V_z" in labels else 0.0
        if w_phi + w_z > pos:
            # the servo's mode carries the axial speed along through the screw (tan(alpha) of it)
            return "speed" if w_phi > 0.05 * (w_phi + w_z) else "axial"
        return "roll" if w[4] > 0.9 * w[:5].sum() else "offset/tilt"
