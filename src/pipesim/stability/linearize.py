"""Linearisation of the plant about steady screw motion, full and reduced to the four states.

The counterpart of Adams ``LINEAR``: ``A``, ``B`` of ``x' = A x + B u`` (continuous time) about
an operating point, for the MuJoCo plant (``plant="mujoco"``: its full tangent state and the
reduction to ``x = (phi, phi', alpha, alpha')``) or for the analytic corrected model
(``plant="model"``: the 4-state linearisation the LQR is designed on,
:func:`pipesim.controllers.lqr.linearize`).

Operating point: rotor speed ``speed`` [rad/s] and steering angle ``alpha`` [rad] held, in the
given pipe with gravity as the runs have it (on by default), ``x_op = (phi, speed, alpha, 0)``
and ``u_op = (T_m, T_s)`` the corrected model's input for zero accelerations there (the LQR's
own operating input), so that both plants are linearised at the same ``(x_op, u_op)``.

MuJoCo (:func:`linearize` with ``plant="mujoco"``):

* **State.** Steady screw motion is reached with the speed and ``alpha`` held in the engine
  (:class:`~pipesim.stability.held.HeldScrew`, gravity as asked); its state is copied into a
  plain plant (torque actuators ``T_m``, ``T_s``; the differential's equalities
  ``steer_k = input``), with the input gear put at ``alpha`` and at rest.
* **One step, the walls following.** The one-step transition ``x_{k+1} = F(x_k, u_k)`` of the
  tangent state ``x = (dq, dv)`` (2 nv; positions by ``mj_integratePos``, so the stator's
  quaternion has three rotation coordinates) is differentiated by centred differences, each
  perturbed state with its own wall planes (mocap bodies placed on its wheels, as the plant's
  update does: MuJoCo's ``mjd_transitionFD`` restores the unperturbed planes and shears the
  contacts, see :func:`pipesim.stability.mujoco_linear.one_step_jacobians`) and its own Eq. 13
  axle friction (the plant sets it from ``alpha`` every control interval). Steps: 1e-4 of the
  coordinate scales of :mod:`pipesim.stability.mujoco_linear` (0.1 um, 1 urad, ...; spin rates
  1e-3 rad/s), solver tolerance 1e-12.
* **Discrete to continuous.** MuJoCo's integrator (``implicitfast``) updates the velocity as
  ``v' = v + dt a(q, v, u)`` with ``a`` its (implicit-damping) acceleration, then the position
  with ``v'``. So the velocity rows of ``(Ad - I) / dt`` are ``da/dx`` and ``da/du`` exactly
  (no truncation in ``dt``), while the position rows of ``(Ad - I) / dt`` would carry
  ``dt da/dx`` from the symplectic position update: they are replaced by the kinematics
  ``dq' = dv`` (exact for the hinges and slides; for the stator's rotation about a state whose
  angular velocity is zero up to the roll creep). A matrix logarithm of ``Ad`` is not used: the
  contact and equality constraints have time constants of 2 ``dt``, whose eigenvalues of ``Ad``
  lie near zero or on the negative axis, where ``log`` is ill-conditioned or not real; the slow
  eigenvalues of ``A`` and ``log(eig Ad) / dt`` are reported side by side
  (:attr:`Linearization.discrete_rates`).
* **Reduction.** The readout ``C`` (4 x 2 nv: the plant's state, ``rotor_hinge`` and
  ``steer_input_hinge`` angle and rate) and the lift ``L`` (2 nv x 4: a 4-state perturbation
  made a consistent full one, the derivative of the plant's own ``reset`` map: ``phi`` on the
  rotor hinge; ``alpha`` on the three steering joints and the input gear; the velocities from
  rolling without slip, Eqs. 1-2 (``z_dot = R tan(alpha) phi_dot``, wheel spins),
  :func:`~pipesim.multibody.mjcf.rolling_qvel`; the wheels stay on the wall, the planes follow,
  the legs keep their steady compression); ``C L = I``. The reduction is a Petrov-Galerkin
  projection onto the slow invariant subspace of ``A``:

      V = P_s L,    A_r = C A V (C V)^-1,    B_r = C P_s B

  with ``P_s`` the spectral projector onto the eigenvalues below the cut (:func:`slow_projector`;
  the cut sits in the largest gap of the spectrum above the 4-state dynamics, e.g. between
  22 and 757 1/s on Table 3 at 1 rad/s, ``alpha`` 0.2: the leg modes, then the contact and
  equality modes at 1-2 ms). That is a modal truncation of the fast modes: they have decayed,
  and the 4-state perturbation is the one the slow dynamics carry. The instantaneous reduction
  ``C A L``, ``C B`` (``A_instant``, ``B_instant``) is kept for comparison: it misses the
  Coriolis coupling ``d phi'' / d alpha'`` of the rolling constraint (-0.004 against the
  corrected model's -3.29 1/s there), because MuJoCo enforces rolling as a velocity-level
  friction constraint without its ``J' v`` term: a steering rate becomes a slip within one
  step, which the soft friction removes in about a millisecond, a fast mode whose slow
  consequence the projection keeps. What ``A_r`` leaves out are the modes of ``A`` it does not
  carry (:meth:`Linearization.left_out`): the transverse whirl (stator offset and tilt, growing
  at about ``0.46 phi'`` at ``alpha`` 0.3, ``docs/stability.md``), the neutral coordinates
  (``z``, wheel spin angles, the stator's roll) and, below the cut, nothing else; above it the
  leg, contact and equality modes.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from pipesim.errors import ConfigError
from pipesim.params import RobotParams
from pipesim.stability.held import HeldScrew, OperatingPoint
from pipesim.stability.mujoco_linear import _is_cyclic, _scales, _tangent_labels, classify

__all__ = ["Linearization", "linearize", "compare", "model_at", "design_lqr_pair", "LQRComparison", "slow_projector",
           "step_response",
           "STATE_LABELS", "INPUT_LABELS", "PLANTS", "load"]

STATE_LABELS = ("phi", "phi_dot", "alpha", "alpha_dot")
INPUT_LABELS = ("T_m", "T_s")
PLANTS = ("mujoco", "model")


@dataclass
class Linearization:
    """``x' = A x + B u`` about an operating point (module docstring).

    ``A_r`` (4, 4), ``B_r`` (4, 2): the reduced system over :data:`STATE_LABELS` and
    :data:`INPUT_LABELS` (deviations from ``x_op``, ``u_op``; SI). MuJoCo only: ``A`` (2 nv,
    2 nv), ``B`` (2 nv, 2) the full tangent-space system over ``labels``; ``Ad``, ``Bd`` the
    one-step transition (``dt`` [s]); ``L`` (2 nv, 4) the lift and ``C`` (4, 2 nv) the readout;
    ``residual`` the plant's own ``(phi'', alpha'')`` at ``(x_op, u_op)`` [rad/s^2] (how far
    ``u_op``, the corrected model's input, is from MuJoCo's steady one); ``offset`` the stator's
    offset and tilt at the operating state; ``A_instant``, ``B_instant`` the instantaneous
    reduction ``C A L``, ``C B``; ``cut`` [1/s] the spectral cut of the slow subspace and ``gap``
    the ratio of the eigenvalue magnitudes on either side of it. ``seconds``: wall time;
    ``timing`` its parts [s] (``build_and_settle``: the two plants and the held settle;
    ``differences``: the one-step differences; ``reduction``) and the physics steps of each;
    ``state`` the operating state ``(qpos, qvel, qacc_warmstart)`` of the plain plant.
    """

    plant: str
    params_name: str
    speed: float
    alpha: float
    pipe: str | float
    gravity: bool
    x_op: np.ndarray
    u_op: np.ndarray
    A_r: np.ndarray
    B_r: np.ndarray
    seconds: float
    A: np.ndarray | None = None
    B: np.ndarray | None = None
    Ad: np.ndarray | None = None
    Bd: np.ndarray | None = None
    L: np.ndarray | None = None
    C: np.ndarray | None = None
    labels: list = field(default_factory=list)
    dt: float = float("nan")
    residual: np.ndarray | None = None
    offset: np.ndarray | None = None
    A_instant: np.ndarray | None = None
    B_instant: np.ndarray | None = None
    cut: float = float("nan")
    gap: float = float("nan")
    timing: dict = field(default_factory=dict)
    state: tuple | None = None
    plant_options: dict = field(default_factory=dict)

    # ------------------------------------------------------------------------------------------
    def reduced_eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A_r`` [1/s], largest real part first."""
        ev = np.linalg.eigvals(self.A_r)
        return ev[np.argsort(-ev.real, kind="stable")]

    def modes(self) -> list[tuple[complex, str]]:
        """Eigenvalues of the full ``A`` with the group of coordinates carrying each
        (:func:`~pipesim.stability.mujoco_linear.classify`, scaled coordinates), largest real part
        first. MuJoCo only."""
        if self.A is None:
            return []
        sc = _scales(self.labels, 1.0)
        mu, vec = np.linalg.eig(self.A)
        order = np.argsort(-mu.real, kind="stable")
        return [(complex(mu[i]), self._kind(vec[:, i], mu[i], sc)) for i in order]

    def _kind(self, v, lam, sc) -> str:
        """``4-state`` if the mode is mostly a consistent rolling motion (``|v - L C v| < |v| / 2``
        in the scaled coordinates of :func:`~pipesim.stability.mujoco_linear.classify`), else the
        group that carries the rest (``offset/tilt`` is the whirl)."""
        if abs(lam) < 1e-6:
            return "neutral"
        # the cyclic coordinates (phi, z, wheel spin angles, the input gear) integrate the rates:
        # left out of the comparison (the rates carry the mode)
        keep = np.array([not _is_cyclic(lab) for lab in self.labels])
        rest = v - self.L @ (self.C @ v)
        if np.linalg.norm((rest / sc)[keep]) < 0.5 * np.linalg.norm((v / sc)[keep]):
            return "4-state"
        k = classify(self.labels, np.where(keep, rest / sc, 0.0), complex(lam))
        return "steer" if k == "other" else k

    def discrete_rates(self) -> np.ndarray:
        """``log(eig(Ad)) / dt`` [1/s] (complex), largest real part first: the one-step map's own
        exponents, to set beside :meth:`modes` (they agree for the slow modes)."""
        if self.Ad is None:
            return np.array([])
        mu = np.linalg.eigvals(self.Ad).astype(complex)
        r = np.log(mu) / self.dt
        return r[np.argsort(-r.real, kind="stable")]

    def left_out(self) -> list[tuple[complex, str]]:
        """The full ``A``'s modes that ``A_r`` does not carry: every mode of :meth:`modes` whose
        eigenvalue is not within 5 % (or 1e-3 1/s) of one of ``A_r``'s. MuJoCo only."""
        red = list(self.reduced_eigenvalues())
        out = []
        for lam, kind in self.modes():
            j = int(np.argmin([abs(lam - r) for r in red])) if red else -1
            if j >= 0 and abs(lam - red[j]) <= max(0.05 * abs(red[j]), 1e-3):
                red.pop(j)
                continue
            out.append((lam, kind))
        return out

    def describe(self) -> dict:
        """Operating point, labels and sizes (JSON-ready)."""
        d = {"plant": self.plant, "params": self.params_name, "speed": self.speed, "alpha": self.alpha,
             "pipe": self.pipe, "gravity": self.gravity, "x_op": self.x_op.tolist(), "u_op": self.u_op.tolist(),
             "state_labels": list(STATE_LABELS), "input_labels": list(INPUT_LABELS),
             "time_domain": "continuous", "units": "SI (rad, rad/s, m, m/s, N m)",
             "seconds": self.seconds, "reduced_eigenvalues": _cplx(self.reduced_eigenvalues())}
        if self.A is not None:
            d.update({"full_labels": list(self.labels), "full_size": int(self.A.shape[0]), "timestep": self.dt,
                      "residual_accelerations": self.residual.tolist(),
                      "stator_offset_tilt": self.offset.tolist(),
                      "reduction": "A_r = C A V (C V)^-1, B_r = C P_s B, V = P_s L (P_s: projector onto the "
                                   "slow invariant subspace of A; lift L: consistent rolling perturbation; "
                                   "readout C: rotor_hinge and steer_input_hinge)",
                      "slow_cut": self.cut, "slow_gap": self.gap,
                      "continuous_from_discrete": "velocity rows (Ad - I)/dt (implicitfast velocity update), "
                                                  "position rows dq' = dv"})
        return d

    def save(self, folder: str | Path) -> list[Path]:
        """Write ``linearize.npz`` (every matrix), ``A_r.csv``, ``B_r.csv`` (and ``A.csv``, ``B.csv``
        for MuJoCo) and ``linearize.json`` (labels, operating point) into ``folder``."""
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        arrays = {"A_r": self.A_r, "B_r": self.B_r, "x_op": self.x_op, "u_op": self.u_op}
        for k in ("A", "B", "Ad", "Bd", "L", "C", "A_instant", "B_instant"):
            if getattr(self, k) is not None:
                arrays[k] = getattr(self, k)
        paths = [out / "linearize.npz"]
        np.savez(paths[0], **arrays)
        for k, rows, cols in (("A_r", STATE_LABELS, STATE_LABELS), ("B_r", STATE_LABELS, INPUT_LABELS),
                              ("A", self.labels, self.labels), ("B", self.labels, INPUT_LABELS)):
            mat = arrays.get(k)
            if mat is None:
                continue
            p = out / f"{k}.csv"
            with open(p, "w") as fh:
                fh.write("row," + ",".join(cols) + "\n")
                for name, row in zip(rows, mat):
                    fh.write(name + "," + ",".join(repr(float(v)) for v in row) + "\n")
            paths.append(p)
        p = out / "linearize.json"
        p.write_text(json.dumps(self.describe(), indent=2) + "\n")
        paths.append(p)
        return paths


