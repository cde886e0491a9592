"""The independent model: the robot in a true cylinder, every wheel rolling without slip.

A rigid stator free in six degrees of freedom, the rotor turning about the stator's axis by
``phi``, three steered rotor wheels (steering angle ``alpha`` held) and three straight stator
wheels, each a sphere of radius ``r`` on a radial leg whose length adjusts so that the wheel
touches the cylinder of radius ``R`` (the sprung legs keep every wheel on the wall). Nothing of
the MuJoCo plant is used: no contact softness, no wall planes, no solver.

Kinematics. Stator origin ``X`` (world, on the stator ring), orientation ``R_s`` (rotation
vector ``theta``), rotor ring at ``L`` (``ring_spacing``) along the stator axis ``e = R_s e_z``.
Wheel k of a ring sits at ``p = X + R_s (rho n_k + h e_z)``, ``n_k`` the radial unit of its leg
(azimuth ``2 pi k / 3``, plus ``phi`` on the rotor; ``h`` 0 or ``L``); its leg length ``rho``
solves ``|p_xy| = R - r`` (holonomic: the wheel on the wall). With the stator's velocity ``V``,
angular velocity ``Omega`` and the rotor rate ``phi_dot``, the wheel centre moves at

    v_c = V + Omega x (p - X) + phi_dot e x (p - X) [rotor wheels] + rho_dot R_s n_k ,

``rho_dot`` from ``d|p_xy|/dt = 0``. The wheel's material point at the contact ``p + r e_r``
(``e_r`` the outward radial unit at ``p``) has velocity ``v_c + omega_leg x r e_r +
spin x r e_r``; its component along the axle ``a`` (stator: the leg's tangential unit; rotor:
``cos(alpha) e - sin(alpha) R_s t_k``, the convention of :mod:`pipesim.multibody.mjcf`) is free
of the spin, so rolling without lateral slip is

    (v_c + omega_leg x r e_r) . a = 0        (six velocity constraints, nonholonomic)

and the component along ``a x e_r`` fixes each wheel's spin. The six constraints determine
``(V, Omega)`` for a given ``phi_dot``: the transverse coordinates ``q = (x, y, theta_x,
theta_y, theta_z)`` have no velocities of their own, so in steady screw motion (``phi_dot =
omega``, ``alpha`` held) they obey the kinematic equation ``dq/dphi = f(q, phi)`` whatever the
masses, springs, preload or damping (those set the normal forces, which only decide whether the
wheels stay on the wall and do not slip). Linearised about the axis, ``dq/dphi = A(phi) q``;
``A`` repeats every third of a turn, and the Floquet exponents per radian of rotor angle,
``kappa = log(eig(Phi)) / (2 pi / 3)`` with ``Phi`` the transition matrix over a third of a turn,
give the growth rates ``s = kappa omega`` [1/s]: proportional to the rotor speed, reversed in
sign when the rotor turns the other way.

On the axis (``q = 0``) the constraints give ``z_dot = R tan(alpha) phi_dot`` and the rotor
wheels' spin ``-(R / r) phi_dot / cos(alpha)``, the constraints of the corrected 4-state model
(:mod:`pipesim.dynamics.corrected`); :func:`axis_velocities` returns them for the test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipesim.params import RobotParams

__all__ = ["RollingGeometry", "transverse_rates", "axis_velocities", "floquet_exponents", "KinematicResult",
           "linear_matrix", "leg_extensions", "spring_stiffness_matrix", "creep_matrix", "creep_exponents",
           "onset_speed", "rolling_speed_creep_threshold"]

_N = 3


def _rot(theta: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector ``theta`` (3,) [rad] (Rodrigues)."""
    a = float(np.linalg.norm(theta))
    if a < 1e-300:
        return np.eye(3)
    k = theta / a
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(a) * K + (1.0 - math.cos(a)) * (K @ K)


