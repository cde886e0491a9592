"""MuJoCo's own linearisation about steady screw motion: Floquet exponents of the held plant.

Steady screw motion is not an equilibrium of MuJoCo's state: ``phi``, ``z`` and the wheel spins
advance, and the rotor's three legs turn past the stator's three. It is a periodic orbit: after
the rotor turns by ``2 pi / 3`` the configuration repeats with rotor leg k where leg k+1 was. So
the linearisation is the monodromy of that third of a turn (Floquet): with ``N`` physics steps
per third of a turn (the speed is set to ``2 pi / (3 N dt)``, within 0.1 % of the one asked for
above 0.5 rad/s on the default timestep),

    M = P  d x_N / d x_0 ,     rates  s = log(mu) / T ,   T = N dt

where ``x`` is the tangent state ``(dq, dv)`` (2 nv; positions by ``mj_integratePos``, so the
stator quaternion has three rotation coordinates), ``P`` relabels the rotor legs (slide,
steering and wheel spin of leg k go to leg k+1) and ``d x_N / d x_0`` is centred finite
differences of ``N`` steps of the plant (the native wall update runs inside ``mj_step``; each
perturbed run starts with the planes placed on the perturbed state's wheels). The eigenvalues of
one physics step alone (``mjd_transitionFD``) are not the growth rates of a periodic orbit, and
``mjd_transitionFD`` restores the planes of the unperturbed state before its perturbed step
(they are mocap bodies, moved only by the callback after collision), so it sees a wall that does
not follow the state; :func:`one_step_jacobians` shows the difference.

Neutral directions (by symmetry or because nothing acts on them): ``phi``, ``z``, the six wheel
spin angles and the free differential input gear (angle and rate); they are removed as
coordinates before the eigenvalues are taken (see :func:`floquet`). :func:`classify` names the
remaining modes by the coordinates that carry them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from pipesim.params import RobotParams
from pipesim.stability.held import HeldScrew, OperatingPoint

__all__ = ["FloquetResult", "floquet", "classify", "steps_per_third", "one_step_jacobians"]


def steps_per_third(omega: float, dt: float) -> int:
    """Physics steps in a third of a rotor turn at ``omega`` [rad/s] (at least 1)."""
    return max(1, int(round(2.0 * math.pi / (3.0 * omega * dt))))


@dataclass
class FloquetResult:
    """Floquet exponents of the held plant at an operating point.

    ``rates`` (n,) complex continuous-time exponents [1/s] of the ``n`` kept tangent
    coordinates (real part: growth rate; the imaginary part is defined modulo
    ``2 pi / period``); ``vectors`` (n, n) eigenvectors (columns) over ``labels``; ``kinds`` a label per exponent from
    :func:`classify`; ``omega`` the speed actually used [rad/s]; ``period`` ``T`` [s];
    ``steps`` ``N``; ``labels`` the names of the kept tangent coordinates; ``seconds`` wall
    time; ``monodromy`` the full ``P dx_N/dx_0`` (2 nv, 2 nv) in SI tangent coordinates;
    ``residual`` the largest ``|P x_N - x_0|`` over the kept coordinates but the stator's roll
    (scaled units: how periodic the linearised motion is); ``roll_drift`` the roll's creep
    [rad/s]; ``offset`` the stator's offset and tilt on the orbit
    (:meth:`~pipesim.stability.held.HeldScrew.transverse`).
    Eigenvectors are in scaled coordinates (1 mm, 10 mrad, 1 cm/s, 0.1 rad/s; wheel spin
    rates 1 rad/s).
    """

    point: OperatingPoint
    omega: float
    period: float
    steps: int
    rates: np.ndarray
    vectors: np.ndarray
    kinds: list
    labels: list
    seconds: float
    monodromy: np.ndarray | None = None
    residual: float = float("nan")
    offset: np.ndarray | None = None
    roll_drift: float = float("nan")

    def physical(self) -> np.ndarray:
        """Indices of the exponents that are not neutral, fastest growth first."""
        idx = [i for i, k in enumerate(self.kinds) if k != "neutral"]
        return np.array(sorted(idx, key=lambda i: -self.rates[i].real), dtype=int)

    def largest_growth(self) -> float:
        """Largest real part among the non-neutral exponents [1/s]."""
        return float(self.rates[self.physical()].real.max())

    def transverse(self) -> np.ndarray:
        """Indices of the exponents whose eigenvector is mostly stator offset/tilt, fastest first."""
        return np.array([i for i in self.physical() if self.kinds[i] == "offset/tilt"], dtype=int)


def _tangent_labels(m: mujoco.MjModel) -> list[str]:
    names = []
    for j in range(m.njnt):
        n = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            names += [f"{n}:x", f"{n}:y", f"{n}:z", f"{n}:rx", f"{n}:ry", f"{n}:rz"]
        else:
            names.append(n)
    return [f"q:{n}" for n in names] + [f"v:{n}" for n in names]


def _leg_permutation(m: mujoco.MjModel, ny: int = 0) -> np.ndarray:
    """Index array ``perm`` (2 nv + ny,) with ``(P x)[perm[i]] = x[i]``: rotor leg k's dofs -> leg
    k+1's; with a tyre's ``ny`` tread states (three per wheel, rotor wheels first) wheel k's too."""
    nv = m.nv
    perm = np.arange(2 * nv + ny)
    for kind in ("rotor_leg_{}_slide", "rotor_leg_{}_steer", "rotor_wheel_{}_spin"):
        dofs = [int(m.joint(kind.format(k)).dofadr[0]) for k in range(3)]
        for k in range(3):
            for off in (0, nv):
                perm[dofs[k] + off] = dofs[(k + 1) % 3] + off
    if ny:
        per = ny // 6
        for k in range(3):
            for j in range(per):
                perm[2 * nv + per * k + j] = 2 * nv + per * ((k + 1) % 3) + j
    return perm


