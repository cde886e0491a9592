"""The closed-loop runner.

:func:`simulate` owns the loop: at each control instant ``t_k = t0 + k dt`` it reads the plant's
state, samples the reference, evaluates the controller, applies optional actuator limits and
steps the plant over one interval with the input held (zero-order hold). The plant integrates
between samples. :func:`simulate_batch` does the same for a batch of initial states with every
array carrying a batch axis (analytic plant, numpy controllers).

The loop's hooks, each free when unused: ``step_budget`` (stop once the plant has done that much
work, a deterministic count: right-hand-side evaluations on the analytic plant, control intervals
on a plant without a counter, so the same run stops at the same instant on any machine),
``wall_limit`` (stop after that much wall time, a safety net whose stop depends on the machine;
also checked at every integrator stage under ``hold="continuous"``), ``progress`` (a callable
``(t, t_end)`` or a tqdm bar), ``observers`` (callables ``(t, plant)`` at every control instant,
e.g. for video frames), and Ctrl-C: a ``KeyboardInterrupt`` inside the loop ends the run with
status ``"interrupted"`` and the rows computed so far.

The run's :class:`~pipesim.results.Result` (shapes and units there) keeps every channel the plant
reports: plants with further channels (the MuJoCo plant) copy their raw values once per control
instant and derive the channels with numpy after the loop (:class:`~pipesim.plants.base.ChannelRecorder`).

A run that fails midway (:class:`~pipesim.errors.SimulationFailure` from the plant, a non-finite
controller output, the wall-time limit) returns the rows computed so far with
``status = "failed"``, ``failure_time`` and ``failure_cause``; it does not raise.
"""

from __future__ import annotations

import functools
import math
import numbers
import time
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from pipesim.checks import check_number, check_vector, found
from pipesim.errors import ConfigError, RunStopped, SimulationFailure
from pipesim.plants.base import Plant
from pipesim.references import DEFAULT_ALPHA_MARGIN, Reference
from pipesim.results.provenance import git_revision, package_versions
from pipesim.results.result import CSV_COLUMNS, BatchResult, Result

__all__ = ["Result", "BatchResult", "simulate", "simulate_batch", "CSV_COLUMNS", "package_versions", "git_revision",
           "WALL_LIMIT_CAUSE", "INTERRUPTED_CAUSE", "STEP_BUDGET_CAUSE"]

#: ``failure_cause`` of a run stopped by ``wall_limit``.
WALL_LIMIT_CAUSE = "wall-time limit"
#: ``failure_cause`` of a run stopped by ``step_budget``.
STEP_BUDGET_CAUSE = "step budget"
#: ``failure_cause`` of a run ended by Ctrl-C (``KeyboardInterrupt``); its status is ``"interrupted"``.
INTERRUPTED_CAUSE = "interrupted (Ctrl-C / SIGINT)"
#: Seconds of wall time between two progress reports, at most (and at the end of the run).
PROGRESS_PERIOD = 0.1
#: Wall time [s] a run takes before its progress bar (``progress=True``) appears: short runs print none.
PROGRESS_DELAY = 1.0


def _torque_limits(limits, where: str = "torque_limits") -> tuple[float, float] | None:
    """``(T_m_max, T_s_max)`` [N m] as floats, each > 0 (``inf``: that input unlimited), or None."""
    if limits is None:
        return None
    ok = isinstance(limits, (Sequence, np.ndarray)) and not isinstance(limits, (str, bytes)) \
        and np.ndim(limits) == 1 and len(limits) == 2 \
        and all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) and v > 0 for v in limits)
    if not ok:      # v > 0 is False for NaN
        raise ConfigError(f"{where} must be two numbers > 0 (T_m_max, T_s_max) [N m], got {found(limits)}")
    return float(limits[0]), float(limits[1])


def _motor_limits(plant, lim):
    """The :class:`~pipesim.dynamics.actuators.MotorLimits` of the plant's parameters (intersected
    with the runner's box ``lim``) where the parameters have motor limits, else None."""
    params = getattr(plant, "params", None)
    if not getattr(params, "has_motor_limits", False):
        return None
    from pipesim.dynamics.actuators import MotorLimits

    return MotorLimits(params, lim)