def load(path: str | Path) -> dict:
    """The arrays of a ``linearize.npz`` written by :meth:`Linearization.save` (a dict)."""
    with np.load(Path(path)) as z:
        return {k: z[k] for k in z.files}


def _cplx(v) -> list:
    return [[float(np.real(x)), float(np.imag(x))] for x in v]


# ----------------------------------------------------------------------------------------------
def _analytic(params, pipe, gravity):
    from pipesim.dynamics.corrected import CorrectedModel

    return CorrectedModel(params, pipe=pipe, gravity=gravity)


def linearize(params: RobotParams, speed: float, alpha: float, *, plant: str = "mujoco",
              pipe: str | float = "vertical", gravity: bool = True, eps: float = 1e-4,
              settle: float | None = None, tolerance: float = 1e-12,
              plant_options: dict | None = None) -> Linearization:
    """``A``, ``B`` of ``plant`` about steady screw motion at ``speed`` [rad/s], ``alpha`` [rad].

    ``eps``: finite-difference step in units of the coordinate scales (module docstring); the
    reduced matrices change by < 1e-4 (relative) between 1e-5 and 1e-3 on Table 3 (measured by
    ``tests/test_linearize.py``'s step check). ``plant_options``: extra :class:`MujocoPlant`
    options (``timestep``, ``contact``, ``wall_update``...).
    """
    from pipesim.checks import check_bool, check_instance, check_mapping, check_number

    if plant not in PLANTS:
        raise ConfigError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")
    check_instance(params, "linearize(params=...)", RobotParams, "a RobotParams (e.g. load_params('table3'))")
    speed = check_number(speed, "linearize(speed=...)")
    alpha = check_number(alpha, "linearize(alpha=...)")
    gravity = check_bool(gravity, "linearize(gravity=...)")
    eps = check_number(eps, "linearize(eps=...)", positive=True)
    settle = check_number(settle, "linearize(settle=...)", positive=True, allow_none=True)
    tolerance = check_number(tolerance, "linearize(tolerance=...)", positive=True)
    plant_options = check_mapping({} if plant_options is None else plant_options, "linearize(plant_options=...)")
    point = OperatingPoint(speed, alpha, pipe, gravity)   # checks the ranges of speed and alpha
    if plant == "model":
        for name, given in (("settle", settle is not None), ("plant_options", bool(plant_options))):
            if given:
                raise ConfigError(f"linearize({name}=...) applies to plant 'mujoco' (the held MuJoCo plant), "
                                  f"got it with plant 'model'")
    model = _analytic(params, pipe, gravity)    # refuses a pipe the model cannot represent before any work
    t0 = time.perf_counter()
    if plant == "model":
        from pipesim.controllers.lqr import linearize as lin4

        x_op = np.array([0.0, point.omega, point.alpha, 0.0])
        with np.errstate(all="ignore"):          # an overflow is refused below, in one line
            A, B, u_op = lin4(model, x_op)
        lin = Linearization(plant="model", params_name=params.name, speed=point.omega, alpha=point.alpha,
                            pipe=pipe, gravity=bool(gravity), x_op=x_op, u_op=np.asarray(u_op, float), A_r=A, B_r=B,
                            seconds=time.perf_counter() - t0)
    else:
        lin = _linearize_mujoco(params, point, eps=eps, settle=settle, tolerance=tolerance,
                                plant_options=plant_options, t0=t0)
    if not all(np.isfinite(M).all() for M in (lin.A_r, lin.B_r, lin.u_op)):
        raise ConfigError(f"linearize: the {plant} plant's linearisation at speed {point.omega:g} rad/s, alpha "
                          f"{point.alpha:g} rad is not finite (its terms overflow at this speed)")
    return lin