@dataclass(frozen=True)
class RollingGeometry:
    """Geometry of the independent model [m]: pipe radius ``R``, wheel radii, ring spacing ``L``."""

    R: float
    r_rotor: float
    r_stator: float
    L: float

    @classmethod
    def from_params(cls, p: RobotParams) -> "RollingGeometry":
        if p.n_wheels != 3:
            from pipesim.errors import ParameterError

            raise ParameterError(f"the rolling model has three wheels per ring (the MJCF's), got n_wheels {p.n_wheels}")
        return cls(R=p.pipe_radius, r_rotor=p.wheel_radius, r_stator=p.stator_wheel_radius, L=p.ring_spacing)

    def wheels(self, q: np.ndarray, phi: float, alpha: float):
        """Per wheel (rotor 0..2, stator 0..2): centre ``p``, leg unit ``R_s n``, axle ``a``,
        lever ``p - X``, radius, rotor flag, stator axis ``e``. ``q = (x, y, theta_x, theta_y, theta_z)``."""
        return self.wheels_at(np.array([q[0], q[1], 0.0]), _rot(np.array([q[2], q[3], q[4]])), phi, alpha)

    def wheels_at(self, X: np.ndarray, Rs: np.ndarray, phi: float, alpha: float):
        """:meth:`wheels` for a stator origin ``X`` (3,) [m] and orientation matrix ``Rs`` (3, 3)
        (the axial position ``X[2]`` changes nothing: the wall is a cylinder)."""
        X = np.asarray(X, dtype=float)
        e = Rs[:, 2]
        out = []
        for ring in ("rotor", "stator"):
            for k in range(_N):
                psi = 2.0 * math.pi * k / _N + (phi if ring == "rotor" else 0.0)
                n = Rs @ np.array([math.cos(psi), math.sin(psi), 0.0])
                t = Rs @ np.array([-math.sin(psi), math.cos(psi), 0.0])
                h = self.L if ring == "rotor" else 0.0
                r = self.r_rotor if ring == "rotor" else self.r_stator
                c0 = self.R - r
                w = X[:2] + h * e[:2]
                u = n[:2]
                uu, uw = u @ u, u @ w
                rho = (-uw + math.sqrt(uw * uw - uu * (w @ w - c0 * c0))) / uu
                p = X + h * e + rho * n
                a = (math.cos(alpha) * e - math.sin(alpha) * t) if ring == "rotor" else t
                out.append((p, n, a, p - X, r, ring == "rotor", e))
        return out


def _constraint_matrix(geo: RollingGeometry, q: np.ndarray, phi: float, alpha: float) -> np.ndarray:
    """``C`` (6, 7): lateral slip velocities of the six wheels per unit of ``(V (3), Omega (3), phi_dot)``."""
    C = np.zeros((2 * _N, 7))
    for i, (p, n, a, lever, r, is_rotor, e) in enumerate(geo.wheels(q, phi, alpha)):
        er = np.array([p[0], p[1], 0.0]) / math.hypot(p[0], p[1])
        pxy = np.array([p[0], p[1], 0.0])
        for j in range(7):
            V = np.zeros(3)
            Om = np.zeros(3)
            pd = 0.0
            if j < 3:
                V[j] = 1.0
            elif j < 6:
                Om[j - 3] = 1.0
            else:
                pd = 1.0
            v0 = V + np.cross(Om, lever)
            w_leg = Om.copy()
            if is_rotor:
                v0 = v0 + pd * np.cross(e, lever)
                w_leg = w_leg + pd * e
            rho_dot = -(pxy @ v0) / (pxy @ n)
            vc = v0 + rho_dot * n
            C[i, j] = (vc + np.cross(w_leg, r * er)) @ a
    return C


def transverse_rates(geo: RollingGeometry, q: np.ndarray, phi: float, alpha: float) -> np.ndarray:
    """``dq/dphi`` (5,) at ``q`` (5,): ``(V_x, V_y, Omega_x, Omega_y, Omega_z)`` per unit ``phi_dot``
    (the rotation-vector rate equals ``Omega`` to first order about the axis)."""
    C = _constraint_matrix(geo, np.asarray(q, dtype=float), phi, alpha)
    sol = np.linalg.solve(C[:, :6], -C[:, 6])
    return np.array([sol[0], sol[1], sol[3], sol[4], sol[5]])


def axis_velocities(geo: RollingGeometry, alpha: float, phi_dot: float = 1.0, phi: float = 0.0) -> dict:
    """On the axis: stator velocity ``V`` (3,), ``Omega`` (3,) and the rotor wheels' spin rates
    about their axles (3,) [rad/s] for ``phi_dot`` [rad/s] (from the constraints alone)."""
    q = np.zeros(5)
    C = _constraint_matrix(geo, q, phi, alpha)
    sol = np.linalg.solve(C[:, :6], -C[:, 6] * phi_dot)
    V, Om = sol[:3], sol[3:]
    spins = []
    for p, n, a, lever, r, is_rotor, e in geo.wheels(q, phi, alpha)[:_N]:
        er = np.array([p[0], p[1], 0.0]) / math.hypot(p[0], p[1])
        vc = V + np.cross(Om, lever) + phi_dot * np.cross(e, lever)
        w_leg = Om + phi_dot * e
        roll_dir = np.cross(a, er)
        # (vc + (w_leg + s a) x r e_r) . roll_dir = 0 ; (a x r e_r) . roll_dir = r |a x e_r|^2
        s = -((vc + np.cross(w_leg, r * er)) @ roll_dir) / (r * (roll_dir @ roll_dir))
        spins.append(s)
    return {"V": V, "Omega": Om, "spins": np.array(spins)}


