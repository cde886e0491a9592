"""Linear-quadratic regulator about a reference, with Table 2 or Riccati-computed gains.

Control law (stated)::

    u = u_ff(t) - K (x - x_ref(t))                        [N m]
    x_ref = (phi_d, phi_d', alpha_d, alpha_d')

``K`` is (2, 4): row 0 gives ``T_m``, row 1 ``T_s``; columns follow the state order
``(phi, phi', alpha, alpha')``. Feedforward ``u_ff``:

* ``"inverse"`` (default): the internal model's inverse dynamics along the reference,
  ``u_ff = M(x_ref) a_ref + h(x_ref)`` (minus known loads with ``compensate=True``);
* ``"none"``: ``u_ff = 0``, a pure linear regulator on the tracking error.

Gains (``gains=``):

* ``"table2"``: Table 2 of the paper as printed, ``K1 = [2.2618, 0.0180, -10.6091, 0.0063]``
  (``T_m``), ``K2 = [3.0803, 0.0184, 0.7177, 0.0887]`` (``T_s``);
* ``"continuous"``: ``scipy.linalg.solve_continuous_are`` on the linearisation
  ``e' = A e + B du`` of the internal model at the operating point;
* ``"discrete"``: ``scipy.linalg.solve_discrete_are`` on the zero-order-hold discretisation of
  that linearisation at the control interval ``control_dt`` (``scipy.signal.cont2discrete``);
* a (2, 4) array;
* ``gains_from=FILE.npz`` (replaces ``gains``): the gain ``K`` stored in a file written by
  ``pipesim linearize --lqr --out DIR`` (``DIR/lqr.npz``: the LQR designed on the MuJoCo
  plant's own linearisation, :mod:`pipesim.stability.linearize`), or any ``.npz`` with a (2, 4)
  array ``K``.

Operating point (default :data:`DEFAULT_OPERATING_POINT`): ``phi = 0``, ``phi' = 1 rad/s``,
``alpha = 0.2 rad``, ``alpha' = 0``, with ``u_op`` the input that makes both accelerations zero
there. ``phi`` is cyclic, so ``phi = 0`` loses nothing; ``phi' = 1 rad/s`` keeps the corrected
model's smoothed axle friction out of its steep region near ``phi' = 0``; ``alpha = 0.2 rad`` is
low in the workspace on purpose: the rotor's inertia ``m_phi`` grows about 20-fold from
``alpha = 0`` to 0.5 (``M R^2 tan^2 alpha``, Table 1), so gains designed at ``alpha = 0.5`` are
too stiff for the start of Eqs. 50-51 (``alpha = 0``) at a 1 kHz sample rate: on Table 1 that
loop diverges within 0.08 s, while gains designed at 0.2 rad track Eqs. 50-51 and 61 on both
tables. ``A`` is by central differences (relative step 1e-6) of ``xdot``; ``B = g(x_op)``.

Weights by Bryson's rule: ``Q = diag(1 / state_scale^2)`` with ``state_scale`` the acceptable
errors (default 0.01 rad, 0.2 rad/s, 0.01 rad, 0.2 rad/s); ``R = diag(1 / u_scale^2)`` with
``u_scale = M(x_op) accel_scale`` (default 20 rad/s^2 per channel). Scaling the torque by the
inertia keeps the design meaningful for the steering channel, whose inertia (``Gamma I_wheel``
= 6e-8 kg m^2 on Table 1) is seven orders below the rotor's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from pipesim.errors import ConfigError
from pipesim.controllers.base import ModelBasedController

__all__ = ["LQRController", "LQRDesign", "linearize", "design_lqr", "TABLE2_LQR", "DEFAULT_OPERATING_POINT",
           "GAIN_SOURCES", "FEEDFORWARDS"]

#: Table 2 of the paper, rows K1 (T_m) and K2 (T_s), state order (phi, phi', alpha, alpha').
TABLE2_LQR = np.array([[2.2618, 0.0180, -10.6091, 0.0063],
                       [3.0803, 0.0184, 0.7177, 0.0887]])
DEFAULT_OPERATING_POINT = (0.0, 1.0, 0.2, 0.0)
DEFAULT_STATE_SCALE = (0.01, 0.2, 0.01, 0.2)
DEFAULT_ACCEL_SCALE = (20.0, 20.0)
GAIN_SOURCES = ("table2", "continuous", "discrete")
FEEDFORWARDS = ("inverse", "none")


def linearize(model, x_op, u_op=None, *, rel_step: float = 1e-6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A (4,4), B (4,2), u_op (2,))`` of ``xdot = f(x) + g(x) u`` at ``(x_op, u_op)``.

    ``u_op`` defaults to the input giving zero accelerations at ``x_op``. ``A`` by central
    differences with step ``rel_step * max(1, |x_j|)``; ``B = g(x_op)`` exactly.
    """
    x_op = np.asarray(x_op, dtype=float)
    if x_op.shape != (4,) or not np.all(np.isfinite(x_op)):
        raise ConfigError(f"operating point must be 4 finite numbers (phi, phi', alpha, alpha'), got {x_op!r}")
    if not abs(x_op[2]) < np.pi / 2:
        raise ConfigError(f"operating point alpha must satisfy |alpha| < pi/2, got {x_op[2]}")
    u_op = model.inverse_dynamics(x_op, np.zeros(2)) if u_op is None else np.asarray(u_op, dtype=float)
    A = np.zeros((4, 4))
    for j in range(4):
        h = rel_step * max(1.0, abs(x_op[j]))
        dx = np.zeros(4)
        dx[j] = h
        A[:, j] = (model.xdot(x_op + dx, u_op) - model.xdot(x_op - dx, u_op)) / (2 * h)
    return A, model.g(x_op), u_op