def _check_linearization(lin, where: str) -> None:
    from pipesim.checks import check_instance

    check_instance(lin, where, Linearization, "a Linearization (see linearize())")


def _linearize_mujoco(params, point, *, eps, settle, tolerance, plant_options, t0) -> Linearization:
    from pipesim.controllers.lqr import linearize as lin4
    from pipesim.multibody.mjcf import rolling_qvel
    from pipesim.plants.mujoco_plant import MujocoPlant

    held = HeldScrew(params, point, plant_options=plant_options)
    held.start(settle, max_offset=math.inf)
    n_settle = int(round(held.data.time / held.dt))
    q0, v0, w0, _ = held.get_state()
    offset = held.transverse()
    pl = MujocoPlant(params, pipe=point.pipe, gravity=point.gravity,
                     **{"check_failures": False, **plant_options})
    m, d, ix = pl.model, pl.data, pl.idx
    nv = m.nv
    dt = float(m.opt.timestep)
    # the plain plant's state: the input gear (free under the hold) at the steering angle, at rest
    a_op = float(np.mean(q0[ix.steer_qpos]))
    q0[ix.input_qpos] = a_op
    v0[ix.input_dof] = float(np.mean(v0[ix.steer_dof]))
    x_op = np.array([q0[ix.rotor_qpos], v0[ix.rotor_dof], a_op, v0[ix.input_dof]])
    model = _analytic(params, point.pipe, point.gravity)
    A4, B4, u_op = lin4(model, x_op)
    u_op = np.asarray(u_op, dtype=float)
    tol0 = m.opt.tolerance
    m.opt.tolerance = tolerance
    d.qpos[:] = q0
    d.qvel[:] = v0

    def step(q, v, u):
        d.qpos[:] = q
        d.qvel[:] = v
        d.qacc_warmstart[:] = w0
        d.ctrl[:2] = u
        pl._set_friction(float(q[ix.input_qpos]))
        pl._stale = True
        pl._place_walls(0.0)
        if pl.wall_update == "native":
            pl._counter_end = pl._ud[pl._counter]
        mujoco.mj_step(m, d)
        pl._stale = True
        return d.qpos.copy(), d.qvel.copy()

    t1 = time.perf_counter()
    qref, vref = step(q0, v0, u_op)
    labels = _tangent_labels(m)
    scale = _scales(labels, 1.0)

    def diff(qn, vn):
        out = np.empty(2 * nv)
        mujoco.mj_differentiatePos(m, out[:nv], 1.0, qref, qn)
        out[nv:] = vn - vref
        return out

    def run(dx, du):
        q = q0.copy()
        mujoco.mj_integratePos(m, q, dx[:nv], 1.0)
        return diff(*step(q, v0 + dx[nv:], u_op + du))

    Ad = np.empty((2 * nv, 2 * nv))
    for i in range(2 * nv):
        h = eps * scale[i] * (10.0 if labels[i].startswith("v:") and labels[i].endswith("_spin") else 1.0)
        dx = np.zeros(2 * nv)
        dx[i] = h
        plus = run(dx, np.zeros(2))
        dx[i] = -h
        Ad[:, i] = (plus - run(dx, np.zeros(2))) / (2.0 * h)
    Bd = np.empty((2 * nv, 2))
    du_scale = np.abs(B4).max(axis=0)      # a torque giving ~1 rad/s^2 on its own channel
    for j in range(2):
        h = eps / du_scale[j]
        du = np.zeros(2)
        du[j] = h
        plus = run(np.zeros(2 * nv), du)
        du[j] = -h
        Bd[:, j] = (plus - run(np.zeros(2 * nv), du)) / (2.0 * h)
    t2 = time.perf_counter()
    # MuJoCo's own accelerations at (x_op, u_op)
    acc = (vref - v0) / dt
    residual = np.array([acc[ix.rotor_dof], acc[ix.input_dof]])
    m.opt.tolerance = tol0
    d.qpos[:] = q0
    d.qvel[:] = v0
    pl._stale = True
    pl._place_walls(0.0)

    A = np.zeros((2 * nv, 2 * nv))
    A[:nv, nv:] = np.eye(nv)
    A[nv:, :] = Ad[nv:, :] / dt
    A[nv:, nv:] -= np.eye(nv) / dt
    B = np.zeros((2 * nv, 2))
    B[nv:, :] = Bd[nv:, :] / dt

    # lift: the derivative of the plant's consistent state (pose + rolling_qvel) in x
    phid, al = float(x_op[1]), float(x_op[2])
    L = np.zeros((2 * nv, 4))
    L[ix.rotor_dof, 0] = 1.0                                 # phi: the rotor hinge (tangent dof = qvel index)
    L[ix.steer_dof, 2] = 1.0                                 # alpha: steering joints and input gear
    L[ix.input_dof, 2] = 1.0
    for col, (dp, da, dad, h) in ((1, (1, 0, 0, 1e-4 * max(1.0, abs(phid)))), (2, (0, 1, 0, 1e-6)),
                                  (3, (0, 0, 1, 1e-3))):
        hi = rolling_qvel(m, ix, params, phid + dp * h, al + da * h, dad * h)
        lo = rolling_qvel(m, ix, params, phid - dp * h, al - da * h, -dad * h)
        L[nv:, col] = (hi - lo) / (2.0 * h)
    C = np.zeros((4, 2 * nv))
    C[0, ix.rotor_dof] = 1.0
    C[1, nv + ix.rotor_dof] = 1.0
    C[2, ix.input_dof] = 1.0
    C[3, nv + ix.input_dof] = 1.0
    A_i = C @ A @ L
    cut, gap = _cut(A, A_i)
    P = slow_projector(A, cut)
    V = P @ L                              # the lift moved onto the slow invariant subspace
    A_r = C @ A @ V @ np.linalg.inv(C @ V)
    B_r = C @ P @ B
    t3 = time.perf_counter()
    timing = {"build_and_settle": t1 - t0, "differences": t2 - t1, "reduction": t3 - t2,
              "settle_steps": n_settle, "difference_steps": 1 + 2 * (2 * nv + 2)}
    return Linearization(plant="mujoco", params_name=params.name, speed=point.omega, alpha=point.alpha,
                         pipe=point.pipe, gravity=point.gravity, x_op=x_op, u_op=u_op, A_r=A_r, B_r=B_r,
                         seconds=time.perf_counter() - t0, A=A, B=B, Ad=Ad, Bd=Bd, L=L, C=C, labels=labels,
                         dt=dt, residual=residual, offset=offset, A_instant=A_i, B_instant=C @ B, cut=cut, gap=gap,
                         timing=timing, state=(q0.copy(), v0.copy(), w0.copy()), plant_options=dict(plant_options))