def classify(labels: list[str], vec: np.ndarray, rate: complex) -> str:
    """Label an eigenvector by the group of coordinates that carries most of it.

    ``vec`` is in scaled coordinates (see :func:`floquet`). Groups: ``offset/tilt`` (stator x,
    y, rotations about x, y), ``leg`` (the six leg slides), ``steer`` (steering joints),
    ``speed`` (rotor and axial rates), ``spin`` (wheel spin rates), ``roll`` (stator rotation
    about the axis), ``tread`` (a tyre's tread deflections), chosen by the largest share of ``|vec|^2`` without the spin rates, except
    that a mode with more than a tenth of it in offset/tilt is ``offset/tilt``; ``neutral`` if
    the rate's magnitude is below 1e-6 1/s.
    """
    w = np.abs(vec) ** 2
    groups: dict[str, float] = {}
    for lab, wi in zip(labels, w):
        n = lab[2:]
        if n in ("rotor_hinge", "stator_free:z"):
            g = "speed"
        elif n.endswith("_spin"):
            g = "spin"
        elif n in ("stator_free:x", "stator_free:y", "stator_free:rx", "stator_free:ry"):
            g = "offset/tilt"
        elif n == "stator_free:rz":
            g = "roll"
        elif n.endswith("_slide"):
            g = "leg"
        elif n.endswith("_steer"):
            g = "steer"
        elif lab.startswith("y:"):
            g = "tread"
        else:
            g = "other"
        groups[g] = groups.get(g, 0.0) + wi
    if abs(rate) < 1e-6:
        return "neutral"
    total = sum(groups.values())
    # the wheel spin rates are slaved to every other coordinate by the rolling contacts (large
    # entries in any mode): a mode is "spin" only if they carry most of it
    if groups.get("spin", 0.0) > 0.9 * total:
        return "spin"
    # a tyre's tread deflections follow every slip (in their 1 um units, large): likewise
    if groups.get("tread", 0.0) > 0.9 * total:
        return "tread"
    groups.pop("spin", None)
    groups.pop("tread", None)
    rest = sum(groups.values())
    # the leg slides follow any offset or tilt (the wheels stay on the wall), and carry most of
    # a whirl in these units: a mode with a tenth of its weight in offset/tilt is named by it
    if groups.get("offset/tilt", 0.0) > 0.1 * rest:
        return "offset/tilt"
    return max(groups, key=groups.get)


