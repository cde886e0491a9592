"""Growth rate measured in a MuJoCo run started near steady screw motion.

The held plant (:class:`~pipesim.stability.held.HeldScrew`) is brought to steady motion, the
stator is shifted sideways by ``offset`` (the legs take it up), and the run goes on with speed
and steering held. The transverse amplitude

    a(t) = sqrt(x^2 + y^2 + (L theta_x)^2 + (L theta_y)^2)

(stator offset ``x, y`` [m], tilt ``theta`` [rad], ``L`` the ring spacing) is sampled every
millisecond; the growth rate is the least-squares slope of ``log a`` over the window that starts
after ``skip`` seconds (the stable modes the kick also excites have died down by then) and ends
at ``t_end`` or when ``a`` first exceeds ``a_max`` (still linear), whichever comes first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipesim.params import RobotParams
from pipesim.stability.held import HeldScrew, OperatingPoint

__all__ = ["GrowthMeasurement", "measure_growth"]


@dataclass
class GrowthMeasurement:
    """``rate`` [1/s] fitted over ``window`` [s]; ``t``, ``amplitude`` the sampled series [s], [m];
    ``residual`` the RMS of the fit in ``log a`` (small for a single dominant mode)."""

    rate: float
    window: tuple
    t: np.ndarray
    amplitude: np.ndarray
    residual: float


def measure_growth(params: RobotParams, point: OperatingPoint, *, offset: float = 1e-6, t_end: float | None = None,
                   skip: float | None = None, a_max: float = 2e-4, settle: float = 0.3, sample_dt: float = 1e-3,
                   **held_options) -> GrowthMeasurement:
    """Run the held plant from steady motion with a stator offset ``offset`` [m]; fit the growth
    rate of the transverse amplitude (module docstring). Returns a :class:`GrowthMeasurement`.

    Defaults scale with the speed, as the rates do (they are nearly proportional to it):
    ``skip = 6 / omega`` (clipped to 0.1-1.5 s; the next mode is about ``0.65 omega`` 1/s slower,
    so it has lost a factor e^-4 by then) and ``t_end = skip + 20 / omega`` (at most 6 s).
    """
    w = point.omega
    if skip is None:
        skip = min(max(6.0 / w, 0.1), 1.5)
    if t_end is None:
        t_end = min(skip + 20.0 / w, 6.0)
    held = HeldScrew(params, point, **held_options)
    held.start(settle)
    q, v, w, t0 = held.get_state()
    q[held.idx.stator_qpos] += offset
    held.set_state(q, v, w, t0)
    L = params.ring_spacing
    n_sample = max(1, int(round(sample_dt / held.dt)))
    ts, amp = [], []
    t_rel = 0.0
    while t_rel < t_end - 1e-12:
        held.advance(n_sample)
        t_rel = held.data.time - t0
        x, y, rx, ry = held.transverse()
        a = float(np.sqrt(x * x + y * y + (L * rx) ** 2 + (L * ry) ** 2))
        ts.append(t_rel)
        amp.append(a)
        if not np.isfinite(a) or (t_rel > skip and a > a_max):
            break
    ts, amp = np.array(ts), np.array(amp)
    sel = (ts >= skip) & np.isfinite(amp) & (amp > 0)
    if sel.sum() < 10:
        raise ValueError(f"growth window too short: {sel.sum()} samples after skip = {skip} s "
                         f"(amplitude reached {amp.max():.3g} m by {ts[-1]:.3f} s)")
    tt, la = ts[sel], np.log(amp[sel])
    coef = np.polyfit(tt, la, 1)
    resid = float(np.sqrt(np.mean((np.polyval(coef, tt) - la) ** 2)))
    return GrowthMeasurement(rate=float(coef[0]), window=(float(tt[0]), float(tt[-1])), t=ts, amplitude=amp,
                             residual=resid)