def _cut(A: np.ndarray, A_i: np.ndarray) -> tuple[float, float]:
    """The spectral cut between the slow modes and the leg, contact and equality modes [1/s], and
    the separation ratio: the largest ratio between consecutive eigenvalue magnitudes of ``A`` at
    or above half the largest of ``A_i`` (the instantaneous 4-state reduction's), the cut at
    their geometric mean. Refused (ValueError) below a ratio of 4: the 4-state dynamics are then
    not separated from the fast modes."""
    r0 = float(np.abs(np.linalg.eigvals(A_i)).max())
    mag = np.sort(np.abs(np.linalg.eigvals(A)))
    mag = mag[mag >= 0.5 * r0]
    if mag.size < 2:
        raise ValueError("no fast modes above the 4-state dynamics in the MuJoCo linearisation")
    ratio = mag[1:] / mag[:-1]
    i = int(np.argmax(ratio))
    if not ratio[i] >= 4.0:
        raise ValueError(f"the 4-state dynamics (|lambda| up to {r0:.4g} 1/s) are not separated from the fast "
                         f"modes: the largest gap in the spectrum above them is a ratio {ratio[i]:.3g} < 4")
    return float(math.sqrt(mag[i] * mag[i + 1])), float(ratio[i])


def slow_projector(A: np.ndarray, cut: float) -> np.ndarray:
    """Spectral projector of ``A`` onto its invariant subspace of eigenvalues ``|lambda| < cut``,
    along the others (ordered real Schur form and a Sylvester equation: no eigenvectors, so the
    defective zero eigenvalues of the cyclic coordinates do no harm)."""
    import scipy.linalg

    T, Q, k = scipy.linalg.schur(A, output="real", sort=lambda re, im: math.hypot(re, im) < cut)
    X = scipy.linalg.solve_sylvester(T[:k, :k], -T[k:, k:], -T[:k, k:])
    n = A.shape[0]
    Pt = np.zeros((n, n))
    Pt[:k, :k] = np.eye(k)
    Pt[:k, k:] = -X
    return Q @ Pt @ Q.T


