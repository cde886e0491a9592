"""The pitch planner: a reference ``(phi_d(t), alpha_d(t))`` that steers every rotor wheel around
the pipe's deposits, fastest to the goal.

Formulation (see :mod:`pipesim.planning.geometry` for the wall plane and the clearance):

1. **Stator lines.** The stator wheels roll on fixed lines ``theta = 2 pi k / 3`` from ``z_start``
   to ``z_goal``: a deposit closer than the clearance to one cannot be avoided by steering and is
   refused by name (``stator="refuse"``), or listed in the plan's ``climbs`` (``stator="climb"``:
   the legs must climb it; its height is checked against the leg travel).
2. **Corridor search** (:mod:`pipesim.planning.search`): dynamic programming over the axial
   stations of the rotor ring and its angle on the strip ``theta mod 2 pi / 3`` (the three rotor
   wheels see each deposit once per 120 degrees), with obstacles inflated by the clearance plus a
   discretisation margin. Each move is a pitch ``alpha`` in ``[alpha_min, alpha_max]``; the pitch
   changes by at most what ``alpha_rate_max`` allows at the cruising speed; the cost is the time at
   cruising speed, ``v(alpha) = min(rho tan(alpha) phi_rate_max, z_rate_max)``.
3. **Smoothing.** The lattice path ``phi(z)`` is replaced by a quintic smoothing spline (so that
   ``alpha(z) = atan(1 / (rho phi'(z)))`` is C2 with its derivatives exact), within a stated
   fraction of the inflation margin of the lattice path.
4. **Timing** (:mod:`pipesim.planning.timing`): the fastest rest-to-rest motion along the path
   under ``|phi_dot| <= phi_rate_max``, ``|phi_ddot| <= phi_acc_max``, ``|alpha_dot| <=
   alpha_rate_max``, ``|alpha_ddot| <= alpha_acc_max`` (each planned at ``safety`` times its bound)
   and optionally ``|z_dot| <= z_rate_max``; then a hold at the goal.
5. **The reference**: samples every ``sample_dt`` of ``phi(t)``, ``alpha(t)`` through one cubic
   spline (:class:`PlannedReference`, a :class:`~pipesim.references.SplineReference`: the same
   object the CSV reader builds from the file :meth:`PlannedReference.write_csv` writes, so the
   planned reference and ``pipesim run --reference ref.csv`` are one spline).
6. **Independent check** (:func:`pipesim.planning.check.check_reference`): the returned reference,
   sampled densely, Eq. 1 integrated numerically, every wheel's clearance measured, the bounds
   measured. A plan whose check fails is retried with a larger margin, then refused with the numbers.

The cost minimised is the time to goal (at cruise in the search, exactly along the chosen path in
the timing).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pipesim.errors import ConfigError, PipesimError
from pipesim.params import RobotParams
from pipesim.pipe import Pipe
from pipesim.planning.check import ReferenceCheck, check_reference
from pipesim.planning.geometry import N_WHEELS, WheelLayout, clearance, wheel_reach
from pipesim.planning.search import Lattice, search_corridor
from pipesim.planning.timing import time_optimal_profile
from pipesim.references import SplineReference

__all__ = ["plan_pitch", "fixed_pitch_reference", "PlannedReference", "PlanInfeasible", "PLAN_DEFAULTS",
           "describe_deposit"]

#: Defaults of :func:`plan_pitch`'s bounds and resolution (SI, rad).
#: Longest distance [m] a plan may cover: its paths are sampled every 0.25 mm (a longer one is a
#: mistyped goal, whose samples would not fit in memory: 1e9 m is 4e12 samples).
MAX_PLAN_DISTANCE = 100.0
#: Longest reference [s] a plan may write, time to goal and hold: 2,000,000 control intervals of
#: 1 ms, the run-size limit of ``pipesim run`` (a longer one is a mistyped bound or hold, whose
#: samples would not fit in memory: hold 1e9 s is 2e11 samples).
MAX_REFERENCE_DURATION = 2000.0

PLAN_DEFAULTS = {
    "clearance": 0.003, "alpha_min": 0.15, "alpha_max": 1.0, "alpha_rate_max": 1.5, "alpha_acc_max": 6.0,
    "phi_rate_max": 4.0, "phi_acc_max": 6.0, "z_rate_max": None, "phi_start": 0.0, "hold": 0.5,
    "dz": 0.004, "dtheta": 0.002, "dalpha": 0.01, "safety": 0.8, "sample_dt": 0.005, "stator": "refuse",
}


class PlanInfeasible(PipesimError):
    """No reference exists under the bounds; ``blocking`` lists the deposit indices that block and
    ``reason`` says why (``stator_line``, ``start``, ``corridor``, ``check``)."""

    def __init__(self, message: str, *, blocking: list[int], reason: str):
        super().__init__(message)
        self.blocking = list(blocking)
        self.reason = reason


def describe_deposit(pipe: Pipe, i: int) -> str:
    """``deposit 3 (z 0.25 m, angle 1.2 rad, height 3 mm)``."""
    d = pipe.deposits[i]
    return f"deposit {i} (z {d.z:g} m, angle {d.angle:g} rad, height {1e3 * d.height:g} mm)"


class PlannedReference(SplineReference):
    """A planned reference: the cubic spline through the plan's samples, with the plan.

    ``plan``: dict of the request and the outcome (bounds, duration, cost, the independent
    check's minimum clearance and peaks); ``check``: the :class:`ReferenceCheck`;
    ``samples``: ``(t, phi, alpha, z)`` arrays the spline passes through; ``path``: the planned
    stations ``(z, phi, alpha)`` before timing; ``lattice_path``: the search's ``(z, phi)``.
    """

    def __init__(self, t, phi, alpha, z, *, plan: dict, path: tuple, lattice_path: tuple, name: str = "planned"):
        super().__init__(t, phi, alpha, name=name)
        self.samples = (np.asarray(t), np.asarray(phi), np.asarray(alpha), np.asarray(z))
        self.plan = plan
        self.path = path
        self.lattice_path = lattice_path
        self.check: ReferenceCheck | None = None

    @property
    def duration(self) -> float:
        """Time to the goal [s] (the hold follows)."""
        return float(self.plan["time_to_goal"])

    def describe(self):
        d = super().describe()
        d.update({"kind": "planned pitch (cubic spline, not-a-knot)", "plan": self.plan})
        return d

    def write_csv(self, path: str | Path) -> Path:
        """Write ``t,phi,alpha,z`` (every float exact: ``repr``) -- the file
        :meth:`SplineReference.from_csv` reads back into the same spline."""
        path = Path(path)
        t, phi, alpha, z = self.samples
        lines = ["t,phi,alpha,z"] + [f"{a!r},{b!r},{c!r},{d!r}" for a, b, c, d in
                                      zip(t.tolist(), phi.tolist(), alpha.tolist(), z.tolist())]
        from pipesim.results.store import write_file_atomic

        return write_file_atomic(path, ("\n".join(lines) + "\n").encode())


def _plannable(pipe: Pipe, func: str) -> Pipe:
    """``pipe``, refused if it has a radius profile: the wheel paths and Eq. 1 of the plan use one radius."""
    pipe.refuse_features(f"{func}(pipe=...): the planner", "a pipe of one radius (its wheel paths and Eq. 1 use it)",
                         allowed=("deposits", "weld_beads", "friction_zones"))
    return pipe


def _check_params(params, func: str) -> None:
    if not isinstance(params, RobotParams):
        raise ConfigError(f"{func}(params=...) must be a RobotParams (load_params('table3')), got {params!r} "
                          f"({type(params).__name__})")


def _check_distance(func: str, z0: float, z1: float) -> None:
    if abs(z1 - z0) > MAX_PLAN_DISTANCE:
        raise ConfigError(f"{func}: z_goal - z_start must be at most {MAX_PLAN_DISTANCE:g} m, got {z1 - z0:g} m "
                          f"(from {z0:g} to {z1:g} m)")


def _num(name, v, *, positive=False, allow_none=False, lo=None, hi=None, func="plan_pitch"):
    if v is None and allow_none:
        return None
    ok = not isinstance(v, bool) and isinstance(v, numbers.Real) and math.isfinite(v)
    if ok and positive:
        ok = v > 0
    if ok and lo is not None:
        ok = v >= lo
    if ok and hi is not None:
        ok = v <= hi
    if not ok:
        low = "(0" if positive else (f"[{lo:g}" if lo is not None else None)
        if low is not None and hi is not None:
            rng = f" in {low}, {hi:g}]"
        elif low is not None:
            rng = " > 0" if positive else f" >= {lo:g}"
        else:
            rng = f" <= {hi:g}" if hi is not None else ""
        raise ConfigError(f"{func}({name}=...) must be a finite number{rng}, got {v!r}")
    return float(v)


def _stator_blocks(layout, pipe, z_lo, z_hi, need):
    """Deposits within ``need`` of a stator wheel's line over ``[z_lo, z_hi]``: [(index, clearance, wheel)]."""
    if not pipe.deposits:
        return []
    zs = np.arange(z_lo, z_hi + 2.5e-4, 2.5e-4)
    zz, th = layout.stator_paths(zs)
    c = clearance(pipe.deposits, zz, th, layout.radius, layout.stator_wheel_radius)   # (D, n, 3)
    out = []
    for d in range(len(pipe.deposits)):
        k = int(np.unravel_index(int(np.argmin(c[d])), c[d].shape)[1])
        cm = float(c[d].min())
        if cm < need:
            out.append((d, cm, k))
    return out


def _free_grid(layout, pipe, z_robot, bins, dtheta, need, skip):
    """(N+1, M) bool: the rotor ring free at station i and reduced bin j (every wheel >= need)."""
    free = np.ones((z_robot.size, bins), dtype=bool)
    theta = np.arange(bins) * dtheta
    zw = z_robot + layout.ring_spacing
    for d, dep in enumerate(pipe.deposits):
        if d in skip:
            continue
        reach = wheel_reach(layout.wheel_radius, dep.height)
        window = 0.5 * dep.length + reach + need + 1e-9
        rows = np.nonzero(np.abs(zw - dep.z) <= window)[0]
        if rows.size == 0:
            continue
        zz = np.repeat(zw[rows][:, None, None], bins, axis=1).repeat(N_WHEELS, axis=2)
        th = theta[None, :, None] + layout.offsets[None, None, :]
        th = np.broadcast_to(th, zz.shape)
        c = clearance([dep], zz, th, layout.radius, layout.wheel_radius)[0]   # (rows, M, 3)
        free[rows] &= (c >= need).all(axis=2)
    return free


def _smooth_path(s, theta, tol):
    """Quintic smoothing spline through the lattice path, within ``tol`` [rad] of it (or the
    interpolating spline); returns the spline."""
    from scipy.interpolate import UnivariateSpline

    n = s.size
    best = None
    for frac in (0.35, 0.2, 0.1, 0.05, 0.02, 0.0):
        sm = n * (frac * tol) ** 2
        spl = UnivariateSpline(s, theta, k=5, s=sm)
        dev = float(np.max(np.abs(spl(s) - theta)))
        if dev <= tol:
            return spl, dev
        best = (spl, dev)
    return best


def _alpha_of(spl, s, rho, sign):
    """alpha(s) and its s-derivatives from phi(s) = spl: alpha = sign atan(1 / (rho phi'))."""
    p, dp, ddp = spl.derivative(1)(s), spl.derivative(2)(s), spl.derivative(3)(s)
    u = 1.0 / (rho * p)
    du = -dp / (rho * p * p)
    ddu = -ddp / (rho * p * p) + 2.0 * dp * dp / (rho * p ** 3)
    w = 1.0 + u * u
    a = np.arctan(u)
    a1 = du / w
    a2 = (ddu * w - 2.0 * u * du * du) / (w * w)
    return sign * a, sign * a1, sign * a2, p, dp


def _position_at(tq, t, s, v):
    """Path position at times ``tq`` of the motion through ``(t, s, v)`` with a constant
    acceleration on each segment (exact for the timing's profile)."""
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, t.size - 2)
    tau = tq - t[i]
    acc = (v[i + 1] ** 2 - v[i] ** 2) / (2.0 * (s[i + 1] - s[i]))
    return np.minimum(s[i] + v[i] * tau + 0.5 * acc * tau * tau, s[-1])