def _checked_arguments(fn: str, plant, controller, reference, *, t_end, t0, z0, alpha_margin,
                       metadata=None) -> tuple[float, float, float, float]:
    """Types of :func:`simulate`'s and :func:`simulate_batch`'s arguments, checked before anything
    runs; returns ``(t_end, t0, z0, alpha_margin)`` as floats (numpy scalars accepted)."""
    # everything the run uses, so that nothing missing is found after the run (losing its rows)
    if not all(callable(getattr(plant, a, None)) for a in ("reset", "step", "describe")) \
            or not hasattr(plant, "control_dt"):
        raise ConfigError(f"{fn}(plant=...) must be a plant (see pipesim.plants.make_plant), got {found(plant)}")
    if not all(callable(getattr(controller, a, None)) for a in ("reset", "call_scalar", "describe")):
        raise ConfigError(f"{fn}(controller=...) must be a controller (see pipesim.controllers.make_controller), "
                          f"got {found(controller)}")
    if reference is not None and not isinstance(reference, Reference):
        hint = f" (make_reference({reference!r}) builds one)" if isinstance(reference, str) else ""
        raise ConfigError(f"{fn}(reference=...) must be a Reference or None{hint}, got {found(reference)}")
    if metadata is not None and not isinstance(metadata, Mapping):
        raise ConfigError(f"{fn}(metadata=...) must be a mapping, got {found(metadata)}")
    return (check_number(t_end, f"{fn}(t_end=...)", positive=True), check_number(t0, f"{fn}(t0=...)"),
            check_number(z0, f"{fn}(z0=...)"), check_number(alpha_margin, f"{fn}(alpha_margin=...)", positive=True,
                         high=math.pi / 2))