def compare(mujoco_lin: Linearization, model_lin: Linearization) -> dict:
    """Agreement of two reduced linearisations at the same operating point.

    ``A_r``: for each dynamic row (``phi''``, ``alpha''``; the kinematic rows are identical by
    construction) ``|a - b| / max|b_row|``, each entry against the row's scale. ``B_r``: for each
    input column ``|a - b| / max|b_col|``, against what the input does on its own channel (the
    two inputs differ by seven orders in authority). ``A_r_max``, ``B_r_max``: the largest of
    each; ``eig_*`` both sets of eigenvalues and ``eig_max`` the largest ``|lambda_mj -
    lambda_an| / |lambda_an|`` over the non-zero ones (paired by nearness).
    """
    _check_linearization(mujoco_lin, "compare(mujoco_lin=...)")
    _check_linearization(model_lin, "compare(model_lin=...)")
    out = {}
    a, b = mujoco_lin.A_r, model_lin.A_r
    rows = {}
    for i in (1, 3):
        rows[STATE_LABELS[i]] = (np.abs(a[i] - b[i]) / np.abs(b[i]).max()).tolist()
    out["A_r"] = rows
    out["A_r_max"] = max(max(r) for r in rows.values())
    a, b = mujoco_lin.B_r, model_lin.B_r
    cols = {INPUT_LABELS[j]: (np.abs(a[:, j] - b[:, j]) / np.abs(b[:, j]).max()).tolist() for j in range(2)}
    out["B_r"] = cols
    out["B_r_max"] = max(max(c) for c in cols.values())
    em, ea = mujoco_lin.reduced_eigenvalues(), model_lin.reduced_eigenvalues()
    out["eig_mujoco"], out["eig_model"] = em, ea
    rest = list(em)
    worst = 0.0
    for lam in ea:
        j = int(np.argmin([abs(lam - r) for r in rest]))
        if abs(lam) > 1e-6:
            worst = max(worst, abs(rest[j] - lam) / abs(lam))
        rest.pop(j)
    out["eig_max"] = worst
    return out