def _scales(labels: list[str], period: float) -> np.ndarray:
    """Coordinate scales making positions [1 mm], angles [10 mrad], rates [the same per 0.1 s]
    comparable; wheel spin rates [1 rad/s]: 1 cm/s at a 1 cm rim, as a rate of 1 cm/s elsewhere."""
    s = []
    for lab in labels:
        n = lab[2:]
        if n.endswith("_spin"):
            s.append(1e-2 if lab.startswith("q:") else 1.0)
            continue
        if lab.startswith("y:"):   # tread deflections: a tyre's at about 10 N (1e-4 m; spin 1e-2 rad)
            s.append(1e-2 if lab.endswith(":spin") else 1e-4)
            continue
        ang = not (n.endswith(":x") or n.endswith(":y") or n.endswith(":z") or n.endswith("_slide"))
        base = 1e-2 if ang else 1e-3
        s.append(base if lab.startswith("q:") else base / 0.1)
    return np.array(s)


def _fd_step(label: str, scale: float, eps: float) -> float:
    # wheel spin rates: the rolling contacts remove a spin-rate perturbation within a few steps;
    # a 10x larger step keeps it above the solver's noise (1e-3 rad/s left spurious exponents of
    # +4.5 to +91 1/s made of stator-wheel spin rates; 1e-2 removes them)
    return eps * scale * (10.0 if label.startswith("v:") and label.endswith("_spin") else 1.0)


