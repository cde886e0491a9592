"""Open-loop replay ("none"): torques read from a CSV file ``t,T_m,T_s``, ignoring state and reference.

Interpolation between the file's samples (``interpolation=``):

* ``"zoh"`` (default): the value of the last sample at or before ``t`` (1e-9 s tolerance, so a
  sample exactly at a control instant is taken); after the last sample its value is held.
* ``"linear"``: linear interpolation; the file must cover the whole horizon.

The file's first sample must be at ``t <= 0``. The replay is then sampled by the runner at the
control rate and held (ZOH) over each control interval like any controller's output.
"""

from __future__ import annotations

import bisect
from pathlib import Path

import numpy as np

from pipesim.checks import check_array
from pipesim.errors import ConfigError
from pipesim.controllers.base import Controller

__all__ = ["OpenLoopReplay", "INTERPOLATIONS"]

INTERPOLATIONS = ("zoh", "linear")


class OpenLoopReplay(Controller):
    """Replay of recorded or designed torques.

    Parameters
    ----------
    t, T_m, T_s : array_like, shape (n,)
        Strictly increasing sample times [s] and torques [N m].
    interpolation : {"zoh", "linear"}
        See module docstring.
    name : str
        Label for manifests (file name when loaded from CSV).
    """

    name = "none"

    def __init__(self, t, T_m, T_s, *, interpolation: str = "zoh", source: str = "arrays"):
        if interpolation not in INTERPOLATIONS:
            raise ConfigError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, got {interpolation!r}")
        t = check_array(t, "OpenLoopReplay(t=...)")
        T_m = check_array(T_m, "OpenLoopReplay(T_m=...)")
        T_s = check_array(T_s, "OpenLoopReplay(T_s=...)")
        if not t.shape == T_m.shape == T_s.shape:
            raise ConfigError(f"inputs t, T_m, T_s must be 1-D of equal length, got shapes {t.shape}, {T_m.shape}, "
                              f"{T_s.shape}")
        u = np.stack([T_m, T_s], axis=-1)
        if t.ndim != 1 or u.shape != (t.size, 2) or t.size < 1:
            raise ConfigError(f"inputs t, T_m, T_s must be 1-D of equal non-zero length, got {t.shape}, {u.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))):
            raise ConfigError(f"inputs {source!r} contain non-finite values")
        if t.size > 1 and np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0))
            raise ConfigError(f"inputs {source!r}: times must be strictly increasing, got t = {t[k]} then {t[k + 1]}")
        if t[0] > 1e-12:
            raise ConfigError(f"inputs {source!r} must start at t <= 0 s, got first sample at t = {t[0]:g} s")
        if interpolation == "linear" and t.size < 2:
            raise ConfigError(f"linear interpolation of inputs {source!r} needs at least 2 samples, got 1")
        self.t = t
        self.u = u
        self.interpolation = interpolation
        self.source = source
        self._tl = t.tolist()
        self._ul = [tuple(row) for row in u.tolist()]

    @classmethod
    def from_csv(cls, path, *, interpolation: str = "zoh") -> "OpenLoopReplay":
        """Load ``t,T_m,T_s`` (header row required, extra columns ignored)."""
        from pipesim.inputfiles import read_csv_columns

        p = Path(path)
        cols = read_csv_columns(p, ("t", "T_m", "T_s"), what="inputs file")
        return cls(cols["t"], cols["T_m"], cols["T_s"], interpolation=interpolation, source=str(p))

    def check_horizon(self, t_end: float) -> None:
        """Refuse a horizon the file does not cover (linear interpolation only; ZOH holds the last value)."""
        if self.interpolation == "linear" and self.t[-1] < t_end - 1e-9:
            raise ConfigError(
                f"inputs {self.source!r} end at t = {self.t[-1]:g} s, before t_end = {t_end:g} s "
                "(linear interpolation does not extrapolate)"
            )

    def call_scalar(self, t, x=None, r=None):
        tl = self._tl
        k = bisect.bisect_right(tl, t + 1e-9) - 1
        k = max(k, 0)
        if self.interpolation == "zoh" or k >= len(tl) - 1:
            return self._ul[k]
        w = (t - tl[k]) / (tl[k + 1] - tl[k])
        a, b = self._ul[k], self._ul[k + 1]
        return a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])

    def __call__(self, t, x, r):
        u = np.asarray(self.call_scalar(float(t)), dtype=float)
        shape = np.shape(x)[:-1] + (2,)
        return np.broadcast_to(u, shape).copy()

    def describe(self):
        return {"controller": self.name, "inputs": self.source, "interpolation": self.interpolation,
                "n_samples": int(self.t.size), "t_range": [float(self.t[0]), float(self.t[-1])]}