@dataclass(frozen=True)
class LQRDesign:
    """A computed LQR design: gain ``K`` (2, 4), the linearisation, weights and closed-loop poles."""

    K: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    x_op: np.ndarray
    u_op: np.ndarray
    method: str
    control_dt: float | None
    poles: np.ndarray  # eig(A - B K) (continuous) or eig(Ad - Bd K) (discrete)


def gains_from_file(path) -> np.ndarray:
    """The (2, 4) gain ``K`` of an ``.npz`` file (``pipesim linearize --lqr`` writes ``lqr.npz``)."""
    from pathlib import Path

    if not isinstance(path, (str, Path)) or not str(path).endswith(".npz"):
        raise ConfigError(f"LQR gains_from must be the path of an .npz file with an array K (2x4), got {path!r}")
    try:
        with np.load(Path(path)) as z:
            if "K" not in z.files:
                raise ConfigError(f"LQR gains_from {str(path)!r} has no array K (it has {', '.join(z.files) or 'none'})")
            K = np.array(z["K"], dtype=float)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"LQR gains_from {str(path)!r} cannot be read: {exc}") from None
    if K.shape != (2, 4) or not np.all(np.isfinite(K)):
        raise ConfigError(f"LQR gains_from {str(path)!r}: K must be a finite 2x4 matrix, got shape {K.shape}")
    return K


def _diagonal(v, n: int, name: str) -> np.ndarray:
    d = np.asarray(v, dtype=float)
    if d.shape != (n,) or not np.all(np.isfinite(d)) or np.any(d <= 0):
        raise ConfigError(f"LQR {name} must be {n} numbers > 0 (its diagonal), got {v!r}")
    return np.diag(d)


def design_lqr(model, *, method: str = "continuous", operating_point=DEFAULT_OPERATING_POINT,
               state_scale=DEFAULT_STATE_SCALE, accel_scale=DEFAULT_ACCEL_SCALE,
               control_dt: float = 1e-3, Q=None, R=None) -> LQRDesign:
    """LQR gains from the Riccati equation of the internal model's linearisation (see module doc).

    ``Q`` (4 numbers > 0, the diagonal on the state errors) and ``R`` (2 numbers > 0, on
    ``(T_m, T_s)`` [1/(N m)^2]) replace Bryson's weights from ``state_scale`` / ``accel_scale``.
    """
    if method not in ("continuous", "discrete"):
        raise ConfigError(f"LQR method must be 'continuous' or 'discrete', got {method!r}")
    A, B, u_op = linearize(model, operating_point)
    x_op = np.asarray(operating_point, dtype=float)
    ss = np.asarray(state_scale, dtype=float)
    acc = np.asarray(accel_scale, dtype=float)
    if ss.shape != (4,) or np.any(ss <= 0):
        raise ConfigError(f"state_scale must be 4 positive numbers, got {state_scale!r}")
    if acc.shape != (2,) or np.any(acc <= 0):
        raise ConfigError(f"accel_scale must be 2 positive numbers, got {accel_scale!r}")
    Q = np.diag(1.0 / ss**2) if Q is None else _diagonal(Q, 4, "Q")
    R = np.diag(1.0 / (model.mass(x_op) * acc) ** 2) if R is None else _diagonal(R, 2, "R")
    if method != "continuous" and not control_dt > 0:
        raise ConfigError(f"control_dt must be > 0 s, got {control_dt!r}")
    try:
        with np.errstate(all="ignore"):        # a failed solve is refused below, in one line
            if method == "continuous":
                P = scipy.linalg.solve_continuous_are(A, B, Q, R)
                K = np.linalg.solve(R, B.T @ P)
                poles = np.linalg.eigvals(A - B @ K)
                dt = None
            else:
                Ad, Bd, *_ = scipy.signal.cont2discrete((A, B, np.eye(4), np.zeros((4, 2))), control_dt, method="zoh")
                Qd, Rd = Q * control_dt, R * control_dt
                P = scipy.linalg.solve_discrete_are(Ad, Bd, Qd, Rd)
                K = np.linalg.solve(Rd + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
                poles = np.linalg.eigvals(Ad - Bd @ K)
                dt = float(control_dt)
    except (np.linalg.LinAlgError, ValueError) as exc:      # weights too far apart for the Riccati solver
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"LQR: no {method} gain for Q = diag({', '.join(f'{v:g}' for v in np.diag(Q))}), R = "
                          f"diag({', '.join(f'{v:g}' for v in np.diag(R))}): the Riccati equation has no finite "
                          f"solution ({exc})") from None
    return LQRDesign(K=K, A=A, B=B, Q=Q, R=R, x_op=x_op, u_op=u_op, method=method, control_dt=dt, poles=poles)