def _permuted(m: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``qpos``, ``qvel`` with rotor leg k's joints (slide, steer, wheel spin) moved to leg k+1."""
    q, v = qpos.copy(), qvel.copy()
    for kind in ("rotor_leg_{}_slide", "rotor_leg_{}_steer", "rotor_wheel_{}_spin"):
        qa = [int(m.joint(kind.format(k)).qposadr[0]) for k in range(3)]
        va = [int(m.joint(kind.format(k)).dofadr[0]) for k in range(3)]
        for k in range(3):
            q[qa[(k + 1) % 3]] = qpos[qa[k]]
            v[va[(k + 1) % 3]] = qvel[va[k]]
    return q, v


def floquet(params: RobotParams, point: OperatingPoint, *, eps: float = 1e-3, settle: float | None = None,
            tolerance: float = 1e-10, shoot: int | None = None, **held_options) -> FloquetResult:
    """Floquet exponents of steady screw motion of the MuJoCo plant (module docstring).

    ``eps`` is the finite-difference step in every tangent coordinate, in units of the
    coordinate scales of :func:`classify` (1e-3 of 1 mm, 10 mrad, ...: 1 um of offset). Smaller
    steps meet the solver's noise: the contact forces are resolved to about 1e-9 of the 15 N
    preload, and the stator wheels' spin inertia (1e-9 kg m^2) turns that into spin-rate noise;
    the position columns of the monodromy agree to 4e-7-9e-7 (relative) between eps = 1e-3 and
    1e-2, and to 4-16 % between 1e-4 and 1e-3 (Table 3, 10 rad/s, alpha 0.3). ``tolerance`` is
    MuJoCo's solver tolerance during the differences.

    The cyclic coordinates (``phi``, ``z``, the six wheel spin angles) and the free input gear
    (angle and rate) are removed before the eigenvalues are taken: nothing depends on them (the
    wall is a true cylinder for the dynamics, the wheels are spheres), so their columns of the
    monodromy are zero up to noise, and they would only add eigenvalues 1.

    ``shoot``: Newton iterations on the orbit, ``(M - I) dx = -(P x_N - x_0)`` over the kept
    coordinates, each with a fresh monodromy. Needed where gravity acts across the pipe: the
    steady motion is then off the axis and unstable, so settling cannot reach it. Default: 0
    without transverse gravity (the orbit is on the axis by symmetry), at most 4 with it (stops
    below a residual of 1e-4 scaled units; two steps reach 3.5e-5 on Table 3 at 10 rad/s, where
    the zero-gravity orbit has 1.9e-5); the residual reached is ``FloquetResult.residual`` (the
    result is refused above 1e-3).
    """
    import time

    from pipesim.checks import check_instance

    check_instance(point, "floquet(point=...)", OperatingPoint, "an OperatingPoint(omega, alpha, ...)")
    t_start = time.perf_counter()
    dt = float(held_options.get("plant_options", {}).get("timestep", 5e-4) or 5e-4)
    n = steps_per_third(point.omega, dt)
    omega = 2.0 * math.pi / (3.0 * n * dt)
    pt = OperatingPoint(omega, point.alpha, point.pipe, point.gravity)
    held = HeldScrew(params, pt, **held_options)
    m, d = held.model, held.data
    m.opt.tolerance = tolerance
    across = bool(pt.gravity) and abs(float(m.opt.gravity[0])) > 1e-9
    if shoot is None:
        shoot = 4 if across else 0
    held.start(settle, max_offset=math.inf if shoot else 1e-6)
    q0, v0, w0, t0 = held.get_state()
    nv = m.nv
    # a tyre's tread deflections are state beside qpos, qvel (held.tread: their userdata slots,
    # rotor wheels first); the rest of its block and the last contact forces are restored as saved
    tread0 = held.tread_snapshot()
    ny = len(held.tread_slots())
    labels = _tangent_labels(m) + held.tread_labels()
    scale = _scales(labels, n * dt)
    perm = _leg_permutation(m, ny)
    keep = np.array([i for i, lab in enumerate(labels) if not _is_cyclic(lab)])
    # the stator's roll creeps where gravity acts along the pipe (the stator wheels hold the
    # screw's reaction torque through soft friction: 0.44 mrad/s on Table 3 at 0.5 rad incline):
    # the orbit is periodic up to that slow drift, which the residual leaves out
    roll = labels.index("q:stator_free:rz")
    judged = np.array([i for i in keep if i != roll])

    y0 = held.tread() if ny else np.zeros(0)

    def period(q, v, y=None):
        held.set_state(q, v, w0, t0)
        if ny:
            held.restore_tread(tread0, y0 if y is None else y)
        held.advance(n)
        return d.qpos.copy(), d.qvel.copy(), (held.tread() if ny else np.zeros(0))

    nx = 2 * nv + ny

    def monodromy(q0, v0):
        qref, vref, yref = period(q0, v0)

        def run(dx):
            q = q0.copy()
            mujoco.mj_integratePos(m, q, dx[:nv], 1.0)
            qn, vn, yn = period(q, v0 + dx[nv:2 * nv], y0 + dx[2 * nv:])
            out = np.empty(nx)
            mujoco.mj_differentiatePos(m, out[:nv], 1.0, qref, qn)
            out[nv:2 * nv] = vn - vref
            out[2 * nv:] = yn - yref
            return out

        jac = np.empty((nx, nx))
        for i in range(nx):
            dx = np.zeros(nx)
            h = _fd_step(labels[i], scale[i], eps)
            dx[i] = h
            plus = run(dx)
            dx[i] = -h
            jac[:, i] = (plus - run(dx)) / (2.0 * h)
        mono = np.empty_like(jac)
        mono[perm, :] = jac
        return mono, qref, vref

    def residual(q0, v0, qn, vn):
        qp, vp = _permuted(m, qn, vn)
        r = np.zeros(nx)      # the tread's rows: none (its steady deflection is not shot at)
        mujoco.mj_differentiatePos(m, r[:nv], 1.0, q0, qp)
        r[nv:2 * nv] = vp - v0
        return r

    mono, qn, vn = monodromy(q0, v0)
    res = float(np.abs(residual(q0, v0, qn, vn)[judged] / scale[judged]).max())
    for _ in range(shoot):
        if res < 1e-4:      # periodic to 1e-7 m: the zero-gravity orbit's own level (2e-5)
            break
        sk = scale[keep]
        r = residual(q0, v0, qn, vn)[keep] / sk
        Mk = (mono[np.ix_(keep, keep)] * sk[None, :]) / sk[:, None]
        # (M - I) is singular along neutral directions (the stator's roll): least squares,
        # singular values below 1e-3 dropped (a mode that changes by < 0.1 % a period)
        step = np.linalg.lstsq(Mk - np.eye(len(keep)), -r, rcond=1e-3)[0]
        dx = np.zeros(nx)
        dx[keep] = step * sk
        q0 = q0.copy()
        mujoco.mj_integratePos(m, q0, dx[:nv], 1.0)
        v0 = v0 + dx[nv:2 * nv]
        mono, qn, vn = monodromy(q0, v0)
        res = float(np.abs(residual(q0, v0, qn, vn)[judged] / scale[judged]).max())
    roll_drift = float(residual(q0, v0, qn, vn)[roll]) / (n * dt)
    if shoot and not res < 1e-3:
        rr = np.abs(residual(q0, v0, qn, vn)[judged] / scale[judged])
        worst = ", ".join(f"{labels[judged[i]]} {rr[i]:.3g}" for i in np.argsort(-rr)[:3])
        raise ValueError(f"steady screw motion not found at {omega:.4g} rad/s, alpha {pt.alpha:g}: "
                         f"shooting residual {res:.3g} (scaled units; largest: {worst}) after {shoot} Newton steps")
    # in scaled coordinates (1 mm, 10 mrad, ...): eigenvectors comparable across coordinates
    red = (mono[np.ix_(keep, keep)] * scale[keep][None, :]) / scale[keep][:, None]
    mu, vec = np.linalg.eig(red)
    T = n * dt
    # the tread relaxes within a few steps: its multipliers are ~0 (rates below -1e4 1/s or -inf)
    mu = np.where(np.abs(mu) > 1e-300, mu, 1e-300)
    rates = np.log(mu.astype(complex)) / T
    kept = [labels[i] for i in keep]
    kinds = [classify(kept, vec[:, i], rates[i]) for i in range(len(keep))]
    held.set_state(q0, v0, w0, t0)
    if ny:
        held.restore_tread(tread0, y0)
    return FloquetResult(point=pt, omega=omega, period=T, steps=n, rates=rates, vectors=vec, kinds=kinds,
                         labels=kept, seconds=time.perf_counter() - t_start, monodromy=mono,
                         residual=res, offset=held.transverse(), roll_drift=roll_drift)


def _is_cyclic(label: str) -> bool:
    n = label[2:]
    if label.startswith("q:") and (n.endswith("_spin") or n in ("rotor_hinge", "stator_free:z")):
        return True
    return n == "steer_input_hinge"


def one_step_jacobians(params: RobotParams, point: OperatingPoint, *, eps: float = 1e-6,
                       settle: float | None = None, **held_options) -> dict:
    """One physics step linearised two ways at the steady state: MuJoCo's ``mjd_transitionFD``
    (centred) and centred differences of our own with the planes placed on each perturbed state.

    Returns ``{"transitionFD": A (2nv, 2nv), "walls_follow": A, "labels": ...}``: a diagnostic
    of how much the planes' following the state matters in one step.
    """
    held = HeldScrew(params, point, **held_options)
    m, d = held.model, held.data
    m.opt.tolerance = 1e-12
    held.start(settle)
    q0, v0, w0, t0 = held.get_state()
    nv = m.nv
    held.set_state(q0, v0, w0, t0)
    A = np.zeros((2 * nv, 2 * nv))
    mujoco.mjd_transitionFD(m, d, eps, True, A, None, None, None)
    held.set_state(q0, v0, w0, t0)
    held.advance(1)
    qref, vref = d.qpos.copy(), d.qvel.copy()
    B = np.empty_like(A)
    for i in range(2 * nv):
        cols = []
        for sgn in (1.0, -1.0):
            dx = np.zeros(2 * nv)
            dx[i] = sgn * eps
            q = q0.copy()
            mujoco.mj_integratePos(m, q, dx[:nv], 1.0)
            held.set_state(q, v0 + dx[nv:], w0, t0)
            held.advance(1)
            out = np.empty(2 * nv)
            mujoco.mj_differentiatePos(m, out[:nv], 1.0, qref, d.qpos)
            out[nv:] = d.qvel - vref
            cols.append(out)
        B[:, i] = (cols[0] - cols[1]) / (2.0 * eps)
    return {"transitionFD": A, "walls_follow": B, "labels": _tangent_labels(m)}
