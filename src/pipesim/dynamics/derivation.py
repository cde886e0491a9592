"""Symbolic derivation of the corrected model with ``sympy.physics.mechanics.KanesMethod``.

An independent route to the equations hand-written in :mod:`pipesim.dynamics.corrected`: the
robot is built body by body in 3-D (rotor, stator, every leg, fork, wheel and the
differential's input gear), the wheels' no-slip conditions at the wall are given to Kane's
method as *velocity* constraints (nonholonomic), and Kane's equations are solved for
``(phi_ddot, alpha_ddot)``. Nothing from the hand derivation is used here.

Use :func:`derive` to get the symbolic result and :func:`numeric_accel` to evaluate it for a
parameter set. Deriving takes a few seconds; results are cached per (n_wheels,). Needs sympy, the
``derivation`` extra (``pip install 'pipesim[derivation]'``); nothing else in pipesim imports it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pipesim.extras import require
from pipesim.params import RobotParams

sp = require("sympy", "the symbolic derivation (pipesim.dynamics.derivation)")
from sympy.physics import mechanics as me  # noqa: E402 - after the check that sympy is installed

__all__ = ["Derivation", "derive", "numeric_accel", "SYMBOLS"]

#: Parameter symbols and the RobotParams field (or derived property) each stands for.
SYMBOLS = {
    "b": "leg_length",
    "r": "wheel_radius",
    "r_s": "stator_wheel_radius",
    "m_w": "wheel_mass",
    "m_l": "leg_mass",
    "M_r": "rotor_mass",
    "M_s": "stator_mass",
    "m_sl": "stator_leg_mass",
    "m_sw": "stator_wheel_mass",
    "m_g": "steer_input_mass",
    "I_B": "rotor_polar_inertia",
    "I_s": "wheel_spin_inertia",
    "I_d": "wheel_diametral_inertia",
    "J_l": "leg_axial_inertia",
    "J_g": "steer_input_inertia",
    "I_ss": "stator_wheel_spin_inertia",
    "K_f": "rotor_damping",
    "c_s": "steer_damping",
    "T_f0": "axle_friction_torque_max",
    "J_mr": "rotor_armature",
    "J_ms": "steer_armature",
    "T_sc": "scrub_torque_max",
}


@dataclass(frozen=True)
class Derivation:
    """Result of :func:`derive`.

    ``accel`` is the 2-vector ``(phi_ddot, alpha_ddot)`` as a function of the state symbols
    ``phid, alpha, alphad``, inputs ``T_m, T_s``, axial external force ``F_ax``, axial gravity
    ``g_ax``, the friction smoothing velocities ``w_f`` (axle) and ``w_s`` (contact patches'
    scrub) and the parameter symbols :data:`SYMBOLS`.
    ``zdot`` is the constraint's axial velocity and ``kinetic_energy`` the constrained kinetic
    energy. ``spins`` are the wheels' spin angles: the frames carry them, the physics must not
    depend on them (the wheels are axisymmetric); a test checks it.
    """

    n_wheels: int
    accel: sp.Matrix
    mass_matrix: sp.Matrix
    zdot: sp.Expr
    kinetic_energy: sp.Expr
    state: tuple
    inputs: tuple
    extra: tuple
    params: tuple
    spins: tuple


@functools.lru_cache(maxsize=4)
def derive(n_wheels: int = 3) -> Derivation:
    """Build the multibody system and apply Kane's method (see module docstring)."""
    t = me.dynamicsymbols._t
    phi, alpha, z = me.dynamicsymbols("phi alpha z")
    thetas = me.dynamicsymbols(f"theta0:{n_wheels}")
    sigmas = me.dynamicsymbols(f"sigma0:{n_wheels}")
    u_phi, u_alpha, u_z = me.dynamicsymbols("u_phi u_alpha u_z")
    u_th = me.dynamicsymbols(f"u_th0:{n_wheels}")
    u_sg = me.dynamicsymbols(f"u_sg0:{n_wheels}")

    P = {name: sp.Symbol(name, positive=True) for name in SYMBOLS}
    P["K_f"] = sp.Symbol("K_f", nonnegative=True)
    P["c_s"] = sp.Symbol("c_s", nonnegative=True)
    P["T_f0"] = sp.Symbol("T_f0", nonnegative=True)
    for name in ("J_mr", "J_ms", "T_sc"):
        P[name] = sp.Symbol(name, nonnegative=True)
    T_m, T_s, F_ax, g_ax, w_f, w_s = sp.symbols("T_m T_s F_ax g_ax w_f w_s", real=True)
    b, r, r_s = P["b"], P["r"], P["r_s"]

    N = me.ReferenceFrame("N")
    O = me.Point("O")  # robot centre on the pipe axis
    O.set_vel(N, u_z * N.z)
    world = me.Point("world")
    world.set_vel(N, 0)

    A = N.orientnew("A", "Axis", [phi, N.z])  # rotor
    A.set_ang_vel(N, u_phi * N.z)
    G = A.orientnew("G", "Axis", [alpha, A.x])  # differential input gear, on the axis
    G.set_ang_vel(A, u_alpha * A.x)

    bodies = []
    loads = []

    def particle_weight(point, mass):
        loads.append((point, -mass * g_ax * N.z))

    stator = me.RigidBody("stator", O, N, P["M_s"], (me.inertia(N, 1, 1, 1), O))
    rotor = me.RigidBody("rotor", O, A, P["M_r"], (me.inertia(A, 0, 0, P["I_B"]), O))
    gear = me.RigidBody("gear", O, G, P["m_g"], (me.inertia(G, P["J_g"], P["J_g"], P["J_g"]), O))
    # the motors' rotors as seen through their gears: a rotor-drive armature turning with the
    # rotor about the pipe axis and a steering-drive armature turning with the input gear, each
    # with inertia about its own axis only (a joint-space armature: no gyroscopic coupling)
    rotor_motor = me.RigidBody("rotor_motor", O, A, 0, (me.inertia(A, 0, 0, P["J_mr"]), O))
    steer_motor = me.RigidBody("steer_motor", O, G, 0, (me.inertia(G, P["J_ms"], 0, 0), O))
    bodies += [stator, rotor, gear, rotor_motor, steer_motor]
    for body in (stator, rotor, gear):
        particle_weight(O, body.mass)

    constraints = []
    for k in range(n_wheels):
        beta = 2 * sp.pi * k / n_wheels
        L = A.orientnew(f"L{k}", "Axis", [beta, A.z])  # leg frame: x radial, y tangential, z axial
        L.set_ang_vel(A, 0)
        F = L.orientnew(f"F{k}", "Axis", [alpha, L.x])  # fork, steered about the leg axis
        F.set_ang_vel(L, u_alpha * L.x)
        W = F.orientnew(f"W{k}", "Axis", [thetas[k], F.z])  # wheel: axle F.z (= pipe axis at alpha 0)
        W.set_ang_vel(F, u_th[k] * F.z)
        C = O.locatenew(f"C{k}", b * L.x)
        C.v2pt_theory(O, N, A)
        contact = C.locatenew(f"P{k}", r * L.x)
        contact.v2pt_theory(C, N, W)  # velocity of the wheel's material point at the wall
        v = contact.vel(N)
        # The wall's tangent plane at the contact is spanned by F.y (rolling direction) and F.z
        # (the axle). No slip along the axle (lateral) is the screw constraint, the same for every
        # wheel, so it is stated once; no slip along F.y is each wheel's rolling constraint.
        if k == 0:
            constraints.append(v.dot(F.z))
        constraints.append(v.dot(F.y))
        leg = me.RigidBody(f"leg{k}", C, F, P["m_l"], (me.inertia(F, P["J_l"], P["J_l"], P["J_l"]), C))
        wheel = me.RigidBody(f"wheel{k}", C, W, P["m_w"], (me.inertia(W, P["I_d"], P["I_d"], P["I_s"]), C))
        bodies += [leg, wheel]
        # the contact patch's scrub torque on the wheel about the wall normal (the leg axis),
        # against the wheel's spin about it relative to the (resting) wall
        spin_n = W.ang_vel_in(N).dot(L.x)
        loads.append((W, -P["T_sc"] * sp.Max(-1, sp.Min(1, spin_n / w_s)) * L.x))
        particle_weight(C, P["m_l"])
        particle_weight(C, P["m_w"])

        gamma = 2 * sp.pi * (k + sp.Rational(1, 2)) / n_wheels
        S = N.orientnew(f"S{k}", "Axis", [gamma, N.z])  # stator leg frame (does not turn)
        SW = S.orientnew(f"SW{k}", "Axis", [sigmas[k], S.y])  # axle tangential: rolls along z
        SW.set_ang_vel(S, u_sg[k] * S.y)
        SC = O.locatenew(f"SC{k}", (b + r - r_s) * S.x)
        SC.v2pt_theory(O, N, S)
        s_contact = SC.locatenew(f"SP{k}", r_s * S.x)
        s_contact.v2pt_theory(SC, N, SW)
        constraints.append(s_contact.vel(N).dot(N.z))
        sleg = me.Particle(f"sleg{k}", SC, P["m_sl"])
        swheel = me.RigidBody(f"swheel{k}", SC, SW, P["m_sw"], (me.inertia(SW, P["I_ss"], P["I_ss"], P["I_ss"]), SC))
        bodies += [sleg, swheel]
        particle_weight(SC, P["m_sl"])
        particle_weight(SC, P["m_sw"])

    # Applied torques: motor between stator and rotor, steering motor between rotor and gear;
    # damping K_f and Eq. 13's friction (smooth sign) on the rotor; steering damping on the gear.
    friction = P["T_f0"] * sp.Abs(sp.sin(alpha)) * sp.tanh(u_phi / w_f)
    loads += [
        (A, (T_m - P["K_f"] * u_phi - friction) * N.z),
        (N, -(T_m - P["K_f"] * u_phi - friction) * N.z),
        (G, (T_s - P["c_s"] * u_alpha) * A.x),
        (A, -(T_s - P["c_s"] * u_alpha) * A.x),
        (O, F_ax * N.z),
    ]

    q_ind = [phi, alpha]
    q_dep_all = [z, *thetas, *sigmas]
    u_ind = [u_phi, u_alpha]
    u_dep = [u_z, *u_th, *u_sg]
    kd = [phi.diff(t) - u_phi, alpha.diff(t) - u_alpha, z.diff(t) - u_z]
    kd += [th.diff(t) - u for th, u in zip(thetas, u_th)]
    kd += [sg.diff(t) - u for sg, u in zip(sigmas, u_sg)]
    kane = me.KanesMethod(
        N, q_ind=q_ind + q_dep_all, u_ind=u_ind, u_dependent=u_dep,
        kd_eqs=kd, velocity_constraints=constraints,
    )
    # Stator's N-frame torque reaction: the stator is the reference N here (it does not turn),
    # so torques "on N" do no work and are dropped.
    loads_eff = [ld for ld in loads if ld[0] is not N]
    fr, frstar = kane.kanes_equations(bodies, loads_eff)

    # Solve the velocity constraints for the dependent speeds and substitute them.
    sol = sp.solve(constraints, u_dep, dict=True)[0]
    sol = {k: sp.simplify(v) for k, v in sol.items()}
    udots = [u.diff(t) for u in u_dep]
    sol_dot = {u.diff(t): sp.diff(sol[u], t).subs({phi.diff(t): u_phi, alpha.diff(t): u_alpha}) for u in u_dep}
    eqs = (fr + frstar)
    eqs = eqs.subs(sol_dot).subs(sol)
    ud_ind = [u_phi.diff(t), u_alpha.diff(t)]
    Mm = eqs.jacobian(ud_ind)
    rest = eqs.subs({ud: 0 for ud in ud_ind})
    phid_s, alpha_s, alphad_s = sp.symbols("phid alpha alphad", real=True)
    spin_s = sp.symbols(f"th0:{n_wheels}", real=True) + sp.symbols(f"sg0:{n_wheels}", real=True)
    rename = {u_phi: phid_s, u_alpha: alphad_s, alpha: alpha_s}
    rename.update(dict(zip([*thetas, *sigmas], spin_s)))
    Mm = sp.simplify(Mm.subs(rename))
    rest = rest.subs(rename)
    accel = -Mm.LUsolve(rest)

    ke = sum(body.kinetic_energy(N) for body in bodies)
    ke = ke.subs(sol).subs(rename)
    zdot = sol[u_z].subs(rename)
    return Derivation(
        n_wheels=n_wheels,
        accel=accel,
        mass_matrix=Mm,
        zdot=zdot,
        kinetic_energy=ke,
        state=(phid_s, alpha_s, alphad_s),
        inputs=(T_m, T_s),
        extra=(F_ax, g_ax, w_f, w_s),
        params=tuple(P[name] for name in SYMBOLS),
        spins=spin_s,
    )


