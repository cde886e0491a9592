"""The MuJoCo plant's operating envelope: does a held screw motion stay on the wall for 5 s?

At each operating point (rotor speed ``omega`` [rad/s], ``alpha`` [rad], pipe, gravity on) the
plant and the corrected model run the same loop (a PI speed loop on the corrected model,
``T_m = h_phi + m_phi (50 e + 600 int e)``, ``e = omega - phi_dot``, as
:func:`pipesim.stability.measured.plant_hold` but with ``m_phi``, ``h_phi`` of the steady motion
(held ``alpha``, ``alpha_dot = 0``; :func:`hold_run`), and the steering hold
:class:`~pipesim.controllers.steering.SteeringHold`), started from the same state on the axis.
Recorded: whether MuJoCo ran to the end, else the failure's time and cause (``unstable``,
``slip``, ``lost_wall``, ``diverged``: :mod:`pipesim.plants.mujoco_plant`); where it ran to the
end, the relative RMS differences of ``z`` and ``phi_dot`` against the model; for ``unstable``
the growth rate the plant fitted to its whirl; the growth rate the
rolling model predicts, without creep (``Re kappa(alpha) omega``), with MuJoCo's creep
(:func:`pipesim.stability.analysis.stability`) and for the rotor turning backwards
(:func:`predicted_growth`); CPU seconds of the point. The corrected model's hold runs only where
the plant stayed on the wall (it is there for the comparison). ``scripts/envelope.py`` makes the
shipped table (``docs/envelope.csv``, ``pipesim/data/envelope.csv``); where a run sits in it:
:mod:`pipesim.study.envelope_sites`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from pipesim.controllers.steering import SteeringHold
from pipesim.errors import SimulationFailure
from pipesim.params import RobotParams
from pipesim.plants import make_plant

__all__ = ["hold_run", "envelope_point", "predicted_growth", "pipe_label"]

_KP, _KI = 50.0, 600.0   # the PI speed loop of plant_hold [1/s, 1/s^2]


def hold_run(plant, omega: float, alpha: float, t_end: float) -> dict:
    """Hold ``omega`` and ``alpha`` on ``plant`` for ``t_end`` s from ``(0, omega, alpha, 0)``: the PI
    speed loop with the steady motion's feed-forward (module docstring) and the steering hold.

    Returns ``t`` (n,), ``phi_dot``, ``z`` [m] up to the end or the failure, and ``failure``
    (``None`` or the :class:`~pipesim.errors.SimulationFailure`)."""
    cm = plant.analytic if hasattr(plant, "analytic") else plant.model
    steer = SteeringHold(cm)
    ref = np.array([0.0, 0.0, 0.0, alpha, 0.0, 0.0])
    plant.reset(np.array([0.0, omega, alpha, 0.0]))
    dt = plant.control_dt
    n = int(round(t_end / dt))
    t, phid, z = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    integ = 0.0
    failure = None
    try:
        for k in range(n):
            x = plant.state
            e = omega - x[1]
            integ += e * dt
            # feed-forward of the steady motion (held alpha, alpha_dot = 0): on the measured alpha_dot
            # its h_phi term (~ tan(alpha) sec^2(alpha) phi_dot alpha_dot) turns the steering's start-up
            # jitter into torque spikes at high speed and alpha (11 N m against 1.2 at 40 rad/s,
            # alpha 1.2, horizontal) that slip the wheels within ms; on the measured alpha (alpha_dot = 0)
            # a wheel still unloads at 19 ms there ("lost_wall")
            m_phi, _, h_phi, _ = cm.terms_scalar(x[1], alpha, 0.0)
            plant.step((h_phi + m_phi * (_KP * e + _KI * integ), steer(plant.t, x, ref)[1]))
            xs, zk, _, _ = plant.sample()
            t[k], phid[k], z[k] = plant.t, xs[1], zk
    except SimulationFailure as exc:
        failure = exc
    ok = np.isfinite(t)
    return {"t": t[ok], "phi_dot": phid[ok], "z": z[ok], "failure": failure}


def _rrms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)) / max(np.sqrt(np.mean(b ** 2)), 1e-300))


def pipe_label(pipe) -> str:
    """``horizontal``, ``vertical`` or the inclination in whole degrees (``30 deg``) of ``pipe``
    (a name or an inclination [rad] above the horizontal, :class:`pipesim.pipe.Pipe`)."""
    from pipesim.pipe import Pipe

    p = Pipe.parse(pipe, where="pipe")
    return p.name if p.name in ("horizontal", "vertical") else f"{math.degrees(p.inclination):.0f} deg"


def predicted_growth(params: RobotParams, omega: float, alpha: float, *, creep_prediction: bool = True) -> dict:
    """The rolling model's growth rates [1/s] at ``(omega, alpha)``: ``growth_rolling`` (no creep) and
    ``growth_creep`` (with MuJoCo's creep; NaN when not asked or when the held plant does not settle
    within 0.1 s to read the creep coefficients), ``growth_rolling_reverse`` (the rotor turning
    backwards at ``omega``: ``-min Re`` of the exponents, the reversed screw's growing mode). Neither depends on the pipe's inclination or on
    gravity (the rolling model has no gravity; the creep is read in a horizontal pipe without it),
    so an envelope computes them once per ``(params, omega, alpha)``."""
    from pipesim.stability.analysis import stability

    roll = stability(params, omega, alpha, plant="model")
    out = {"growth_rolling": roll.largest_growth, "growth_creep": math.nan,
           "growth_rolling_reverse": float(-roll.rates.real.min())}
    if creep_prediction:
        try:   # reads MuJoCo's creep coefficients at the steady motion, refused if not reached in 0.1 s
            out["growth_creep"] = stability(params, omega, alpha, plant="model", creep="mujoco").largest_growth
        except ValueError:
            pass
    return out


def envelope_point(params: RobotParams, omega: float, alpha: float, pipe, *, t_end: float = 5.0,
                   creep_prediction: bool = True, prediction: dict | None = None) -> dict:
    """One operating point of the envelope (module docstring), gravity on. ``pipe``: a name or an
    inclination [rad]; ``prediction``: the :func:`predicted_growth` of the point if already known
    (its cost is then not in ``cpu``)."""
    from pipesim.pipe import Pipe

    c0 = time.process_time()
    inclination = Pipe.parse(pipe, where="pipe").inclination
    plant = make_plant("mujoco", params, pipe=pipe, gravity=True)
    mj = hold_run(plant, omega, alpha, t_end)
    c_mj = time.process_time() - c0
    fail = mj["failure"]
    row = {"params": params.name, "pipe": pipe_label(pipe), "inclination": inclination,
           "omega": omega, "alpha": alpha, "t_end": t_end,
           "on_wall": fail is None, "failure_time": np.nan if fail is None else float(fail.time),
           "cause": "" if fail is None else fail.cause, "message": "" if fail is None else str(fail),
           "growth_measured": float(plant.whirl_growth), "z_rrms": np.nan, "phi_dot_rrms": np.nan,
           "steps": int(round(float(plant.t) / plant.timestep))}
    if fail is None:   # the corrected model under the same loop (only where the plant stayed on the wall)
        an = hold_run(make_plant("analytic", params, pipe=pipe, gravity=True), omega, alpha, t_end)
        n = min(len(mj["t"]), len(an["t"]))
        row["z_rrms"] = _rrms(mj["z"][:n], an["z"][:n])
        row["phi_dot_rrms"] = _rrms(mj["phi_dot"][:n], an["phi_dot"][:n])
    row["cpu_runs"] = time.process_time() - c0    # both holds and the comparison
    row["cpu_mujoco"] = c_mj                       # the MuJoCo hold alone
    if prediction is None:
        prediction = predicted_growth(params, omega, alpha, creep_prediction=creep_prediction)
    row.update(prediction)
    row["cpu"] = time.process_time() - c0
    return row
