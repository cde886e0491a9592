"""Reference trajectories ``phi_d(t)``, ``alpha_d(t)`` with exact first and second derivatives.

A reference answers :meth:`Reference.sample` with an array of shape ``t.shape + (6,)``::

    (phi_d, phi_d', phi_d'', alpha_d, alpha_d', alpha_d'')   [rad, rad/s, rad/s^2]

Available references:

* ``eq50`` -- Eqs. 50-51: ``phi_d = 0.35 t^2``, ``alpha_d = 0.1 t^2`` (reaches pi/2 at t = 3.963 s).
* ``eq61`` -- Eq. 61 (the ADAMS study): ``phi_d = -0.1 t^4 + 0.48 t^3 - 0.25 t^2 + 0.05 t - 0.002``,
  ``alpha_d = 0.06 t^2 - 0.01 t + 0.09``.
* :class:`PolynomialReference` -- user polynomial coefficients, **highest power first** (the
  order of ``numpy.polyval`` and MATLAB's ``polyval``, and the order in which the paper prints
  Eqs. 50, 51 and 61). Derivatives are the derivative polynomials: exact.
* :class:`SplineReference` -- a CSV file of samples ``t,phi,alpha``, interpolated by a **cubic
  spline** (``scipy.interpolate.CubicSpline``, not-a-knot end conditions). Its first and second
  derivatives are the exact derivatives of that spline (C2: ``alpha_d''`` is continuous and
  piecewise linear); a cubic polynomial sampled at 4 or more points is reproduced exactly.

Every reference is checked against the singular margin over the horizon with
:meth:`Reference.check_horizon`: ``|alpha_d| >= margin`` anywhere in ``[0, t_end]`` is refused with
a :class:`~pipesim.errors.ReferenceError_` naming the first time it happens. The default margin is
:data:`DEFAULT_ALPHA_MARGIN` = 1.4 rad (80.2 deg, ``tan`` = 5.8): at pi/2 the screw is singular
and the rotor's effective inertia ``M R^2 tan^2(alpha)`` diverges.
"""

from __future__ import annotations

import math
import os
from abc import ABC, abstractmethod
from pathlib import Path

import numpy as np

from pipesim.checks import check_array, check_str, found
from pipesim.errors import ReferenceError_
from pipesim.inputfiles import read_csv_columns
from pipesim.registry import Entry, Registry

__all__ = [
    "Reference", "PolynomialReference", "SplineReference", "eq50_reference", "eq61_reference",
    "make_reference", "REFERENCES", "REFERENCE_NAMES", "DEFAULT_ALPHA_MARGIN",
]

#: Default singular margin on ``|alpha_d|`` [rad] (pi/2 is the screw's singularity).
DEFAULT_ALPHA_MARGIN = 1.4


class Reference(ABC):
    """A reference trajectory of ``(phi, alpha)``; see the module docstring."""

    name: str = "abstract"

    @abstractmethod
    def sample(self, t: np.ndarray | float) -> np.ndarray:
        """``(phi, phi', phi'', alpha, alpha', alpha'')`` at times ``t`` [s]; shape ``t.shape + (6,)``."""

    def alpha(self, t: np.ndarray | float) -> np.ndarray:
        """``alpha_d(t)`` [rad], shape ``t.shape``."""
        return self.sample(t)[..., 3]

    def describe(self) -> dict:
        """Definition of the reference, for manifests."""
        return {"name": self.name}

    def first_crossing(self, t_end: float, margin: float = DEFAULT_ALPHA_MARGIN) -> float | None:
        """First time in ``[0, t_end]`` at which ``|alpha_d| >= margin`` [s], or None.

        Generic version: a dense scan (1 ms or finer, at least 4001 points) and bisection to 1e-9 s
        between the two samples that bracket the first crossing.
        """
        n = max(4001, int(math.ceil(t_end / 1e-3)) + 1)
        ts = np.linspace(0.0, t_end, n)
        over = np.abs(self.alpha(ts)) >= margin
        if not over.any():
            return None
        k = int(np.argmax(over))
        if k == 0:
            return 0.0
        lo, hi = float(ts[k - 1]), float(ts[k])
        while hi - lo > 1e-9:
            mid = 0.5 * (lo + hi)
            if abs(float(self.alpha(mid))) >= margin:
                hi = mid
            else:
                lo = mid
        return hi

    def check_horizon(self, t_end: float, *, margin: float = DEFAULT_ALPHA_MARGIN) -> None:
        """Refuse the reference if ``|alpha_d|`` reaches ``margin`` [rad] within ``[0, t_end]`` [s]."""
        if not (math.isfinite(t_end) and t_end > 0):
            raise ReferenceError_(f"t_end must be a finite time > 0 s, got {t_end!r}")
        if not (0 < margin <= math.pi / 2):
            raise ReferenceError_(f"alpha margin must lie in (0, pi/2] rad, got {margin!r}")
        tc = self.first_crossing(t_end, margin)
        if tc is not None:
            raise ReferenceError_(
                f"reference {self.name!r} reaches |alpha| >= {margin:g} rad (singular margin; the "
                f"screw is singular at pi/2) at t = {tc:.3f} s, within the horizon t_end = "
                f"{t_end:g} s; shorten the horizon or change the reference"
            )