def linear_matrix(geo: RollingGeometry, phi: float, alpha: float, h: float = 1e-6) -> np.ndarray:
    """``A(phi)`` (5, 5) = d(dq/dphi)/dq at the axis, centred differences with step ``h`` [m, rad]
    (the map is smooth; the error is O(h^2) ~ 1e-12 relative)."""
    A = np.zeros((5, 5))
    for j in range(5):
        dq = np.zeros(5)
        dq[j] = h
        A[:, j] = (transverse_rates(geo, dq, phi, alpha) - transverse_rates(geo, -dq, phi, alpha)) / (2 * h)
    return A


@dataclass
class KinematicResult:
    """Floquet exponents ``kappa`` (5,) per radian of rotor angle (growth rate ``kappa * omega``
    [1/s]), eigenvectors (columns, ``q = (x, y, theta_x, theta_y, theta_z)`` with angles times
    ``L`` so all are lengths [m]) and ``A0 = A(phi = 0)``."""

    alpha: float
    kappa: np.ndarray
    vectors: np.ndarray
    A0: np.ndarray

    def rates(self, omega: float) -> np.ndarray:
        return self.kappa * omega


def floquet_exponents(geo: RollingGeometry, alpha: float, *, n_phi: int = 12) -> KinematicResult:
    """Floquet exponents of ``dq/dphi = A(phi) q`` over a third of a turn.

    With three wheels per ring ``A`` does not depend on ``phi`` (the linear terms are sums like
    ``sum_k n_k n_k^T = 3/2 I``; measured: ``|A(0.7) - A(0)| < 4e-11``), so the exponents are the
    eigenvalues of ``A(0)``. That is checked at three angles; if it failed the transition matrix
    is integrated (RK4, ``n_phi`` steps over the third of a turn).
    """
    third = 2.0 * math.pi / _N
    A0 = linear_matrix(geo, 0.0, alpha)
    scale = max(1.0, float(np.abs(A0).max()))
    constant = all(np.abs(linear_matrix(geo, ph, alpha) - A0).max() < 1e-8 * scale
                   for ph in (0.3 * third, 0.55 * third, 0.8 * third))
    if constant:
        kappa, vec = np.linalg.eig(A0)
    else:
        hphi = third / n_phi
        Phi = np.eye(5)
        for i in range(n_phi):
            ph = i * hphi
            Am, Ah = linear_matrix(geo, ph + 0.5 * hphi, alpha), linear_matrix(geo, ph + hphi, alpha)
            k1 = linear_matrix(geo, ph, alpha) @ Phi
            k2 = Am @ (Phi + 0.5 * hphi * k1)
            k3 = Am @ (Phi + 0.5 * hphi * k2)
            k4 = Ah @ (Phi + hphi * k3)
            Phi = Phi + hphi / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        mu, vec = np.linalg.eig(Phi)
        kappa = np.log(mu.astype(complex)) / third
    kappa = kappa.astype(complex)
    S = np.diag([1.0, 1.0, geo.L, geo.L, geo.L])
    vec = S @ vec
    order = np.argsort(-kappa.real)
    return KinematicResult(alpha=alpha, kappa=kappa[order], vectors=vec[:, order], A0=A0)


# ---- creep: the wheels' lateral slip under the forces that the leg springs ask of the wall -----

def leg_extensions(geo: RollingGeometry, q: np.ndarray, phi: float, alpha: float) -> np.ndarray:
    """Leg lengths (6,) [m] at ``q`` minus those on the axis (positive: the leg extends)."""
    def lengths(qq):
        # lever p - X = rho n + h e with n a unit vector normal to e: rho = lever . n
        return np.array([lever @ n for _, n, _, lever, *_ in geo.wheels(qq, phi, alpha)])

    return lengths(np.asarray(q, dtype=float)) - lengths(np.zeros(5))


def spring_stiffness_matrix(geo: RollingGeometry, k: float, preload: float, alpha: float,
                            phi: float = 0.0, h: float = 1e-5) -> np.ndarray:
    """Stiffness (5, 5) of the six leg springs in ``q``: Hessian of
    ``U = sum(-F_N e + k e^2 / 2)`` over the leg extensions ``e(q)`` (the preload's term is the
    geometric stiffness of the true cylinder). Centred second differences, step ``h``."""
    def U(q):
        e = leg_extensions(geo, q, phi, alpha)
        return float(np.sum(-preload * e + 0.5 * k * e * e))

    K = np.zeros((5, 5))
    I = np.eye(5) * h
    for i in range(5):
        for j in range(i, 5):
            K[i, j] = K[j, i] = (U(I[i] + I[j]) - U(I[i] - I[j]) - U(-I[i] + I[j]) + U(-I[i] - I[j])) / (4 * h * h)
    return K


