"""Where a run sits in the MuJoCo plant's operating envelope (docs/envelope.md), read from the shipped table.

The envelope (``pipesim/data/envelope.csv``, made by ``scripts/envelope.py``) holds, per table,
pipe inclination, rotor speed and ``alpha``, whether a 5 s hold stayed on the wall, when it left
it, and the whirl growth rate the rolling model predicts (with MuJoCo's creep; and, for a rotor
turning backwards, the reversed screw's growth). Nothing here simulates: a run is placed from its
recorded ``phi_dot(t)``, ``alpha(t)`` and its manifest (table, pipe).

The whirl of steady screw motion grows by ``s(phi_dot, alpha)`` per second (``docs/stability.md``),
so a run that follows a varying ``(phi_dot, alpha)`` collects ``N = int s dt`` e-folds of it
(quasi-steady: the exponent is a rate per radian of rotor angle, ``kappa(alpha)``). The
envelope's holds that left the wall through the whirl in the same table and pipe did so after
``s * t_fail`` e-folds (from the same start on the axis); the fewest of those over the run's
``alpha`` range is the run's *budget*. A run is *inside* when ``N`` is below the budget; the
margin is ``budget - N`` e-folds (the whirl could grow by ``e**margin`` more before the first
wheel unloads). ``s`` is interpolated in the table (linear in speed and ``alpha``; below the
lowest tabled speed proportional to the speed, which overstates the creeping plant's growth).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

__all__ = ["read_envelope", "EnvelopeSlice", "place", "place_result", "ENVELOPE_RESOURCE"]

#: The shipped envelope table inside the package.
ENVELOPE_RESOURCE = "data/envelope.csv"
_FLOATS = ("inclination", "omega", "alpha", "t_end", "failure_time", "growth_measured", "growth_creep",
           "growth_rolling", "growth_rolling_reverse", "z_rrms", "phi_dot_rrms", "steps", "cpu_mujoco", "cpu_runs",
           "cpu")


def _float(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def read_envelope(path: str | Path | None = None) -> list[dict]:
    """The rows of the envelope table (``path`` or the shipped one), numbers as floats, ``on_wall`` bool."""
    text = (Path(path).read_text(encoding="utf-8") if path is not None
            else (resources.files("pipesim") / ENVELOPE_RESOURCE).read_text(encoding="utf-8"))
    out = []
    for r in csv.DictReader(io.StringIO(text)):
        row = dict(r)
        for k in _FLOATS:
            if k in row:
                row[k] = _float(row[k])
        row["on_wall"] = r["on_wall"] == "True"
        out.append(row)
    return out


@dataclass
class EnvelopeSlice:
    """The envelope of one table and pipe: grids ``speeds`` (m,), ``alphas`` (k,), and (k, m) arrays
    ``on_wall``, ``whirl`` (the hold left the wall through the whirl: cause ``unstable``), ``t_wall``
    [s] (the hold's length where it stayed), ``growth`` [1/s] (creep model, the rolling model where
    the creep one is missing), ``reverse`` [1/s] (rotor turning backwards)."""

    params: str
    pipe: str
    inclination: float
    speeds: np.ndarray
    alphas: np.ndarray
    on_wall: np.ndarray
    whirl: np.ndarray
    t_wall: np.ndarray
    growth: np.ndarray
    reverse: np.ndarray

    @classmethod
    def from_rows(cls, rows, params: str, inclination: float) -> "EnvelopeSlice":
        """The slice of ``params`` at the tabled inclination nearest ``inclination`` [rad]."""
        mine = [r for r in rows if r["params"] == params]
        if not mine:
            raise ValueError(f"the envelope has no rows for params {params!r}")
        inc = min({r["inclination"] for r in mine}, key=lambda v: abs(v - inclination))
        mine = [r for r in mine if r["inclination"] == inc]
        speeds = np.array(sorted({r["omega"] for r in mine}))
        alphas = np.array(sorted({r["alpha"] for r in mine}))
        shape = (len(alphas), len(speeds))
        on, wh = np.zeros(shape, bool), np.zeros(shape, bool)
        tw, g, rv = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
        for r in mine:
            i, j = int(np.searchsorted(alphas, r["alpha"])), int(np.searchsorted(speeds, r["omega"]))
            on[i, j] = r["on_wall"]
            wh[i, j] = r.get("cause") == "unstable"
            tw[i, j] = r["t_end"] if r["on_wall"] else r["failure_time"]
            gc = r.get("growth_creep", math.nan)
            g[i, j] = gc if math.isfinite(gc) else r["growth_rolling"]
            rv[i, j] = r.get("growth_rolling_reverse", math.nan)
        return cls(params, mine[0]["pipe"], inc, speeds, alphas, on, wh, tw, g, rv)

    def _interp(self, table: np.ndarray, speed: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        a = np.clip(alpha, self.alphas[0], self.alphas[-1])
        # growth against speed at each alpha of the grid, then across alpha
        w = np.asarray(speed, float)
        lo, hi = self.speeds[0], self.speeds[-1]
        cols = []
        for row in table:
            v = np.interp(np.clip(w, lo, hi), self.speeds, row)
            v = np.where(w < lo, row[0] * w / lo, v)
            v = np.where(w > hi, row[-1] * w / hi, v)
            cols.append(v)
        cols = np.array(cols)                     # (k, n)
        out = np.empty_like(w)
        for n in range(w.size):
            out.flat[n] = np.interp(a.flat[n], self.alphas, cols[:, n])
        return out

    def growth_along(self, phi_dot, alpha) -> np.ndarray:
        """Predicted whirl growth [1/s] at each ``(phi_dot, alpha)`` sample (negative ``phi_dot``:
        the reversed screw's rate; NaN where the table has none)."""
        phi_dot, alpha = np.atleast_1d(np.asarray(phi_dot, float)), np.atleast_1d(np.asarray(alpha, float))
        fwd = self._interp(self.growth, np.abs(phi_dot), np.abs(alpha))
        rev = self._interp(self.reverse, np.abs(phi_dot), np.abs(alpha))
        backwards = (phi_dot < 0) != (alpha < 0)     # the leading ring is the stator's
        return np.where(backwards, rev, fwd)

    def budget(self, alpha_lo: float, alpha_hi: float) -> float:
        """The fewest whirl e-folds (``s * t_fail``) after which a hold of this slice left the wall through
        the whirl (cause ``unstable``), over the grid's ``alpha`` nearest to ``[alpha_lo, alpha_hi]``; inf
        if none in that range did."""
        i0 = int(np.argmin(np.abs(self.alphas - alpha_lo)))
        i1 = int(np.argmin(np.abs(self.alphas - alpha_hi)))
        sel = slice(min(i0, i1), max(i0, i1) + 1)
        ef = np.where(self.whirl[sel], self.growth[sel] * self.t_wall[sel], np.inf)
        return float(np.min(ef)) if ef.size else math.inf

    def hold_at(self, speed: float, alpha: float) -> tuple[float, float, bool, float]:
        """The tabled hold at the grid speed at or above ``|speed|`` (the highest if beyond) and the
        nearest ``alpha``: ``(speed, alpha, on the wall, time on the wall [s])``."""
        j = min(int(np.searchsorted(self.speeds, abs(speed) - 1e-9)), len(self.speeds) - 1)
        i = int(np.argmin(np.abs(self.alphas - abs(alpha))))
        return float(self.speeds[j]), float(self.alphas[i]), bool(self.on_wall[i, j]), float(self.t_wall[i, j])


def place(rows, params: str, inclination: float, t, phi_dot, alpha) -> dict:
    """Where a path ``(t, phi_dot(t), alpha(t))`` of ``params`` in a pipe of ``inclination`` [rad] sits
    (module docstring): ``pipe`` (the slice's), ``duration`` [s], ``speed_max`` [rad/s] (of
    ``|phi_dot|``), ``alpha_min``, ``alpha_max`` [rad], ``efolds`` (``N``), ``budget``, ``margin`` (e-folds),
    ``inside`` and the tabled hold at the peak speed (``hold``: its speed, alpha, on the wall, time)."""
    sl = EnvelopeSlice.from_rows(rows, params, inclination)
    t, w, a = (np.asarray(v, float) for v in (t, phi_dot, alpha))
    ok = np.isfinite(t) & np.isfinite(w) & np.isfinite(a)
    t, w, a = t[ok], w[ok], a[ok]
    if t.size < 2:
        raise ValueError(f"a path needs at least 2 finite samples, got {t.size}")
    s = sl.growth_along(w, a)
    efolds = float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(t)))
    budget = sl.budget(float(np.min(np.abs(a))), float(np.max(np.abs(a))))
    k = int(np.argmax(np.abs(w)))
    return {"params": params, "pipe": sl.pipe, "inclination": sl.inclination, "duration": float(t[-1] - t[0]),
            "speed_max": float(abs(w[k])), "alpha_min": float(np.min(a)), "alpha_max": float(np.max(a)),
            "efolds": efolds, "budget": budget, "margin": budget - efolds, "inside": bool(efolds < budget),
            "hold": sl.hold_at(w[k], a[k])}


def place_result(rows, res) -> dict | None:
    """:func:`place` of a recorded run from its manifest (table and pipe) and its ``x``; None for a run
    whose table the envelope does not hold. Adds ``stator_offset_max`` [m] where recorded."""
    run = res.manifest.get("run") or {}
    params = run.get("params")
    pipe = run.get("pipe") or {}
    inc = pipe.get("inclination") if isinstance(pipe, dict) else None
    if inc is None:
        inc = ((res.manifest.get("plant") or {}).get("pipe") or {}).get("inclination")
    if not params or inc is None or len(res.t) < 2 or not any(r["params"] == params for r in rows):
        return None
    out = place(rows, params, float(inc), res.t, res.x[:, 1], res.x[:, 2])
    off = res.channels.get("stator_offset")
    out["stator_offset_max"] = float(np.nanmax(np.abs(off))) if off is not None and len(off) else math.nan
    return out