def _timed_reference(spl, s_f, al, p, dp, al1, al2, z0, sign, dist, bounds, hold, sdt, plan, *, lattice_path):
    """The fastest rest-to-rest timing along the path ``phi = spl(s)``, ``alpha = al`` (on the
    stations ``s_f``), sampled every ``sdt``, a ``hold`` at the goal: the :class:`PlannedReference`."""
    v, t = time_optimal_profile(s_f, p, dp, al1, al2, **bounds)
    T = float(t[-1])
    if not T + hold <= MAX_REFERENCE_DURATION:
        func = "fixed_pitch_reference" if "alpha_fixed" in plan else "plan_pitch"
        raise ConfigError(f"{func}: the reference would last {T + hold:.4g} s ({T:.4g} s to the goal, {hold:g} s "
                          f"hold), beyond {MAX_REFERENCE_DURATION:g} s (the run-size limit of pipesim run at its "
                          f"default control interval); raise the rate and acceleration bounds or shorten the hold")
    nt = max(int(math.ceil(T / sdt)), 8)
    tk = np.linspace(0.0, T, nt + 1)
    sk = _position_at(tk, t, s_f, v)
    phik = spl(sk)
    alk = np.interp(sk, s_f, al)
    if hold > 0:
        nh = max(int(math.ceil(hold / sdt)), 4)
        th = T + np.linspace(0.0, hold, nh + 1)[1:]
        tk = np.concatenate([tk, th])
        phik = np.concatenate([phik, np.full(nh, phik[-1])])
        alk = np.concatenate([alk, np.full(nh, alk[-1])])
        sk = np.concatenate([sk, np.full(nh, dist)])
    plan["time_to_goal"] = T
    return PlannedReference(tk, phik, alk, z0 + sign * sk, plan=plan, path=(z0 + sign * s_f, spl(s_f), al),
                            lattice_path=lattice_path)