# ----------------------------------------------------------------------------------------------
@dataclass
class LQRComparison:
    """The LQR designed on the MuJoCo linearisation beside the one designed on the analytic
    corrected model's, at the same operating point with the same weights ``Q``, ``R``.

    ``K_mujoco``, ``K_model`` (2, 4); ``poles_*`` the closed-loop poles of each gain on each
    linearisation (``poles_mujoco``: ``eig(A_mj - B_mj K_mujoco)``, ``poles_model``: ``eig(A_an -
    B_an K_model)``, ``poles_cross``: the analytic gain on the MuJoCo linearisation);
    ``difference`` the largest ``|K_mujoco - K_model|`` of each row over that row's largest
    ``|K_model|`` (2,).
    """

    K_mujoco: np.ndarray
    K_model: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    x_op: np.ndarray
    poles_mujoco: np.ndarray
    poles_model: np.ndarray
    poles_cross: np.ndarray
    difference: np.ndarray
    model: Linearization

    def save(self, folder: str | Path) -> Path:
        """``lqr.npz`` in ``folder``: ``K`` (the MuJoCo design, what ``gains_from`` reads),
        ``K_model``, ``Q``, ``R``, ``x_op``."""
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        p = out / "lqr.npz"
        np.savez(p, K=self.K_mujoco, K_model=self.K_model, Q=self.Q, R=self.R, x_op=self.x_op)
        return p


