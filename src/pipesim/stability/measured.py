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

import math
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


def measure_growth(params: RobotParams, point: OperatingPoint, *, offset: float | None = None,
                   t_end: float | None = None, skip: float | None = None, a_max: float = 2e-4,
                   settle: float | None = None, sample_dt: float = 1e-3, **held_options) -> GrowthMeasurement:
    """Run the held plant from steady motion with a stator offset ``offset`` [m]; fit the growth
    rate of the transverse amplitude (module docstring). Returns a :class:`GrowthMeasurement`.

    Defaults scale with the speed, as the rates do (they are nearly proportional to it):
    ``skip = 6 / omega`` (clipped to 0.1-1.5 s; the next mode is about ``0.65 omega`` 1/s slower,
    so it has lost a factor e^-4 by then), ``t_end = skip + 20 / omega`` (at most 6 s) and
    ``offset = min(1e-6, a_max exp(-1.2 omega skip - 2))`` m, small enough that a whirl growing
    at up to ``1.2 omega`` (``alpha`` 0.8 grows at about ``omega``) is still below ``a_max`` when
    the window opens (and far above the 1e-12 m of the symmetric start).
    """
    w = point.omega
    if skip is None:
        skip = min(max(6.0 / w, 0.1), 1.5)
    if offset is None:
        offset = min(1e-6, a_max * math.exp(-1.2 * w * skip - 2.0))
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


def plant_hold(params: RobotParams, omega: float, alpha: float, *, pipe="horizontal", gravity: bool = False,
               t_end: float = 5.0, offset: float = 0.0, settle: float = 0.3, **plant_options) -> dict:
    """The MuJoCo plant's own closed loop holding ``omega`` [rad/s] and ``alpha`` [rad] for ``t_end`` s.

    :meth:`MujocoPlant.step` at its control rate with a PI speed loop on the corrected model,
    ``T_m = h_phi + m_phi (50 e + 600 int e)``, ``e = omega - phi_dot``, and the steering hold
    :class:`~pipesim.controllers.steering.SteeringHold` (60 rad/s). After ``settle`` seconds the
    stator is shifted by ``offset`` [m] (0: the run starts on the axis; under gravity from the
    settled sag). Returns ``failure`` (``None`` or ``(time [s] after the offset, cause)``), the
    growth rate fitted to the transverse amplitude as in :func:`measure_growth` (``nan`` if the
    window is too short) and the series ``t``, ``amplitude``.
    """

    from pipesim.controllers.steering import SteeringHold
    from pipesim.errors import SimulationFailure
    from pipesim.plants.mujoco_plant import MujocoPlant

    pl = MujocoPlant(params, pipe=pipe, gravity=gravity, **plant_options)
    cm = pl.analytic
    steer = SteeringHold(cm)
    ref = np.array([0.0, 0.0, 0.0, alpha, 0.0, 0.0])
    pl.reset(np.array([0.0, omega, alpha, 0.0]))
    dt = pl.control_dt
    integ = 0.0
    L = params.ring_spacing
    q0 = None
    ts, amp = [], []
    failure = None
    n_settle, n_total = int(round(settle / dt)), int(round((settle + t_end) / dt))
    try:
        for k in range(n_total):
            if k == n_settle:
                d, ix = pl.data, pl.idx
                d.qpos[ix.stator_qpos] += offset
                pl._stale = True
                pl._place_walls(0.0)
                q0 = d.qpos[ix.stator_qpos: ix.stator_qpos + 7].copy()
            x = pl.state
            e = omega - x[1]
            integ += e * dt
            m_phi, _, h_phi, _ = cm.terms_scalar(x[1], x[2], x[3])
            t_s = steer(pl.t, x, ref)[1]
            pl.step((h_phi + m_phi * (50.0 * e + 600.0 * integ), t_s))
            if q0 is not None:
                q = pl.data.qpos[pl.idx.stator_qpos: pl.idx.stator_qpos + 7]
                dx, dy = q[0] - q0[0] + offset, q[1] - q0[1]
                rx, ry = 2.0 * (q[4] - q0[4]), 2.0 * (q[5] - q0[5])
                ts.append((k - n_settle + 1) * dt)
                amp.append(math.sqrt(dx * dx + dy * dy + (L * rx) ** 2 + (L * ry) ** 2))
    except SimulationFailure as exc:
        failure = (float(exc.time) - settle, exc.cause)
    ts, amp = np.array(ts), np.array(amp)
    skip = min(max(6.0 / omega, 0.1), 1.5)
    sel = (ts >= skip) & (amp > 0) & (amp < 2e-4)
    rate = float(np.polyfit(ts[sel], np.log(amp[sel]), 1)[0]) if sel.sum() >= 10 and offset > 0 else float("nan")
    return {"failure": failure, "rate": rate, "t": ts, "amplitude": amp}