def fixed_pitch_reference(params: RobotParams, pipe, z_start: float, z_goal: float, alpha: float,
                          **options: Any) -> PlannedReference:
    """The "traditional" screw robot's reference: ``alpha`` held constant, ``phi`` timed as fast as the
    bounds allow from rest to rest (the same timing, sampling and checks as :func:`plan_pitch`,
    no avoidance). Options: those of :data:`PLAN_DEFAULTS` that apply (``phi_rate_max``,
    ``phi_acc_max``, ``z_rate_max``, ``phi_start``, ``hold``, ``safety``, ``sample_dt``)."""
    from scipy.interpolate import UnivariateSpline

    keys = ("phi_rate_max", "phi_acc_max", "z_rate_max", "phi_start", "hold", "safety", "sample_dt")
    unknown = sorted(set(options) - set(keys))
    if unknown:
        raise ConfigError(f"fixed_pitch_reference: unknown option(s) {', '.join(unknown)}; options are: {', '.join(keys)}")
    o = {**{k: PLAN_DEFAULTS[k] for k in keys}, **options}
    _check_params(params, "fixed_pitch_reference")
    pipe = _plannable(Pipe.parse(pipe, where="fixed_pitch_reference(pipe=...)"), "fixed_pitch_reference")
    f = "fixed_pitch_reference"
    z0, z1 = _num("z_start", z_start, func=f), _num("z_goal", z_goal, func=f)
    a = _num("alpha", alpha, positive=True, hi=1.4, func=f)
    if z0 == z1:
        raise ConfigError(f"fixed_pitch_reference: z_goal must differ from z_start, got both {z0:g} m")
    _check_distance("fixed_pitch_reference", z0, z1)
    layout = WheelLayout.of(params, pipe, where="fixed_pitch_reference")
    rho, sign, dist = layout.radius, (1.0 if z1 > z0 else -1.0), abs(z1 - z0)
    safety = _num("safety", o["safety"], positive=True, hi=1.0, func=f)
    phi0 = _num("phi_start", o["phi_start"], func=f)
    s_f = np.linspace(0.0, dist, max(int(math.ceil(dist / 2.5e-4)), 50) + 1)
    slope = 1.0 / (rho * math.tan(a))
    spl = UnivariateSpline(s_f, phi0 + slope * s_f, k=5, s=0)
    zeros = np.zeros_like(s_f)
    vz = _num("z_rate_max", o["z_rate_max"], positive=True, allow_none=True, func=f)
    bounds = dict(phi_rate_max=_num("phi_rate_max", o["phi_rate_max"], positive=True, func=f) * safety,
                  alpha_rate_max=1.0, alpha_acc_max=1.0,
                  phi_acc_max=_num("phi_acc_max", o["phi_acc_max"], positive=True, func=f) * safety,
                  z_rate_max=None if vz is None else vz * safety)
    plan = {"z_start": z0, "z_goal": z1, "phi_start": phi0, "alpha_fixed": sign * a, "safety": safety,
            "phi_rate_max": o["phi_rate_max"], "phi_acc_max": o["phi_acc_max"], "z_rate_max": vz,
            "hold": _num("hold", o["hold"], lo=0.0, func=f), "cost": "time to goal (pitch fixed)", "climbs": []}
    ref = _timed_reference(spl, s_f, np.full_like(s_f, sign * a), np.full_like(s_f, slope), zeros, zeros, zeros,
                           z0, sign, dist, bounds, plan["hold"], _num("sample_dt", o["sample_dt"], positive=True, func=f),
                           plan, lattice_path=(s_f[:0], s_f[:0]))
    ref.check = check_reference(ref, params, pipe, z_start=z0, t_end=ref.t1)
    plan["check"] = {"rotor_clearance": ref.check.clearance.rotor_minimum(),
                     "stator_clearance": ref.check.clearance.stator_minimum(), "z_end": ref.check.z_end,
                     "peaks": ref.check.peaks, "goal_error": ref.check.z_end - z1}
    return ref