def model_at(params: RobotParams, lin: Linearization) -> Linearization:
    """The analytic corrected model's linearisation at ``lin``'s operating state ``x_op``."""
    from pipesim.controllers.lqr import linearize as lin4

    _check_linearization(lin, "model_at(lin=...)")
    t0 = time.perf_counter()
    model = _analytic(params, lin.pipe, lin.gravity)
    A, B, u_op = lin4(model, lin.x_op)
    return Linearization(plant="model", params_name=params.name, speed=lin.speed, alpha=lin.alpha, pipe=lin.pipe,
                         gravity=lin.gravity, x_op=lin.x_op.copy(), u_op=np.asarray(u_op, float), A_r=A, B_r=B,
                         seconds=time.perf_counter() - t0)


def design_lqr_pair(params: RobotParams, lin: Linearization, *, Q=None, R=None) -> LQRComparison:
    """Continuous LQR gains on ``lin`` (a MuJoCo linearisation's ``A_r``, ``B_r``) and on the analytic
    corrected model's linearisation at the same ``x_op``, with the same weights: ``Q``, ``R``
    (diagonals) or, by default, the LQR's Bryson weights (:func:`pipesim.controllers.lqr.design_lqr`:
    0.01 rad, 0.2 rad/s; torques of 20 rad/s^2 times the analytic inertia)."""
    import scipy.linalg

    from pipesim.controllers.lqr import design_lqr

    _check_linearization(lin, "design_lqr_pair(lin=...)")
    model = _analytic(params, lin.pipe, lin.gravity)
    try:
        with np.errstate(all="ignore"):        # a failed solve is refused below, in one line
            des = design_lqr(model, method="continuous", operating_point=lin.x_op, Q=Q, R=R)
            P = scipy.linalg.solve_continuous_are(lin.A_r, lin.B_r, des.Q, des.R)
            K = np.linalg.solve(des.R, lin.B_r.T @ P)
    except np.linalg.LinAlgError as exc:      # weights too far apart for the Riccati solver
        raise ConfigError(f"design_lqr_pair: no LQR gain for the weights Q = {Q if Q is not None else 'Bryson'}, "
                          f"R = {R if R is not None else 'Bryson'}: the Riccati equation has no finite solution "
                          f"({exc})") from None
    diff = np.abs(K - des.K).max(axis=1) / np.abs(des.K).max(axis=1)
    return LQRComparison(K_mujoco=K, K_model=des.K, Q=des.Q, R=des.R, x_op=lin.x_op.copy(),
                         poles_mujoco=np.linalg.eigvals(lin.A_r - lin.B_r @ K), poles_model=des.poles,
                         poles_cross=np.linalg.eigvals(lin.A_r - lin.B_r @ des.K), difference=diff,
                         model=model_at(params, lin))