class LQRController(ModelBasedController):
    """LQR tracking controller (see module docstring).

    Parameters
    ----------
    model : AnalyticModel
        Internal model (for the linearisation and the inverse-dynamics feedforward).
    gains : {"table2", "continuous", "discrete"} or array (2, 4)
        Gain source; default ``"continuous"``.
    feedforward : {"inverse", "none"}
        Feedforward; default ``"inverse"``.
    operating_point, state_scale, accel_scale, control_dt, Q, R
        Passed to :func:`design_lqr` for computed gains.
    loads, compensate
        See :class:`~pipesim.controllers.base.ModelBasedController` (feedforward only).
    gains_from : str or Path, optional
        An ``.npz`` file whose array ``K`` (2, 4) replaces ``gains`` (module docstring).
    """

    name = "lqr"

    def __init__(self, model, *, gains="continuous", feedforward: str = "inverse",
                 operating_point=DEFAULT_OPERATING_POINT, state_scale=DEFAULT_STATE_SCALE,
                 accel_scale=DEFAULT_ACCEL_SCALE, control_dt: float = 1e-3, Q=None, R=None, loads=(),
                 compensate=False, gains_from=None):
        super().__init__(model, loads=loads, compensate=compensate)
        self.gains_file = None
        if gains_from is not None:
            gains = gains_from_file(gains_from)
            self.gains_file = str(gains_from)
        if feedforward not in FEEDFORWARDS:
            raise ConfigError(f"feedforward must be one of {', '.join(FEEDFORWARDS)}, got {feedforward!r}")
        self.feedforward = feedforward
        self.design: LQRDesign | None = None
        if isinstance(gains, str):
            if gains not in GAIN_SOURCES:
                raise ConfigError(f"LQR gains must be one of {', '.join(GAIN_SOURCES)} or a 2x4 array, got {gains!r}")
            self.gain_source = gains
            if gains == "table2":
                K = TABLE2_LQR.copy()
            else:
                self.design = design_lqr(model, method=gains, operating_point=operating_point,
                                         state_scale=state_scale, accel_scale=accel_scale, control_dt=control_dt,
                                         Q=Q, R=R)
                K = self.design.K
        else:
            K = np.asarray(gains, dtype=float)
            if K.shape != (2, 4) or not np.all(np.isfinite(K)):
                raise ConfigError(f"LQR gain matrix must be finite with shape (2, 4), got shape {K.shape}")
            self.gain_source = "user" if self.gains_file is None else f"file {self.gains_file}"
        self.K = np.ascontiguousarray(K)
        self._Kt = tuple(tuple(float(v) for v in row) for row in self.K)

    def _law(self, ops, t, x, r):
        e0, e1, e2, e3 = x[0] - r[0], x[1] - r[1], x[2] - r[3], x[3] - r[4]
        k0, k1 = self._Kt
        u0 = -(k0[0] * e0 + k0[1] * e1 + k0[2] * e2 + k0[3] * e3)
        u1 = -(k1[0] * e0 + k1[1] * e1 + k1[2] * e2 + k1[3] * e3)
        if self.feedforward == "inverse":
            # inverse dynamics of the internal model along the reference
            f0, f1 = self._apply(ops, t, r[1], r[3], r[4], r[2], r[5])
            u0 = u0 + f0
            u1 = u1 + f1
        return u0, u1

    def describe(self):
        d = super().describe()
        d.update({"law": "u = u_ff - K (x - x_ref)", "gains": self.gain_source, "K": self.K.tolist(),
                  "feedforward": self.feedforward})
        if self.design is not None:
            d.update({"operating_point": self.design.x_op.tolist(), "u_op": self.design.u_op.tolist(),
                      "method": self.design.method, "Q_diag": np.diag(self.design.Q).tolist(),
                      "R_diag": np.diag(self.design.R).tolist(),
                      "closed_loop_poles": [[float(p.real), float(p.imag)] for p in self.design.poles]})
        return d
