"""Feedback linearization (Eqs. 26-27) with a PD outer loop.

The model ``m_i(x) q_i'' = u_i - h_i(x) + Q_i`` has relative degree (2, 2) and a diagonal
decoupling matrix ``j(x) = diag(1/m_phi, 1/m_alpha)`` (Eq. 25), so Eq. 26 reads::

    u = M(x) v + h(x) - Q_est(t, x)                                   [N m]

with the outer loop (stated here; the paper leaves ``v`` to the designer)::

    v = a_ref - K_d e' - K_p e,   e = (phi - phi_d, alpha - alpha_d)   [rad/s^2]

Default gains put both error channels at a critically damped double pole at -20 rad/s:
``K_p = 400 s^-2``, ``K_d = 40 s^-1`` (bandwidth well below the 1 kHz control rate: ``K_d dt`` =
0.04). ``Q_est`` is the estimate of known loads (only with ``compensate=True``).
"""

from __future__ import annotations

from pipesim.controllers.base import ModelBasedController, as_pair

__all__ = ["FeedbackLinearization"]


class FeedbackLinearization(ModelBasedController):
    """FL controller (see module docstring).

    Parameters
    ----------
    model : AnalyticModel
        Internal model.
    kp, kd : float or pair
        Outer-loop gains [s^-2], [s^-1] per channel (phi, alpha). Defaults 400 and 40.
    loads, compensate
        See :class:`~pipesim.controllers.base.ModelBasedController`.
    """

    name = "fl"

    def __init__(self, model, *, kp=400.0, kd=40.0, loads=(), compensate=False):
        super().__init__(model, loads=loads, compensate=compensate)
        self.kp = as_pair(kp, name="FeedbackLinearization(kp=...)")
        self.kd = as_pair(kd, name="FeedbackLinearization(kd=...)")

    def _law(self, ops, t, x, r):
        phi, phid, a, ad = x
        v0 = r[2] - self.kd[0] * (phid - r[1]) - self.kp[0] * (phi - r[0])
        v1 = r[5] - self.kd[1] * (ad - r[4]) - self.kp[1] * (a - r[3])
        return self._apply(ops, t, phid, a, ad, v0, v1)

    def describe(self):
        d = super().describe()
        d.update({"law": "u = M(x) v + h(x) - Q_est; v = a_ref - kd e' - kp e", "kp": list(self.kp), "kd": list(self.kd)})
        return d