def step_response(params: RobotParams, lin: Linearization, du, duration: float) -> dict:
    """MuJoCo's response to an input step ``du`` (2,) [N m] from the operating state, against the
    reduced linear model's: a check of the linearisation on the nonlinear plant.

    The plain plant (as linearised: torque actuators, planes placed on the wheels before every
    physics step, Eq. 13 friction from the current ``alpha``) runs ``duration`` seconds from
    ``lin.state`` with ``u_op + du`` and with ``u_op``; their difference (which removes the drift of
    the operating point itself, MuJoCo's ``residual`` accelerations) is set beside
    ``x(t) = int_0^t exp(A_r s) ds B_r du``. Returns ``{"t": (n,), "mujoco": (n, 4), "linear": (n, 4)}``.
    """
    import scipy.linalg

    from pipesim.plants.mujoco_plant import MujocoPlant

    if lin.plant != "mujoco" or lin.state is None:
        raise ConfigError("step_response needs a MuJoCo linearisation (linearize(..., plant='mujoco'))")
    du = np.asarray(du, dtype=float)
    if du.shape != (2,) or not np.all(np.isfinite(du)):
        raise ConfigError(f"step_response du must be 2 finite torques (T_m, T_s) [N m], got {du!r}")
    pl = MujocoPlant(params, pipe=lin.pipe, gravity=lin.gravity, **{"check_failures": False, **lin.plant_options})
    m, d, ix = pl.model, pl.data, pl.idx
    n = max(1, int(round(duration / lin.dt)))
    q0, v0, w0 = lin.state

    def run(u):
        d.qpos[:] = q0
        d.qvel[:] = v0
        d.qacc_warmstart[:] = w0
        d.ctrl[:2] = u
        out = np.empty((n + 1, 4))
        out[0] = d.qpos[ix.rotor_qpos], d.qvel[ix.rotor_dof], d.qpos[ix.input_qpos], d.qvel[ix.input_dof]
        for k in range(n):
            pl._set_friction(float(d.qpos[ix.input_qpos]))
            pl._stale = True
            pl._place_walls(0.0)
            mujoco.mj_step(m, d)
            out[k + 1] = d.qpos[ix.rotor_qpos], d.qvel[ix.rotor_dof], d.qpos[ix.input_qpos], d.qvel[ix.input_dof]
        return out

    dx = run(lin.u_op + du) - run(lin.u_op)
    t = np.arange(n + 1) * lin.dt
    # [x; u]' = [[A_r, B_r], [0, 0]] [x; u]: the step response by one matrix exponential per instant
    aug = np.zeros((6, 6))
    aug[:4, :4], aug[:4, 4:] = lin.A_r, lin.B_r
    lin_x = np.array([(scipy.linalg.expm(aug * tk) @ np.r_[np.zeros(4), du])[:4] for tk in t])
    return {"t": t, "mujoco": dx, "linear": lin_x}