def _horner(c: tuple[float, ...], t: float) -> float:
    acc = 0.0
    for ci in c:
        acc = acc * t + ci
    return acc


class PolynomialReference(Reference):
    """Polynomial reference; coefficients highest power first, e.g. ``phi=(0.35, 0, 0)`` is 0.35 t^2.

    Parameters
    ----------
    phi, alpha : sequence of float
        Coefficients of ``phi_d(t)`` [rad] and ``alpha_d(t)`` [rad], highest power first.
    name : str
        Label for manifests.
    """

    def __init__(self, phi, alpha, *, name: str = "polynomial"):
        self.name = check_str(name, "PolynomialReference(name=...)")
        polys = []
        for key, c in (("phi", phi), ("alpha", alpha)):
            arr = np.atleast_1d(check_array(np.atleast_1d(c) if not isinstance(c, (str, bytes)) else c,
                                            f"PolynomialReference({key}=...)"))
            if arr.ndim != 1 or arr.size == 0:
                raise ReferenceError_(f"{key} coefficients must be a non-empty 1-D sequence, got {c!r}")
            if not np.all(np.isfinite(arr)):
                raise ReferenceError_(f"{key} coefficients must be finite, got {c!r}")
            p0 = np.poly1d(arr)
            polys.append((p0, p0.deriv(1), p0.deriv(2)))
        self._polys = polys
        self.phi_coeffs = tuple(float(v) for v in np.atleast_1d(np.asarray(phi, dtype=float)))
        self.alpha_coeffs = tuple(float(v) for v in np.atleast_1d(np.asarray(alpha, dtype=float)))
        self._scalar = [tuple(tuple(float(v) for v in np.atleast_1d(q.coeffs)) for q in trip) for trip in polys]

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        cols = [q(t) for trip in self._polys for q in trip]
        return np.stack(np.broadcast_arrays(*cols), axis=-1)

    def sample_scalar(self, t: float) -> tuple[float, ...]:
        """:meth:`sample` for one Python float, as a 6-tuple (no numpy)."""
        return tuple(_horner(c, t) for trip in self._scalar for c in trip)

    def first_crossing(self, t_end, margin=DEFAULT_ALPHA_MARGIN):
        """Exact first crossing: real roots of ``alpha_d(t) -+ margin`` in ``[0, t_end]``."""
        pa = self._polys[1][0]
        if abs(pa(0.0)) >= margin:
            return 0.0
        cands = []
        for sign in (1.0, -1.0):
            q = pa - sign * margin
            if q.order == 0:
                continue
            for r in np.atleast_1d(q.roots):
                if abs(r.imag) < 1e-9 and 0.0 <= r.real <= t_end:
                    cands.append(float(r.real))
        return min(cands) if cands else None

    def describe(self):
        return {"name": self.name, "kind": "polynomial", "order": "highest power first",
                "phi": list(self.phi_coeffs), "alpha": list(self.alpha_coeffs)}


def eq50_reference() -> PolynomialReference:
    """Eqs. 50-51: ``phi_d = 0.35 t^2``, ``alpha_d = 0.1 t^2`` (pi/2 at t = sqrt(5 pi) = 3.963 s)."""
    return PolynomialReference((0.35, 0.0, 0.0), (0.1, 0.0, 0.0), name="eq50")


def eq61_reference() -> PolynomialReference:
    """Eq. 61 (the ADAMS study)."""
    return PolynomialReference((-0.1, 0.48, -0.25, 0.05, -0.002), (0.06, -0.01, 0.09), name="eq61")


