"""Sliding-mode control (Eqs. 40-46) with a boundary layer.

Per channel ``i`` (phi, alpha) the sliding variable is (Eqs. 30-31, with the ``e'`` coefficient
normalised to 1)::

    s_i = c_i e_i + e_i'        e = (phi - phi_d, alpha - alpha_d)

and the control law (Eq. 40 with ``g = 1/m``, ``f`` the model's drift ``a_drift = -M^-1 h``)::

    u = M(x) (a_ref - c e' - a_drift(x) - eta sw(s / Phi)) - Q_est
      = M(x) (a_ref - c e' - eta sw(s / Phi)) + h(x) - Q_est          [N m]

``u_eq`` (Eq. 43) is the part without ``eta``, ``u_sw`` (Eq. 44) the ``eta`` part. On the model
``s' = -eta sw(s/Phi) + (disturbance acceleration)``: any matched disturbance below ``eta`` in
magnitude is rejected to within the boundary layer.

Switching functions ``sw``: ``sign`` (no boundary layer, chatters at the control rate), ``tanh``
(the paper's choice) and ``sat`` (clip to [-1, 1]). Table 2 gains by default: ``c = (80, 30)``
[1/s], ``eta = (60, 20)`` [rad/s^2]. Default boundary layer ``Phi = 0.1`` rad/s on both channels:
the linear-region gain ``eta / Phi`` (600 and 200 1/s) times the 1 ms control interval stays
below 1, so the sampled loop does not oscillate inside the layer.
"""

from __future__ import annotations

import math

import numpy as np

from pipesim.errors import ConfigError
from pipesim.controllers.base import ModelBasedController, as_pair

__all__ = ["SlidingModeController", "SWITCHING_FUNCTIONS", "TABLE2_SMC"]

SWITCHING_FUNCTIONS = ("tanh", "sat", "sign")

#: Table 2 of the paper: c1, c1', eta1, eta2.
TABLE2_SMC = {"c": (80.0, 30.0), "eta": (60.0, 20.0)}


def _sat(y: float) -> float:
    return -1.0 if y < -1.0 else (1.0 if y > 1.0 else y)


def _sign(y: float) -> float:
    return 1.0 if y > 0 else (-1.0 if y < 0 else 0.0)


#: Each switching function for floats (:mod:`math`) and for arrays (numpy).
_SWITCHING = {
    "tanh": {math: math.tanh, np: np.tanh},
    "sat": {math: _sat, np: lambda y: np.clip(y, -1.0, 1.0)},
    "sign": {math: _sign, np: np.sign},
}


class SlidingModeController(ModelBasedController):
    """SMC (see module docstring).

    Parameters
    ----------
    model : AnalyticModel
        Internal model.
    c : float or pair
        Surface slopes ``(c1, c1')`` [1/s]; Table 2: (80, 30).
    eta : float or pair
        Switching gains ``(eta1, eta2)`` [rad/s^2]; Table 2: (60, 20).
    switching : {"tanh", "sat", "sign"}
        Switching function; default ``tanh`` (the paper's).
    boundary_layer : float or pair
        ``Phi`` [rad/s] per channel for ``tanh`` and ``sat`` (ignored by ``sign``); default 0.1.
    loads, compensate
        See :class:`~pipesim.controllers.base.ModelBasedController`.
    """

    name = "smc"

    def __init__(self, model, *, c=TABLE2_SMC["c"], eta=TABLE2_SMC["eta"], switching: str = "tanh",
                 boundary_layer=0.1, loads=(), compensate=False):
        super().__init__(model, loads=loads, compensate=compensate)
        if switching not in SWITCHING_FUNCTIONS:
            raise ConfigError(f"switching must be one of {', '.join(SWITCHING_FUNCTIONS)}, got {switching!r}")
        self.c = as_pair(c, name="SlidingModeController(c=...)")
        self.eta = as_pair(eta, name="SlidingModeController(eta=...)")
        self.switching = switching
        self.boundary_layer = as_pair(boundary_layer, name="SlidingModeController(boundary_layer=...)")
        self._sw = _SWITCHING[switching]

    def sliding_variable(self, x, r) -> np.ndarray:
        """``s = c e + e'`` per channel, shape ``(..., 2)`` [rad/s]."""
        x = np.asarray(x, dtype=float)
        r = np.asarray(r, dtype=float)
        e = np.stack([x[..., 0] - r[..., 0], x[..., 2] - r[..., 3]], axis=-1)
        ed = np.stack([x[..., 1] - r[..., 1], x[..., 3] - r[..., 4]], axis=-1)
        return np.asarray(self.c) * e + ed

    def _law(self, ops, t, x, r):
        phi, phid, a, ad = x
        (c0, c1), (e0, e1), (b0, b1) = self.c, self.eta, self.boundary_layer
        sw = self._sw[ops]
        ed0 = phid - r[1]
        ed1 = ad - r[4]
        s0 = c0 * (phi - r[0]) + ed0
        s1 = c1 * (a - r[3]) + ed1
        a0 = r[2] - c0 * ed0 - e0 * sw(s0 / b0)
        a1 = r[5] - c1 * ed1 - e1 * sw(s1 / b1)
        return self._apply(ops, t, phid, a, ad, a0, a1)

    def describe(self):
        d = super().describe()
        d.update({"law": "u = M(x)(a_ref - c e' - eta sw(s/Phi)) + h(x) - Q_est; s = c e + e'",
                  "c": list(self.c), "eta": list(self.eta), "switching": self.switching,
                  "boundary_layer": list(self.boundary_layer)})
        return d