def _n_steps(t_end: float, dt: float) -> int:
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise ConfigError(f"t_end must be a finite time > 0 s, got {t_end!r}")
    n = round(t_end / dt)
    if n < 1 or abs(n * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise ConfigError(f"t_end must be a whole number of control intervals of {dt:g} s, got t_end = {t_end!r}")
    return n


class _Loop:
    """A run's loop frame (``with _Loop(hooks) as loop:``): starts and closes the hooks, times the
    loop [s of wall time, :attr:`wall`] and turns Ctrl-C (``KeyboardInterrupt``) anywhere inside it
    into :attr:`interrupted`, so that the run keeps the rows computed so far."""

    def __init__(self, hooks: "_Hooks | None"):
        self.hooks = hooks
        self.interrupted = False
        self.wall = 0.0

    def __enter__(self) -> "_Loop":
        self._t0 = time.perf_counter()
        if self.hooks is not None:
            self.hooks.start()
        return self

    def __exit__(self, typ, exc, tb) -> bool:
        try:
            if self.hooks is not None:
                self.hooks.close()
        finally:
            self.wall = time.perf_counter() - self._t0
        self.interrupted = typ is not None and issubclass(typ, KeyboardInterrupt)
        return self.interrupted


class _Hooks:
    """The loop's per-instant hook built from ``wall_limit``, ``progress`` and ``observers``.

    :meth:`at` is called at every control instant ``k`` after its row is recorded (observers,
    progress, wall clock); :meth:`guard_law` wraps a continuous-feedback law so the wall clock is
    also checked at every integrator stage. Built only when at least one hook is set.
    """

    def __init__(self, plant, t_rows: list[float], t_stop: float, *, wall_limit, progress, observers,
                 step_budget=None):
        self.plant = plant
        self.step_budget = step_budget
        self.counted = hasattr(plant, "work")
        self.t_rows = t_rows
        self.t_stop = t_stop
        self.wall_limit = wall_limit
        self.observers = tuple(observers)
        self.bar = None
        self.progress = None
        if progress is True:
            from tqdm.auto import tqdm

            t0 = t_rows[0]
            self.bar = tqdm(total=t_stop - t0, unit="s", desc="simulate", dynamic_ncols=True,
                            delay=PROGRESS_DELAY,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} s simulated "
                                       "[{elapsed}<{remaining}]")
            done = [t0]

            def to_bar(t, _t_end):
                self.bar.update(t - done[0])
                done[0] = t
            self.progress = to_bar
        elif progress:
            self.progress = progress
        n = len(t_rows) - 1
        self.stride = max(1, n // 1000)
        self.wall0 = time.perf_counter()
        self.last_report = -math.inf

    def start(self) -> None:
        self.wall0 = time.perf_counter()

    def _check_wall(self, t: float) -> None:
        if time.perf_counter() - self.wall0 > self.wall_limit:
            raise SimulationFailure(f"run stopped after {self.wall_limit:g} s of wall time at t = {t:.4g} s",
                                    time=float(t), cause=WALL_LIMIT_CAUSE)

    def at(self, k: int) -> None:
        t = self.t_rows[k]
        for obs in self.observers:
            obs(t, self.plant)
        if self.progress is not None and (k % self.stride == 0 or k == len(self.t_rows) - 1):
            now = time.perf_counter()
            if now - self.last_report >= PROGRESS_PERIOD or k == len(self.t_rows) - 1:
                self.last_report = now
                self.progress(t, self.t_stop)
        if self.step_budget is not None:
            work = self.plant.work if self.counted else k
            if work > self.step_budget:
                what = "right-hand-side evaluations" if self.counted else "control intervals"
                raise SimulationFailure(f"run stopped at t = {t:.4g} s after {work} {what}, beyond its step budget "
                                        f"of {self.step_budget}", time=float(t), cause=STEP_BUDGET_CAUSE)
        if self.wall_limit is not None:
            self._check_wall(t)

    def guard_law(self, law):
        if self.wall_limit is None:
            return law
        check = self._check_wall

        def guarded(t, x):
            check(t)
            return law(t, x)
        return guarded

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _make_hooks(plant, t_rows, t_stop, wall_limit, progress, observers, step_budget=None) -> _Hooks | None:
    if step_budget is not None:
        if isinstance(step_budget, bool) or not isinstance(step_budget, numbers.Integral) or step_budget < 1:
            raise ConfigError(f"step_budget must be an integer >= 1 or None, got {step_budget!r}")
    if wall_limit is not None:
        if isinstance(wall_limit, bool) or not isinstance(wall_limit, (int, float)) or not (
                math.isfinite(wall_limit) and wall_limit >= 0):
            raise ConfigError(f"wall_limit must be a finite number of seconds >= 0 or None, got {wall_limit!r}")
    if not (progress is None or isinstance(progress, bool) or callable(progress)):
        raise ConfigError(f"progress must be None, True/False or a callable (t, t_end), got {progress!r}")
    try:
        observers = tuple(observers or ())
    except TypeError:
        raise ConfigError(f"observers must be a sequence of callables (t, plant), got {observers!r}") from None
    for obs in observers:
        if not callable(obs):
            raise ConfigError(f"observers must be callables (t, plant), got {obs!r}")
    if wall_limit is None and not progress and not observers and step_budget is None:
        return None
    return _Hooks(plant, t_rows, t_stop, wall_limit=None if wall_limit is None else float(wall_limit),
                  progress=progress, observers=observers, step_budget=None if step_budget is None else int(step_budget))


def _default_x0(reference: Reference | None, t0: float) -> np.ndarray:
    if reference is None:
        return np.zeros(4)
    r = reference.sample(t0)
    return np.array([r[0], r[1], r[3], r[4]])


HOLDS = ("zoh", "continuous")


def _continuous_law(ctrl, reference, lim, motor=None):
    """``law(t, x)`` for :meth:`AnalyticPlant.step_feedback`: reference sampled at ``t``, limits applied
    (``motor``: the parameters' motor limits, which include ``lim``)."""
    if reference is None:
        def sample(t):
            return (math.nan,) * 6
    elif hasattr(reference, "sample_scalar"):
        sample = reference.sample_scalar
    else:
        def sample(t):
            return tuple(reference.sample(t).tolist())

    if motor is not None:
        apply = motor.apply_scalar

        def law(t, x):
            return apply(x, ctrl(t, x, sample(t)))
    elif lim is None:
        def law(t, x):
            return ctrl(t, x, sample(t))
    else:
        def law(t, x):
            u = ctrl(t, x, sample(t))
            return (min(max(u[0], -lim[0]), lim[0]), min(max(u[1], -lim[1]), lim[1]))
    return law


def simulate(plant, controller, reference: Reference | None, *, t_end: float, x0=None, z0: float = 0.0,
             t0: float = 0.0, torque_limits=None, alpha_margin: float = DEFAULT_ALPHA_MARGIN,
             hold: str = "zoh", metadata: Mapping[str, Any] | None = None, wall_limit: float | None = None,
             progress: bool | Callable[[float, float], Any] | None = None,
             observers: Iterable[Callable[[float, Any], Any]] = (), step_budget: int | None = None) -> Result:
    """Run one closed loop from ``t0`` to ``t0 + t_end``.

    Parameters
    ----------
    plant : Plant
        Any plant (analytic or MuJoCo); its ``control_dt`` sets the control rate.
    controller : Controller
        Evaluated at every control instant; the output is held over the interval.
    reference : Reference or None
        Checked against the singular margin ``alpha_margin`` [rad] over the horizon; None (open
        loop) records NaN references.
    t_end : float
        Horizon [s]; a whole number of control intervals.
    x0 : array (4,) or None
        Initial state; default the reference at ``t0`` (zeros without a reference).
    z0, t0 : float
        Initial axial position [m] and time [s].
    torque_limits : pair of float or None
        ``(T_m_max, T_s_max)`` [N m]; inputs are clipped to ``[-max, max]`` and every clipped
        sample is flagged in ``channels["T_*_saturated"]`` and counted in the summary. A plant
        whose parameters have motor limits (``*_stall_torque``, ``*_no_load_speed``) gets them
        too, as the torque-speed band of :mod:`pipesim.dynamics.actuators` at the sampled state
        (intersected with ``torque_limits``), recorded the same way and in the manifest's
        ``motor_limits``.
    hold : {"zoh", "continuous"}
        ``zoh`` (default): the controller runs at the control rate and its output is held.
        ``continuous``: the controller is evaluated at every integrator stage (continuous-time
        feedback, as the paper's Simulink loop; plants with ``step_feedback`` only, i.e. the
        analytic plant). The recorded ``u`` is then the controller's output at each ``t_k``.
    metadata : mapping
        Extra entries for the manifest (parameters, command-line options).
    wall_limit : float or None
        Wall time [s] after which the run stops: status ``"failed"``, cause
        :data:`WALL_LIMIT_CAUSE`, the rows so far kept. Checked at every control instant and,
        under ``hold="continuous"``, at every integrator stage. Where it stops depends on the
        machine: a safety net, not a criterion.
    step_budget : int or None
        Work after which the run stops, checked at every control instant: the plant's ``work``
        count (right-hand-side evaluations of the analytic plant) or, for a plant without one, the
        control intervals done. Status ``"failed"``, cause :data:`STEP_BUDGET_CAUSE`; the same
        run stops at the same instant on every machine.
    progress : None, bool or callable
        ``True``: a tqdm bar of simulated time (stderr, shown once the run has taken 1 s); a
        callable receives ``(t, t0 + t_end)``
        [s] at most every :data:`PROGRESS_PERIOD` s of wall time and once at the end.
    observers : sequence of callables
        Each is called as ``obs(t, plant)`` at every control instant, after the instant's row is
        recorded: at ``t0`` after the reset and after every control interval (e.g. to render a
        video frame).

    A ``KeyboardInterrupt`` (Ctrl-C) inside the loop returns the rows computed so far with
    status ``"interrupted"`` (cause :data:`INTERRUPTED_CAUSE`) instead of propagating.
    """
    t_end, t0, z0, alpha_margin = _checked_arguments("simulate", plant, controller, reference, t_end=t_end, t0=t0,
                                                     z0=z0, alpha_margin=alpha_margin, metadata=metadata)
    if x0 is not None:
        x0 = check_vector(x0, "simulate(x0=...)", 4)
    lim = _torque_limits(torque_limits, "simulate(torque_limits=...)")
    motor = _motor_limits(plant, lim)
    dt = float(plant.control_dt)
    if hold not in HOLDS:
        raise ConfigError(f"hold must be one of {', '.join(HOLDS)}, got {hold!r}")
    if hold == "continuous" and not hasattr(plant, "step_feedback"):
        raise ConfigError(f"hold 'continuous' needs a plant with step_feedback (the analytic plant), got {plant.name!r}")
    n = _n_steps(t_end, dt)
    if reference is not None:
        reference.check_horizon(t0 + t_end, margin=alpha_margin)
    if hasattr(controller, "check_horizon"):
        controller.check_horizon(t0 + t_end)
    x0 = _default_x0(reference, t0) if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != (4,):
        raise ConfigError(f"x0 must be 4 numbers (phi, phi_dot, alpha, alpha_dot), got shape {x0.shape}")
    ts = t0 + dt * np.arange(n + 1)
    refs = reference.sample(ts) if reference is not None else np.full((n + 1, 6), np.nan)
    ref_rows = refs.tolist()
    t_rows = ts.tolist()
    hooks = _make_hooks(plant, t_rows, t0 + t_end, wall_limit, progress, observers, step_budget)

    controller.reset()
    if hasattr(plant, "set_torque_limits"):   # the MuJoCo plant's stuck event: T_m at its limit
        plant.set_torque_limits(lim)
    plant.reset(x0, z0=z0, t0=t0)
    recorder = plant.recorder() if hasattr(plant, "recorder") else None   # duck-typed plants may have none
    # the loop runs on Python floats and bound methods: per control interval it costs a few
    # microseconds besides the plant and the controller (the MuJoCo plant's physics is ~30 us);
    # hooks not asked for cost one `is None` test per interval
    if recorder is not None:
        sample = recorder.sample
    else:
        sample = plant.sample if hasattr(plant, "sample") else functools.partial(Plant.sample, plant)
    ctrl = controller.call_scalar
    hook = None if hooks is None else hooks.at
    if hold == "zoh":
        advance = plant.step
    else:
        law = _continuous_law(ctrl, reference, lim, motor)
        if hooks is not None:
            law = hooks.guard_law(law)

        def advance(_u):
            plant.step_feedback(law)
    X, U, UD, Z, ZD, FD = [], [], [], [], [], []       # X, U, UD flat: rows of 4, 2, 2 numbers
    x_extend, u_extend, ud_extend = X.extend, U.extend, UD.extend
    z_append, zd_append, fd_append = Z.append, ZD.append, FD.append
    status, f_time, f_cause, f_msg = "ok", None, "", ""
    stopped = None
    isfinite = math.isfinite
    tk = t0
    with _Loop(hooks) as loop:
        try:
            for k in range(n + 1):
                tk = t_rows[k]
                x, z, zd, fd = sample()
                x_extend(x)
                z_append(z)
                zd_append(zd)
                fd_append(fd)
                try:
                    ud = ctrl(tk, x, ref_rows[k])
                except (ValueError, OverflowError, ZeroDivisionError) as exc:
                    ud = (math.nan, math.nan)
                    f_msg = f"controller failed at t = {tk:.6g} s: {exc}"
                ud_extend(ud)
                if motor is not None:
                    ua = motor.apply_scalar(x, ud)
                elif lim is not None:
                    ua = (min(max(ud[0], -lim[0]), lim[0]), min(max(ud[1], -lim[1]), lim[1]))
                else:
                    ua = ud
                u_extend(ua)
                if hook is not None:
                    hook(k)
                if k == n:
                    break
                if not (isfinite(ua[0]) and isfinite(ua[1])):
                    status, f_time, f_cause = "failed", tk, "non-finite controller output"
                    f_msg = f_msg or f"controller output became non-finite at t = {tk:.6g} s: {ua}"
                    break
                advance(ua)
        except RunStopped as exc:   # the plant reached what the user asked to stop on: an ok run, shorter
            stopped = {"kind": exc.kind, "t": exc.time, "message": str(exc)}
            # the row at the end of the interval that reached it (so the channels hold the event)
            tk = t_rows[k + 1]
            x, z, zd, fd = sample()
            x_extend(x)
            z_append(z)
            zd_append(zd)
            fd_append(fd)
            ud = ctrl(tk, x, ref_rows[k + 1])
            ud_extend(ud)
            u_extend(motor.apply_scalar(x, ud) if motor is not None
                     else (min(max(ud[0], -lim[0]), lim[0]), min(max(ud[1], -lim[1]), lim[1])) if lim is not None else ud)
        except SimulationFailure as exc:
            status, f_time, f_cause, f_msg = "failed", exc.time if exc.time is not None else tk, exc.cause, str(exc)
    if loop.interrupted:
        status, f_time, f_cause = "interrupted", tk, INTERRUPTED_CAUSE
        f_msg = f"run interrupted at t = {tk:.6g} s; the rows computed so far are kept"
    wall = loop.wall
    # an interruption may land between the appends of one row: keep the complete rows
    m = min(len(Z), len(ZD), len(FD), len(X) // 4, len(UD) // 2, len(U) // 2)
    xa = np.array(X[:4 * m], dtype=float).reshape(m, 4)
    ud = np.array(UD[:2 * m], dtype=float).reshape(m, 2)
    ua = np.array(U[:2 * m], dtype=float).reshape(m, 2)
    sat = (ua != ud) if (lim is not None or motor is not None) else np.zeros_like(ua, dtype=bool)
    channels = {
        "z": np.asarray(Z[:m], dtype=float), "z_dot": np.asarray(ZD[:m], dtype=float),
        "drag_force": np.asarray(FD[:m], dtype=float),
        "T_m_demand": ud[:, 0], "T_s_demand": ud[:, 1],
        "T_m_saturated": sat[:, 0].astype(float), "T_s_saturated": sat[:, 1].astype(float),
    }
    units: dict[str, str] = {}
    if recorder is not None:
        extra = recorder.channels(m, xa, channels["z_dot"], ua)
        units = {k: recorder.units[k] for k in recorder.units if k not in channels}
        channels.update({k: extra[k] for k in units})
    manifest = {
        "plant": plant.describe(), "controller": controller.describe(),
        "reference": reference.describe() if reference is not None else None,
        "t0": t0, "t_end": t_end, "control_dt": dt, "x0": x0.tolist(), "z0": z0,
        "torque_limits": list(lim) if lim is not None else None, "alpha_margin": alpha_margin,
        **({"motor_limits": motor.describe()} if motor is not None else {}),
        "hold": ("zero-order hold at the control rate" if hold == "zoh"
                 else "continuous (controller evaluated at every integrator stage)"),
        "wall_limit_s": None if wall_limit is None else float(wall_limit),
        "step_budget": None if step_budget is None else int(step_budget),
        "plant_work": getattr(plant, "work", None),
    }
    if hasattr(plant, "events") and m:
        manifest["events"] = plant.events(ts[:m], channels)
    if stopped is not None:
        manifest["stopped_on"] = stopped
    params = getattr(plant, "params", None) or getattr(getattr(plant, "model", None), "params", None)
    if params is not None and hasattr(params, "as_dict"):
        manifest["parameters"] = params.as_dict()
    if metadata:
        manifest.update(metadata)
    return Result(t=ts[:m].copy(), x=xa, u=ua, ref=refs[:m].copy(),
                  channels=channels, status=status, failure_time=f_time, failure_cause=f_cause,
                  failure_message=f_msg, wall_time=wall, manifest=manifest, channel_units=units)


def simulate_batch(plant, controller, reference: Reference | None, *, t_end: float, x0, z0=0.0,
                   t0: float = 0.0, torque_limits=None, alpha_margin: float = DEFAULT_ALPHA_MARGIN,
                   wall_limit: float | None = None, progress: bool | Callable[[float, float], Any] | None = None,
                   observers: Iterable[Callable[[float, Any], Any]] = (),
                   step_budget: int | None = None) -> BatchResult:
    """Run a batch of closed loops, vectorised over the batch.

    ``x0`` (nb, 4); the plant must accept batches (``AnalyticPlant`` with ``rk4``) and the
    controller is called with ``x`` (nb, 4) and the reference sample (6,). Same loop, limits,
    recording and hooks (``wall_limit``, ``step_budget``, ``progress``, ``observers``, Ctrl-C) as
    :func:`simulate`; the plant counts its work per member (every member of a batch does the same
    work per interval), so ``step_budget`` stops the members still running where each run alone
    would stop, with cause ``step budget``.

    A member that fails (its state diverges or reaches the singular limit, its controller output
    becomes non-finite) is frozen and the others go on: its own status, failure time and cause are
    in ``member_status``, ``member_failure_time``, ``member_failure_cause``, its rows after the
    failure are NaN and ``member_rows`` counts the rows it computed (as :func:`simulate` would
    keep). The batch's ``status`` is ``"failed"`` if any member failed; the step budget, the
    wall-time limit and Ctrl-C stop every member still running.
    """
    t_end, t0, _, alpha_margin = _checked_arguments("simulate_batch", plant, controller, reference, t_end=t_end,
                                                    t0=t0, z0=0.0, alpha_margin=alpha_margin)  # z0 may be (nb,)
    lim = _torque_limits(torque_limits, "simulate_batch(torque_limits=...)")
    motor = _motor_limits(plant, lim)
    dt = float(plant.control_dt)
    n = _n_steps(t_end, dt)
    if reference is not None:
        reference.check_horizon(t0 + t_end, margin=alpha_margin)
    x0 = np.asarray(x0, dtype=float)
    if x0.ndim != 2 or x0.shape[1] != 4:
        raise ConfigError(f"x0 of a batch must have shape (nb, 4), got {x0.shape}")
    ts = t0 + dt * np.arange(n + 1)
    refs = reference.sample(ts) if reference is not None else np.full((n + 1, 6), np.nan)
    hooks = _make_hooks(plant, ts.tolist(), t0 + t_end, wall_limit, progress, observers, step_budget)
    controller.reset()
    plant.reset(x0, z0=z0, t0=t0)
    nb = x0.shape[0]
    X = np.full((n + 1, nb, 4), np.nan)
    U = np.full((n + 1, nb, 2), np.nan)
    Z = np.full((n + 1, nb), np.nan)
    ZD = np.full((n + 1, nb), np.nan)
    FD = np.full((n + 1, nb), np.nan)
    rows = np.zeros(nb, dtype=int)          # rows computed by each member
    alive = np.ones(nb, dtype=bool)
    m_status = ["ok"] * nb
    m_time = np.full(nb, np.nan)
    m_cause = [""] * nb
    freeze = getattr(plant, "freeze", None)
    take_faults = getattr(plant, "take_faults", None)

    def fail(idx, when, cause, status="failed"):
        for i in np.atleast_1d(idx):
            if alive[i]:
                alive[i] = False
                m_status[i], m_time[i], m_cause[i] = status, float(when), cause

    status, f_time, f_cause = "ok", None, ""
    m = 0                                   # complete rows
    tk = t0
    with _Loop(hooks) as loop:
        try:
            for k in range(n + 1):
                tk = ts[k]
                x = plant.state
                ch = plant.channels()
                with np.errstate(all="ignore"):
                    u = np.asarray(controller(ts[k], x, refs[k]), dtype=float)
                if motor is not None:
                    u = motor.apply_array(x, np.broadcast_to(u, (nb, 2)))
                elif lim is not None:
                    u = np.clip(u, -np.asarray(lim), np.asarray(lim))
                X[k, alive] = x[alive]
                Z[k, alive] = ch["z"][alive]
                ZD[k, alive] = ch["z_dot"][alive]
                FD[k, alive] = np.broadcast_to(ch["drag_force"], (nb,))[alive]
                U[k, alive] = np.broadcast_to(u, (nb, 2))[alive]
                rows[alive] += 1
                m = k + 1
                if hooks is not None:
                    hooks.at(k)
                if k == n:
                    break
                bad = alive & ~np.all(np.isfinite(np.broadcast_to(u, (nb, 2))), axis=1)
                if bad.any():
                    fail(np.flatnonzero(bad), tk, "non-finite controller output")
                    if freeze is None:
                        raise SimulationFailure(f"controller output became non-finite at t = {tk:.6g} s",
                                                time=float(tk), cause="non-finite controller output")
                    freeze(bad)
                if not alive.any():
                    break
                plant.step(u)
                for idx, when, cause in (take_faults() if take_faults is not None else ()):
                    fail(idx, when, cause)
        except SimulationFailure as exc:
            status, f_time, f_cause = "failed", exc.time if exc.time is not None else float(tk), exc.cause
            fail(np.flatnonzero(alive), f_time, f_cause)
    if loop.interrupted:
        status, f_time, f_cause = "interrupted", float(tk), INTERRUPTED_CAUSE
        fail(np.flatnonzero(alive), f_time, f_cause, status="interrupted")
    if status == "ok" and not all(s == "ok" for s in m_status):
        first = int(np.nanargmin(np.where(np.isfinite(m_time), m_time, np.inf)))
        status, f_time, f_cause = "failed", float(m_time[first]), m_cause[first]
    wall = loop.wall
    return BatchResult(t=ts[:m].copy(), x=X[:m], u=U[:m], ref=refs[:m].copy(),
                       channels={"z": Z[:m], "z_dot": ZD[:m], "drag_force": FD[:m]}, status=status,
                       failure_time=f_time, failure_cause=f_cause, wall_time=wall, member_status=tuple(m_status),
                       member_failure_time=m_time, member_failure_cause=tuple(m_cause), member_rows=rows)