class SplineReference(Reference):
    """Cubic-spline reference through samples ``(t, phi, alpha)``; see the module docstring.

    Parameters
    ----------
    t, phi, alpha : array_like, shape (n,)
        Strictly increasing times [s] (n >= 4) and the reference angles [rad] there.
    name : str
        Label for manifests (the file name when loaded by :meth:`from_csv`).

    Outside ``[t[0], t[-1]]`` the reference is refused by :meth:`check_horizon`.
    """

    def __init__(self, t, phi, alpha, *, name: str = "spline"):
        from scipy.interpolate import CubicSpline

        self.name = check_str(name, "SplineReference(name=...)")
        t = np.ascontiguousarray(check_array(t, "SplineReference(t=...)"))
        phi = np.ascontiguousarray(check_array(phi, "SplineReference(phi=...)"))
        alpha = np.ascontiguousarray(check_array(alpha, "SplineReference(alpha=...)"))
        if t.ndim != 1 or t.shape != phi.shape or t.shape != alpha.shape:
            raise ReferenceError_(
                f"reference samples t, phi, alpha must be 1-D of equal length, got shapes "
                f"{t.shape}, {phi.shape}, {alpha.shape}"
            )
        if t.size < 4:
            raise ReferenceError_(f"reference {name!r}: a sampled reference needs at least 4 samples, got {t.size}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(phi)) and np.all(np.isfinite(alpha))):
            raise ReferenceError_(f"reference {name!r} contains non-finite values")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0))
            raise ReferenceError_(
                f"reference {name!r}: times must be strictly increasing, got t[{k}] = {t[k]} "
                f"followed by t[{k + 1}] = {t[k + 1]}"
            )
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self._n = t.size
        with np.errstate(all="ignore"):      # an overflow is refused below, in one line
            self._splines = [CubicSpline(t, y, bc_type="not-a-knot") for y in (phi, alpha)]
        if not all(np.all(np.isfinite(sp.c)) for sp in self._splines):
            k = int(np.argmin(np.diff(t)))
            raise ReferenceError_(
                f"reference {name!r}: its cubic spline overflows (samples t[{k}] = {t[k]:g} and t[{k + 1}] = "
                f"{t[k + 1]:g} s are {t[k + 1] - t[k]:g} s apart for values up to {max(np.abs(phi).max(), np.abs(alpha).max()):g}); "
                "expected samples at least a few microseconds apart")
        self._d = [(s, s.derivative(1), s.derivative(2)) for s in self._splines]

    @classmethod
    def from_csv(cls, path: str | Path) -> "SplineReference":
        """Load ``t,phi,alpha`` samples from a CSV file with that header (extra columns ignored)."""
        path = Path(path)
        if not os.path.lexists(path):
            raise ReferenceError_(f"reference must be eq50, eq61 or a CSV file, got {str(path)!r} (no such file)")
        cols = read_csv_columns(path, ("t", "phi", "alpha"), what="reference file", error=ReferenceError_)
        return cls(cols["t"], cols["phi"], cols["alpha"], name=path.name)

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        cols = [f(t) for trip in self._d for f in trip]
        return np.stack(cols, axis=-1)

    def check_horizon(self, t_end, *, margin=DEFAULT_ALPHA_MARGIN):
        if self.t0 > 0.0 or t_end > self.t1 + 1e-12:
            raise ReferenceError_(
                f"reference {self.name!r} covers t in [{self.t0:g}, {self.t1:g}] s, which does not "
                f"contain the horizon [0, {t_end:g}] s"
            )
        super().check_horizon(t_end, margin=margin)

    def describe(self):
        return {"name": self.name, "kind": "cubic spline (not-a-knot)", "n_samples": self._n,
                "t_range": [self.t0, self.t1]}


#: Named references (a CSV file of ``t,phi,alpha`` samples is the other spelling of a reference).
REFERENCES = Registry.of("reference", [
    Entry("eq50", eq50_reference, "Eqs. 50-51: phi_d = 0.35 t^2, alpha_d = 0.1 t^2 (the MATLAB study's)"),
    Entry("eq61", eq61_reference, "Eq. 61: the ADAMS study's polynomials"),
])
REFERENCE_NAMES = REFERENCES.names


def make_reference(spec: str | Path) -> Reference:
    """Reference by name (:data:`REFERENCES`: ``eq50``, ``eq61``) or from a CSV file of ``t,phi,alpha`` samples."""
    if not isinstance(spec, (str, Path)):
        raise ReferenceError_(f"reference must be one of {', '.join(REFERENCES.names)} or a CSV file, got {found(spec)}")
    s = str(spec)
    if s in REFERENCES:
        return REFERENCES.get(s).factory()
    if s.lower().endswith(".csv") or os.path.lexists(s):
        return SplineReference.from_csv(s)
    raise ReferenceError_(f"reference must be one of {', '.join(REFERENCES.names)} or a CSV file, got {s!r}")
