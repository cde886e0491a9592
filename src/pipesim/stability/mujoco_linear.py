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
spin angles and the free differential input gear (angle and rate); they are removed by their
eigenvectors (:func:`classify`).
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

    ``rates`` (2 nv,) complex continuous-time exponents [1/s] (real part: growth rate; the
    imaginary part is defined modulo ``2 pi / period``); ``vectors`` (2 nv, 2 nv) eigenvectors
    (columns) in tangent coordinates ``(dq, dv)``; ``kinds`` a label per exponent from
    :func:`classify`; ``omega`` the speed actually used [rad/s]; ``period`` ``T`` [s];
    ``steps`` ``N``; ``labels`` the names of the kept tangent coordinates; ``seconds`` wall
    time; ``monodromy`` the full ``P dx_N/dx_0`` (2 nv, 2 nv) in SI tangent coordinates.
    Eigenvectors are in scaled coordinates (1 mm, 10 mrad, 1 cm/s, 0.1 rad/s).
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


def _leg_permutation(m: mujoco.MjModel) -> np.ndarray:
    """Index array ``perm`` (2 nv,) with ``(P x)[perm[i]] = x[i]``: rotor leg k's dofs -> leg k+1's."""
    nv = m.nv
    perm = np.arange(2 * nv)
    for kind in ("rotor_leg_{}_slide", "rotor_leg_{}_steer", "rotor_wheel_{}_spin"):
        dofs = [int(m.joint(kind.format(k)).dofadr[0]) for k in range(3)]
        for k in range(3):
            for off in (0, nv):
                perm[dofs[k] + off] = dofs[(k + 1) % 3] + off
    return perm


def classify(labels: list[str], vec: np.ndarray, rate: complex) -> str:
    """Label an eigenvector by the group of coordinates that carries most of it.

    ``vec`` is in scaled coordinates (see :func:`floquet`). Groups: ``offset/tilt`` (stator x,
    y, rotations about x, y), ``leg`` (the six leg slides), ``steer`` (steering joints),
    ``speed`` (rotor and axial rates), ``spin`` (wheel spin rates), ``roll`` (stator rotation
    about the axis), chosen by the largest share of ``|vec|^2`` without the spin rates; ``neutral`` if the rate's magnitude is below 1e-6 1/s.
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
    groups.pop("spin", None)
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
        ang = not (n.endswith(":x") or n.endswith(":y") or n.endswith(":z") or n.endswith("_slide"))
        base = 1e-2 if ang else 1e-3
        s.append(base if lab.startswith("q:") else base / 0.1)
    return np.array(s)


def floquet(params: RobotParams, point: OperatingPoint, *, eps: float = 1e-3, settle: float | None = None,
            tolerance: float = 1e-10, **held_options) -> FloquetResult:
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
    """
    import time

    t_start = time.perf_counter()
    dt = float(held_options.get("plant_options", {}).get("timestep", 5e-4) or 5e-4)
    n = steps_per_third(point.omega, dt)
    omega = 2.0 * math.pi / (3.0 * n * dt)
    pt = OperatingPoint(omega, point.alpha, point.pipe, point.gravity)
    held = HeldScrew(params, pt, **held_options)
    m, d = held.model, held.data
    m.opt.tolerance = tolerance
    held.start(settle)
    q0, v0, w0, t0 = held.get_state()
    nv = m.nv
    labels = _tangent_labels(m)
    scale = _scales(labels, n * dt)

    def run(dx: np.ndarray) -> np.ndarray:
        q = q0.copy()
        mujoco.mj_integratePos(m, q, dx[:nv], 1.0)
        held.set_state(q, v0 + dx[nv:], w0, t0)
        held.advance(n)
        out = np.empty(2 * nv)
        mujoco.mj_differentiatePos(m, out[:nv], 1.0, qref, d.qpos)
        out[nv:] = d.qvel - vref
        return out

    qref, vref = q0, v0
    held.set_state(q0, v0, w0, t0)
    held.advance(n)
    qref, vref = d.qpos.copy(), d.qvel.copy()
    jac = np.empty((2 * nv, 2 * nv))
    for i in range(2 * nv):
        dx = np.zeros(2 * nv)
        # wheel spin rates: the rolling contacts remove a spin-rate perturbation within a few
        # steps; a 10x larger step keeps it above the solver's noise (1e-3 rad/s left spurious
        # exponents of +4.5 to +91 1/s made of stator-wheel spin rates; 1e-2 removes them)
        h = eps * scale[i] * (10.0 if labels[i].startswith("v:") and labels[i].endswith("_spin") else 1.0)
        dx[i] = h
        plus = run(dx)
        dx[i] = -h
        minus = run(dx)
        jac[:, i] = (plus - minus) / (2.0 * h)
    perm = _leg_permutation(m)
    mono = np.empty_like(jac)
    mono[perm, :] = jac
    keep = np.array([i for i, lab in enumerate(labels) if not _is_cyclic(lab)])
    # in scaled coordinates (1 mm, 10 mrad, ...): eigenvectors comparable across coordinates
    red = (mono[np.ix_(keep, keep)] * scale[keep][None, :]) / scale[keep][:, None]
    mu, vec = np.linalg.eig(red)
    T = n * dt
    rates = np.log(mu.astype(complex)) / T
    kept = [labels[i] for i in keep]
    kinds = [classify(kept, vec[:, i], rates[i]) for i in range(len(keep))]
    return FloquetResult(point=pt, omega=omega, period=T, steps=n, rates=rates, vectors=vec, kinds=kinds,
                         labels=kept, seconds=time.perf_counter() - t_start, monodromy=mono)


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