def _param_values(params: RobotParams) -> list[float]:
    return [float(getattr(params, attr)) for attr in SYMBOLS.values()]


@functools.lru_cache(maxsize=8)
def _lambdified(n_wheels: int):
    d = derive(n_wheels)
    args = (*d.state, *d.inputs, *d.extra, *d.params, *d.spins)
    return sp.lambdify(args, d.accel, modules="numpy")


def numeric_accel(
    params: RobotParams, x: np.ndarray, u: np.ndarray, *, axial_force: float = 0.0,
    axial_gravity: float = 0.0, friction_velocity: float = 1e-2, scrub_velocity: float = 0.05,
    spin_angles: np.ndarray | None = None,
) -> np.ndarray:
    """``(phi_ddot, alpha_ddot)`` of the symbolic derivation at state ``x`` (4,) and input ``u`` (2,).

    ``spin_angles`` (2 n_wheels,): angles of the rotor then stator wheels about their axles [rad]
    (default zeros); the result must not depend on them.
    """
    f_acc = _lambdified(params.n_wheels)
    x = np.asarray(x, dtype=float)
    spins = np.zeros(2 * params.n_wheels) if spin_angles is None else np.asarray(spin_angles, dtype=float)
    out = f_acc(x[1], x[2], x[3], u[0], u[1], axial_force, axial_gravity, friction_velocity, scrub_velocity,
                *_param_values(params), *spins)
    return np.asarray(out, dtype=float).reshape(2)