def creep_matrix(geo: RollingGeometry, k: float, preload: float, alpha: float, creep,
                 phi: float = 0.0) -> np.ndarray:
    """``G`` (5, 5) [1/s]: with a viscous lateral creep law ``F_i = -c_i s_i`` at each wheel
    (``s_i`` its lateral slip velocity [m/s], ``c_i`` [N s/m]) and no inertia, the transverse
    rates become

        dq/dt = omega A q - G q ,   G = P (J^T diag(c) J)^-1 K_u

    where ``J`` (6, 6) maps the stator velocities ``(V, Omega)`` to the slips, ``K_u`` is the
    spring stiffness (:func:`spring_stiffness_matrix`) carried to ``(V, Omega)`` and ``P`` keeps
    ``(V_x, V_y, Omega)``: the leg springs' centring force is held by the wall's lateral forces
    (``J^T F = -K_u q``), which need slip to exist. ``creep``: one ``c`` for every wheel or six
    (rotor wheels 0..2, stator wheels 0..2); ``c -> inf`` is the rolling model.
    """
    c = np.broadcast_to(np.asarray(creep, dtype=float), (2 * _N,))
    if not np.all(c > 0):
        raise ValueError(f"creep coefficients must be > 0 N s/m, got {c}")
    J = _constraint_matrix(geo, np.zeros(5), phi, alpha)[:, :6]
    K = spring_stiffness_matrix(geo, k, preload, alpha, phi)
    sel = [0, 1, 3, 4, 5]                 # q = (x, y, th_x, th_y, th_z) -> u = (V, Omega) indices
    Ku = np.zeros((6, 5))
    Ku[sel, :] = K
    G = np.linalg.solve(J.T @ (c[:, None] * J), Ku)
    return G[sel, :]


def creep_exponents(geo: RollingGeometry, alpha: float, omega: float, k: float, preload: float, creep) -> np.ndarray:
    """Exponents (4,) [1/s] of ``dq/dt = (omega A - G) q`` (:func:`creep_matrix`) on the offset
    and tilt ``(x, y, theta_x, theta_y)``, fastest growth first. The stator's roll
    ``theta_z`` is left out: nothing in ``A`` or ``G`` acts on it (its column is zero: the
    springs and the wheels do not resist a roll, the stator wheels' lateral creep only
    damps its rate), so it is a neutral direction of its own."""
    A = linear_matrix(geo, 0.0, alpha)
    M = omega * A - creep_matrix(geo, k, preload, alpha, creep)
    ev = np.linalg.eigvals(M[:4, :4]).astype(complex)
    return ev[np.argsort(-ev.real)]


def _bisect(above, lo: float, hi: float, steps: int) -> float:
    """The point where the predicate ``above`` (false at ``lo``, true at ``hi``) turns true:
    ``steps`` halvings of ``[lo, hi]``, the middle of the last interval."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if above(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def onset_speed(geo: RollingGeometry, alpha: float, k: float, preload: float, creep,
                omega_max: float = 1e3) -> float:
    """Rotor speed [rad/s] above which the creep model grows (largest real part of
    :func:`creep_exponents` crosses zero; bisection). ``inf`` if it is stable up to ``omega_max``,
    0 if it grows at any speed (no creep)."""
    def top(w):
        return float(creep_exponents(geo, alpha, w, k, preload, creep)[0].real)

    if top(omega_max) <= 0.0:
        return math.inf
    if top(1e-9) > 0.0:
        return 0.0
    return _bisect(lambda w: top(w) > 0.0, 0.0, omega_max, 80)


def rolling_speed_creep_threshold(geo: RollingGeometry, alpha: float, preload_compression: float,
                                  ratio_max: float = 1e6) -> float:
    """Wheels with a rolling-speed creep law (Kalker's linear theory: lateral force
    ``F = -C s / v``, ``v`` the wheel's rolling speed, ``C`` [N] the lateral creep coefficient):
    then ``c_i = C / v_i`` falls as ``1 / omega``, the creep term grows as ``omega`` like the
    kinematic one, and stability does not depend on the speed but on ``k / C``. Returns the
    smallest ``k / C`` [1/m] for which every exponent decays (``inf`` if none up to
    ``ratio_max``), with the preload ``F_N = k * preload_compression`` [m].

    Rolling speeds per unit rotor speed: rotor wheels ``R / cos(alpha)`` (Eq. 2), stator wheels
    ``R |tan(alpha)|`` (they roll at ``z_dot``).
    """
    v = np.array([geo.R / math.cos(alpha)] * _N + [geo.R * abs(math.tan(alpha))] * _N)

    def top(ratio):
        # k = 1, C = 1 / ratio: the growth per unit omega is homogeneous in (k, C, F_N)
        return float(creep_exponents(geo, alpha, 1.0, 1.0, preload_compression, (1.0 / ratio) / v)[0].real)

    if top(ratio_max) > 0.0:
        return math.inf
    return _bisect(lambda r: top(r) <= 0.0, 0.0, ratio_max, 100)