def plan_pitch(params: RobotParams, pipe, z_start: float, z_goal: float, **options: Any) -> PlannedReference:
    """Plan a pitch reference from ``z_start`` to ``z_goal`` (the stator origin's axial position [m]).

    Options (defaults :data:`PLAN_DEFAULTS`): ``clearance`` [m] from every deposit's footprint
    (wheel reach included); ``alpha_min``, ``alpha_max`` [rad] bounds on ``|alpha|`` (the sign
    follows the direction of travel); ``alpha_rate_max`` [rad/s], ``alpha_acc_max`` [rad/s^2] (the
    steering's bandwidth); ``phi_rate_max`` [rad/s], ``phi_acc_max`` [rad/s^2]; ``z_rate_max``
    [m/s] or None; ``phi_start`` [rad] the rotor's angle at the start; ``hold`` [s] at rest at the
    goal after arriving; ``dz`` [m], ``dtheta`` [rad], ``dalpha`` [rad] the lattice (axial step,
    azimuth bin, least spacing of its pitches); ``safety`` (0, 1] fraction of
    each time bound used in the timing; ``sample_dt`` [s] of the reference's samples;
    ``stator``: ``refuse`` or ``climb`` (see module docstring).

    Returns a :class:`PlannedReference` whose ``check`` is the independent check. Raises
    :class:`PlanInfeasible` (naming the blocking deposits) or :class:`ConfigError` (bad input).
    """
    unknown = sorted(set(options) - set(PLAN_DEFAULTS))
    if unknown:
        raise ConfigError(f"plan_pitch: unknown option(s) {', '.join(unknown)}; options are: {', '.join(PLAN_DEFAULTS)}")
    o = {**PLAN_DEFAULTS, **options}
    _check_params(params, "plan_pitch")
    pipe = _plannable(Pipe.parse(pipe, where="plan_pitch(pipe=...)"), "plan_pitch")
    z0, z1 = _num("z_start", z_start), _num("z_goal", z_goal)
    if z0 == z1:
        raise ConfigError(f"plan_pitch: z_goal must differ from z_start, got both {z0:g} m")
    _check_distance("plan_pitch", z0, z1)
    c_req = _num("clearance", o["clearance"], lo=0.0)
    a_lo = _num("alpha_min", o["alpha_min"], positive=True, hi=1.4)
    a_hi = _num("alpha_max", o["alpha_max"], positive=True, hi=1.4)
    if not a_lo < a_hi:
        raise ConfigError(f"plan_pitch: alpha_min must be below alpha_max, got {a_lo:g} and {a_hi:g} rad")
    ar = _num("alpha_rate_max", o["alpha_rate_max"], positive=True)
    aa = _num("alpha_acc_max", o["alpha_acc_max"], positive=True)
    wr = _num("phi_rate_max", o["phi_rate_max"], positive=True)
    wa = _num("phi_acc_max", o["phi_acc_max"], positive=True)
    vz = _num("z_rate_max", o["z_rate_max"], positive=True, allow_none=True)
    phi0 = _num("phi_start", o["phi_start"])
    hold = _num("hold", o["hold"], lo=0.0)
    dz = _num("dz", o["dz"], positive=True, hi=0.05)
    dth = _num("dtheta", o["dtheta"], positive=True, hi=0.05)
    dal_step = _num("dalpha", o["dalpha"], positive=True, hi=0.2)
    safety = _num("safety", o["safety"], positive=True, hi=1.0)
    sdt = _num("sample_dt", o["sample_dt"], positive=True, hi=0.1)
    if o["stator"] not in ("refuse", "climb"):
        raise ConfigError(f"plan_pitch(stator=...) must be 'refuse' or 'climb', got {o['stator']!r}")
    layout = WheelLayout.of(params, pipe, where="plan_pitch")
    pipe.seated_params(params)            # a radius the legs cannot reach is refused with the numbers
    rho = layout.radius
    sign = 1.0 if z1 > z0 else -1.0
    dist = abs(z1 - z0)

    # 1. stator lines
    blocks = _stator_blocks(layout, pipe, min(z0, z1), max(z0, z1), c_req)
    climbs = []
    if blocks:
        names = "; ".join(f"{describe_deposit(pipe, d)} lies on stator wheel {k}'s line (azimuth "
                          f"{2 * math.pi * k / 3:.4g} rad): the wheel would overlap it by {-1e3 * c:.3g} mm" if c < 0 else
                          f"{describe_deposit(pipe, d)} is {1e3 * c:.3g} mm from stator wheel {k}'s line "
                          f"(azimuth {2 * math.pi * k / 3:.4g} rad)" for d, c, k in blocks)
        if o["stator"] == "refuse":
            raise PlanInfeasible(
                f"no reference avoids every deposit: {names} (clearance {1e3 * c_req:g} mm); the "
                f"stator wheels keep their azimuths, so steering cannot avoid it: the legs must climb it "
                f"(plan with stator='climb', pipesim plan --stator climb) or the robot must roll its stator", blocking=[d for d, _, _ in blocks],
                reason="stator_line")
        for d, c, k in blocks:
            h = pipe.deposits[d].height
            if h > params.leg_travel:
                raise PlanInfeasible(
                    f"{describe_deposit(pipe, d)} lies on stator wheel {k}'s line and is taller than the leg travel "
                    f"{1e3 * params.leg_travel:g} mm: the leg cannot climb it", blocking=[d], reason="stator_line")
            climbs.append({"deposit": d, "wheel": f"stator_{k}", "clearance": c, "height": h})

    # 2. start: the rotor wheels at z_start + ring_spacing, phi_start
    zr, thr = layout.rotor_paths(np.array([z0]), np.array([phi0]))
    if pipe.deposits:
        c0 = clearance(pipe.deposits, zr, thr, rho, layout.wheel_radius)[:, 0, :]
        bad = [(d, k) for d in range(len(pipe.deposits)) for k in range(N_WHEELS)
               if c0[d, k] < c_req]
        if bad:
            d, k = bad[0]
            raise PlanInfeasible(f"the start is blocked: rotor wheel {k} at z {z0 + layout.ring_spacing:g} m, azimuth "
                                 f"{phi0 + 2 * math.pi * k / 3:.4g} rad is {1e3 * c0[d, k]:.3g} mm from "
                                 f"{describe_deposit(pipe, d)} (clearance {1e3 * c_req:g} mm)",
                                 blocking=sorted({d for d, _ in bad}), reason="start")

    # 3. lattice and search, with the margin grown until the independent check passes
    n_st = max(int(math.ceil(dist / dz)), 2)
    ds = dist / n_st
    s_st = np.linspace(0.0, dist, n_st + 1)
    z_st = z0 + sign * s_st
    bins = int(round((2 * math.pi / 3) / dth))
    dtheta = (2 * math.pi / 3) / bins
    unit = ds / (rho * dtheta)
    m_lo = max(int(math.ceil(unit / math.tan(a_hi))), 1)
    m_hi = int(math.floor(unit / math.tan(a_lo)))
    if m_hi < m_lo:
        raise ConfigError(f"plan_pitch: the lattice (dz {ds:g} m, dtheta {dtheta:g} rad) has no pitch in "
                          f"[{a_lo:g}, {a_hi:g}] rad; refine dz/dtheta")
    kept = []                                      # integer advances, pitches at least dalpha apart
    for m in range(m_hi, m_lo - 1, -1):            # increasing pitch with the index
        if not kept or math.atan(unit / m) - math.atan(unit / kept[-1]) >= dal_step or m == m_lo:
            kept.append(m)
    moves = np.array(kept)
    alphas = np.arctan(unit / moves)
    vcru = rho * np.tan(alphas) * wr * safety
    if vz is not None:
        vcru = np.minimum(vcru, vz * safety)
    step_cost = ds / vcru
    dal = ar * safety * ds / vcru                  # largest pitch change per step at cruise
    K = moves.size
    band = np.empty((K, 2), dtype=int)
    for k2 in range(K):
        okk = np.nonzero(np.abs(alphas - alphas[k2]) <= np.minimum(dal, dal[k2]) + 1e-12)[0]
        band[k2] = (okk.min(), okk.max())
    lattice = Lattice(z=z_st, dtheta=dtheta, bins=bins, moves=moves, alpha=alphas)
    step_len = math.hypot(ds, rho * moves.max() * dtheta)
    # a step's interior can come closer than its ends by up to half its length; the check below
    # measures the smoothed reference exactly, so the margin starts at a quarter and grows if needed
    margin = 0.25 * step_len + 0.5 * rho * dtheta
    tried = []
    for attempt in range(4):
        need = c_req + margin
        free = _free_grid(layout, pipe, z_st, bins, dtheta, need, set())
        res = search_corridor(lattice, free, phi0, step_cost=step_cost, band=band)
        if res.theta is None:
            zb = z_st[min(max(res.reached, 0) + 1, n_st)] + layout.ring_spacing
            near = [d for d, dep in enumerate(pipe.deposits) if abs(dep.z - zb) <= 0.5 * dep.length
                    + wheel_reach(layout.wheel_radius, dep.height) + need + step_len]
            names = ", ".join(describe_deposit(pipe, d) for d in near) or "the deposits there"
            after = "" if not tried else f" (with a margin of {1e3 * margin:.3g} mm after the check found {tried[-1]})"
            raise PlanInfeasible(
                f"no pitch profile with |alpha| in [{a_lo:g}, {a_hi:g}] rad and |alpha_dot| <= {ar:g} rad/s at cruise "
                f"gets the rotor wheels past z {zb:.4g} m with {1e3 * c_req:g} mm clearance{after}: {names} "
                f"close{'s' if len(near) == 1 else ''} the corridor", blocking=near, reason="corridor")
        # 4. smoothing within half the margin
        spl, dev = _smooth_path(s_st, res.theta, 0.5 * margin / rho)
        s_f = np.linspace(0.0, dist, max(int(math.ceil(dist / 2.5e-4)), 50) + 1)
        al, al1, al2, p, dp = _alpha_of(spl, s_f, rho, sign)
        if np.any(p <= 0):
            raise PlanInfeasible("the smoothed path turns the rotor backwards; refine dz/dtheta", blocking=[],
                                 reason="corridor")
        # 5. timing (path coordinate s = |z - z_start|; alpha' in s has the travel's sign folded in)
        bounds = dict(phi_rate_max=wr * safety, alpha_rate_max=ar * safety, alpha_acc_max=aa * safety,
                      phi_acc_max=wa * safety, z_rate_max=None if vz is None else vz * safety)
        plan = {
            "z_start": z0, "z_goal": z1, "phi_start": phi0, "clearance": c_req, "alpha_min": a_lo, "alpha_max": a_hi,
            "alpha_rate_max": ar, "alpha_acc_max": aa, "phi_rate_max": wr, "phi_acc_max": wa, "z_rate_max": vz,
            "safety": safety, "hold": hold, "stator": o["stator"], "climbs": climbs, "cruise_cost": res.cost,
            "lattice": {"dz": ds, "dtheta": dtheta, "bins": bins, "pitches": K, "margin": margin},
            "smoothing_deviation": dev * rho, "cost": "time to goal",
        }
        ref = _timed_reference(spl, s_f, al, p, dp, al1, al2, z0, sign, dist, bounds, hold, sdt, plan,
                               lattice_path=(z_st, res.theta))
        chk = check_reference(ref, params, pipe, z_start=z0, t_end=ref.t1)
        rotor_min = chk.clearance.rotor_minimum()
        bounds_ok = (chk.peaks["alpha_rate"] <= ar and chk.peaks["alpha_acc"] <= aa and chk.peaks["phi_rate"] <= wr
                     and chk.peaks["phi_acc"] <= wa and chk.peaks["alpha"] <= a_hi + 1e-9)
        if rotor_min >= c_req and bounds_ok:
            ref.check = chk
            plan["check"] = {"rotor_clearance": rotor_min, "stator_clearance": chk.clearance.stator_minimum(),
                             "z_end": chk.z_end, "peaks": chk.peaks, "goal_error": chk.z_end - z1}
            return ref
        tried.append(f"rotor clearance {1e3 * rotor_min:.3g} mm" if rotor_min < c_req else
                     "bounds exceeded: " + ", ".join(f"{k} {v:.3g}" for k, v in chk.peaks.items()))
        if rotor_min < c_req:
            margin *= 1.6
        if not bounds_ok:
            safety *= 0.85
    raise PlanInfeasible(f"the plan failed its independent check after {len(tried)} attempts: {'; '.join(tried)}",
                         blocking=[], reason="check")
