"""Steering hold: a critically damped steering law beside an open-loop motor torque.

The corrected model's steering equation ``m_alpha a'' = T_s - h_alpha(x)`` is open-loop unstable
for ``a > 0`` (its gyroscopic term grows with ``a``), so a run that replays an open-loop ``T_m``
must still hold or move ``alpha``. This controller does that and nothing else::

    T_s = h_alpha(x) + m_alpha (omega^2 (alpha_d - alpha) - 2 omega alpha') - Q_alpha_est   [N m]
    T_m = motor_torque(t)                                                                   [N m]

``alpha_d`` is the reference's ``alpha_d`` (sample entry 3). With ``feedforward=True`` the
reference's ``alpha_d''`` and ``2 omega alpha_d'`` are added to the commanded acceleration
(tracking a moving ``alpha_d`` without lag); by default they are not, and the error obeys
``e'' + 2 omega e' + omega^2 e = 0`` for a constant ``alpha_d`` (a double pole at ``-omega``).
The MuJoCo-versus-model validation runs (:mod:`pipesim.study.validation`) use it with the
default ``omega = 60 rad/s``, or 200 rad/s where ``alpha`` is held.

``motor_torque`` is a constant [N m] (by name, :func:`~pipesim.controllers.make_controller`,
``--motor-torque``) or, from Python, a function of time ``t -> T_m`` (the validation runs' torque
profile). The reference's ``phi`` entries are not used.
"""

from __future__ import annotations

import math
from typing import Callable

from pipesim.controllers.base import ModelBasedController
from pipesim.errors import ConfigError

__all__ = ["SteeringHold", "DEFAULT_STEERING_OMEGA"]

#: Bandwidth of the steering law [rad/s] used by the dynamics comparisons.
DEFAULT_STEERING_OMEGA = 60.0


class SteeringHold(ModelBasedController):
    """Steering law plus open-loop motor torque (see module docstring).

    Parameters
    ----------
    model : AnalyticModel
        Internal model giving ``m_alpha`` and ``h_alpha``.
    omega : float
        Double pole of the steering error [rad/s]; default 60.
    motor_torque : float or callable
        ``T_m`` [N m], constant or ``t -> T_m``; default 0.
    feedforward : bool
        Add the reference's ``alpha_d''`` and ``2 omega alpha_d'`` (default False).
    loads, compensate
        See :class:`~pipesim.controllers.base.ModelBasedController` (``Q_alpha`` only).
    """

    name = "steer"

    def __init__(self, model, *, omega: float = DEFAULT_STEERING_OMEGA,
                 motor_torque: float | Callable[[float], float] = 0.0, feedforward: bool = False,
                 loads=(), compensate=False):
        super().__init__(model, loads=loads, compensate=compensate)
        if isinstance(omega, bool) or not isinstance(omega, (int, float)) or not (math.isfinite(omega) and omega > 0):
            raise ConfigError(f"omega must be a finite number > 0 rad/s, got {omega!r}")
        if not isinstance(feedforward, bool):
            raise ConfigError(f"feedforward must be true or false, got {feedforward!r}")
        if callable(motor_torque):
            self._motor = motor_torque
            self.motor_source = getattr(motor_torque, "source", repr(motor_torque))
        elif (isinstance(motor_torque, (int, float)) and not isinstance(motor_torque, bool)
              and math.isfinite(motor_torque)):
            value = float(motor_torque)
            self._motor = lambda t: value
            self.motor_source = value
        else:
            raise ConfigError(f"motor_torque must be a finite number [N m] or a function of t, got {motor_torque!r}")
        self.omega = float(omega)
        self.feedforward = feedforward

    def _law(self, ops, t, x, r):
        _, phid, a, ad = x
        w = self.omega
        m_phi, _, h_alpha = self._terms(ops, phid, a, ad)
        a_cmd = w * w * (r[3] - a) - 2.0 * w * ad
        if self.feedforward:
            a_cmd = a_cmd + r[5] + 2.0 * w * r[4]
        t_s = h_alpha + self._m_alpha * a_cmd
        if self._load_fn is not None:
            t_s = t_s - self._load_fn[ops](t, phid, a, ad, m_phi)[1]
        return self._motor(t), t_s

    def describe(self):
        d = super().describe()
        d.update({"law": "T_s = h_alpha + m_alpha (omega^2 (alpha_d - alpha) - 2 omega alpha') - Q_alpha_est; "
                         "T_m = motor_torque(t)",
                  "omega": self.omega, "feedforward": self.feedforward, "motor_torque": self.motor_source})
        return d
