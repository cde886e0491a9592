"""The closed-loop runner and its result.

:func:`simulate` owns the loop: at each control instant ``t_k = t0 + k dt`` it reads the plant's
state, samples the reference, evaluates the controller, applies optional actuator limits and
steps the plant over one interval with the input held (zero-order hold). The plant integrates
between samples. :func:`simulate_batch` does the same for a batch of initial states with every
array carrying a batch axis (analytic plant, numpy controllers).

The :class:`Result` is frozen and holds, at the ``n`` control instants (both ends included):

* ``t`` (n,) [s]; ``x`` (n, 4) ``(phi, phi', alpha, alpha')``; ``ref`` (n, 6) (see
  :mod:`pipesim.references`; NaN when there is no reference);
* ``u`` (n, 2) ``(T_m, T_s)`` [N m]: row ``k`` is the input held over ``[t_k, t_k+1)``; the last
  row is the controller's output at ``t_end``, recorded but not applied;
* ``channels``: ``z``, ``z_dot``, ``drag_force`` (from the plant), and ``T_m_demand``,
  ``T_s_demand``, ``T_m_saturated``, ``T_s_saturated`` (1.0 where the limit clipped the input).

A run that fails midway (:class:`~pipesim.errors.SimulationFailure` from the plant, or a
non-finite controller output) returns the rows computed so far with ``status = "failed"``,
``failure_time`` and ``failure_cause``; it does not raise.

:meth:`Result.save` writes ``results.csv`` (columns :data:`CSV_COLUMNS`), ``results.mat``
(``scipy.io.savemat``: every CSV column as a vector plus ``x``, ``u``, ``ref`` and the channels)
and ``manifest.json`` (parameters, options, package versions, git revision, wall time, status).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import numbers
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from pipesim.checks import check_number, check_vector, found
from pipesim.errors import ConfigError, SimulationFailure
from pipesim.plants.base import Plant
from pipesim.references import DEFAULT_ALPHA_MARGIN, Reference

__all__ = ["Result", "BatchResult", "simulate", "simulate_batch", "CSV_COLUMNS", "package_versions", "git_revision"]

CSV_COLUMNS = ("t", "phi", "phi_dot", "alpha", "alpha_dot", "z", "z_dot", "T_m", "T_s",
               "phi_ref", "alpha_ref", "drag_force")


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


@dataclass(frozen=True)
class Result:
    """Time series of one closed-loop run (see module docstring for shapes and units)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    ref: np.ndarray
    channels: Mapping[str, np.ndarray]
    status: str = "ok"
    failure_time: float | None = None
    failure_cause: str = ""
    failure_message: str = ""
    wall_time: float = 0.0
    manifest: Mapping[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def errors(self) -> np.ndarray:
        """Tracking errors ``(phi - phi_d, alpha - alpha_d)`` [rad], shape (n, 2)."""
        return np.stack([self.x[:, 0] - self.ref[:, 0], self.x[:, 2] - self.ref[:, 3]], axis=-1)

    def summary(self) -> dict[str, float]:
        """RMS and max tracking errors [rad], max ``|T_m|``, ``|T_s|`` [N m], saturation counts."""
        e = self.errors()
        out: dict[str, float] = {}
        for k, nm in enumerate(("phi", "alpha")):
            ek = e[:, k]
            fin = np.isfinite(ek)
            out[f"{nm}_err_rms"] = float(np.sqrt(np.mean(ek[fin] ** 2))) if fin.any() else float("nan")
            out[f"{nm}_err_max"] = float(np.max(np.abs(ek[fin]))) if fin.any() else float("nan")
        out["T_m_max"] = float(np.max(np.abs(self.u[:, 0]))) if len(self.u) else float("nan")
        out["T_s_max"] = float(np.max(np.abs(self.u[:, 1]))) if len(self.u) else float("nan")
        for nm in ("T_m", "T_s"):
            sat = self.channels.get(f"{nm}_saturated")
            out[f"{nm}_saturated_samples"] = int(np.sum(sat)) if sat is not None else 0
        return out

    def summary_line(self) -> str:
        """One line: RMS/max errors of phi and alpha, max |T_m|, |T_s|, status."""
        s = self.summary()
        line = (f"phi err rms {s['phi_err_rms']:.3e} max {s['phi_err_max']:.3e} rad | "
                f"alpha err rms {s['alpha_err_rms']:.3e} max {s['alpha_err_max']:.3e} rad | "
                f"max|T_m| {s['T_m_max']:.4g} N m | max|T_s| {s['T_s_max']:.4g} N m")
        nsat = s["T_m_saturated_samples"] + s["T_s_saturated_samples"]
        if nsat:
            line += f" | saturated samples T_m {s['T_m_saturated_samples']}, T_s {s['T_s_saturated_samples']}"
        if self.ok:
            line += f" | ok, {self.t[-1]:.4g} s simulated in {self.wall_time:.3g} s"
        else:
            line += f" | FAILED at t = {self.failure_time:.6g} s: {self.failure_cause}"
        return line

    def csv_table(self) -> np.ndarray:
        """The :data:`CSV_COLUMNS` as an (n, 12) array."""
        c = self.channels
        return np.column_stack([self.t, self.x, c["z"], c["z_dot"], self.u, self.ref[:, 0], self.ref[:, 3],
                                c["drag_force"]])

    def full_manifest(self) -> dict[str, Any]:
        """Manifest: run options and descriptions, versions, git revision, wall time, status, summary."""
        m = dict(self.manifest)
        m.update({
            "status": self.status,
            "failure": None if self.ok else {"time": self.failure_time, "cause": self.failure_cause,
                                             "message": self.failure_message},
            "wall_time_s": self.wall_time,
            "n_samples": int(len(self.t)),
            "t_end_reached": float(self.t[-1]) if len(self.t) else None,
            "summary": self.summary(),
            "versions": package_versions(),
            "git_revision": git_revision(),
            "csv_columns": list(CSV_COLUMNS),
        })
        return m

    def save(self, directory: str | Path, *, overwrite: bool = False) -> Path:
        """Write ``results.csv``, ``results.mat`` and ``manifest.json`` into ``directory``.

        An existing non-empty directory is refused unless ``overwrite`` is True.
        """
        import scipy.io

        d = Path(directory)
        if d.exists() and not d.is_dir():
            raise ConfigError(f"output path {str(d)!r} exists and is not a directory")
        if d.is_dir() and any(d.iterdir()) and not overwrite:
            raise ConfigError(f"output directory {str(d)!r} exists and is not empty; use --force to overwrite")
        d.mkdir(parents=True, exist_ok=True)
        table = self.csv_table()
        np.savetxt(d / "results.csv", table, delimiter=",", header=",".join(CSV_COLUMNS), comments="", fmt="%.17g")
        mat = {name: table[:, k] for k, name in enumerate(CSV_COLUMNS)}
        mat.update({"x": self.x, "u": self.u, "ref": self.ref, "status": self.status})
        for k, v in self.channels.items():
            mat.setdefault(k, np.asarray(v))
        scipy.io.savemat(d / "results.mat", mat, do_compression=True)
        (d / "manifest.json").write_text(json.dumps(_jsonable(self.full_manifest()), indent=2), encoding="utf-8")
        return d


@dataclass(frozen=True)
class BatchResult:
    """Time series of a batch of runs: ``x`` (n, nb, 4), ``u`` (n, nb, 2), ``ref`` (n, 6), channels (n, nb)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    ref: np.ndarray
    channels: Mapping[str, np.ndarray]
    status: str = "ok"
    failure_time: float | None = None
    failure_cause: str = ""
    wall_time: float = 0.0

    def errors(self) -> np.ndarray:
        """``(phi - phi_d, alpha - alpha_d)`` [rad], shape (n, nb, 2)."""
        return np.stack([self.x[..., 0] - self.ref[:, None, 0], self.x[..., 2] - self.ref[:, None, 3]], axis=-1)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else str(v)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, Path):
        return str(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return _jsonable(dataclasses.asdict(obj))
    return obj


def package_versions() -> dict[str, str | None]:
    """Versions of Python, pipesim and its main dependencies (None where not installed)."""
    out: dict[str, str | None] = {"python": sys.version.split()[0], "platform": platform.platform()}
    for pkg in ("pipesim", "numpy", "scipy", "mujoco", "sympy", "matplotlib"):
        try:
            out[pkg] = importlib_metadata.version(pkg)
        except importlib_metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def git_revision() -> str | None:
    """``git describe --always --dirty`` of the repository holding this package, or None."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "-C", str(here), "describe", "--always", "--dirty", "--abbrev=40"],
                             capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def _default_x0(reference: Reference | None, t0: float) -> np.ndarray:
    if reference is None:
        return np.zeros(4)
    r = reference.sample(t0)
    return np.array([r[0], r[1], r[3], r[4]])


HOLDS = ("zoh", "continuous")


def _continuous_law(ctrl, reference, lim):
    """``law(t, x)`` for :meth:`AnalyticPlant.step_feedback`: reference sampled at ``t``, limits applied."""
    if reference is None:
        def sample(t):
            return (math.nan,) * 6
    elif hasattr(reference, "sample_scalar"):
        sample = reference.sample_scalar
    else:
        def sample(t):
            return tuple(reference.sample(t).tolist())

    if lim is None:
        def law(t, x):
            return ctrl(t, x, sample(t))
    else:
        def law(t, x):
            u = ctrl(t, x, sample(t))
            return (min(max(u[0], -lim[0]), lim[0]), min(max(u[1], -lim[1]), lim[1]))
    return law


def simulate(plant, controller, reference: Reference | None, *, t_end: float, x0=None, z0: float = 0.0,
             t0: float = 0.0, torque_limits=None, alpha_margin: float = DEFAULT_ALPHA_MARGIN,
             hold: str = "zoh", metadata: Mapping[str, Any] | None = None) -> Result:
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
        sample is flagged in ``channels["T_*_saturated"]`` and counted in the summary.
    hold : {"zoh", "continuous"}
        ``zoh`` (default): the controller runs at the control rate and its output is held.
        ``continuous``: the controller is evaluated at every integrator stage (continuous-time
        feedback, as the paper's Simulink loop; plants with ``step_feedback`` only, i.e. the
        analytic plant). The recorded ``u`` is then the controller's output at each ``t_k``.
    metadata : mapping
        Extra entries for the manifest (parameters, command-line options).
    """
    t_end, t0, z0, alpha_margin = _checked_arguments("simulate", plant, controller, reference, t_end=t_end, t0=t0,
                                                     z0=z0, alpha_margin=alpha_margin, metadata=metadata)
    if x0 is not None:
        x0 = check_vector(x0, "simulate(x0=...)", 4)
    lim = _torque_limits(torque_limits, "simulate(torque_limits=...)")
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

    controller.reset()
    plant.reset(x0, z0=z0, t0=t0)
    # the loop runs on Python floats and bound methods: per control interval it costs a few
    # microseconds besides the plant and the controller (the MuJoCo plant's physics is ~30 us)
    sample = plant.sample if hasattr(plant, "sample") else functools.partial(Plant.sample, plant)
    ctrl = controller.call_scalar
    if hold == "zoh":
        advance = plant.step
    else:
        law = _continuous_law(ctrl, reference, lim)

        def advance(_u):
            plant.step_feedback(law)
    X, U, UD, Z, ZD, FD = [], [], [], [], [], []       # X, U, UD flat: rows of 4, 2, 2 numbers
    x_extend, u_extend, ud_extend = X.extend, U.extend, UD.extend
    z_append, zd_append, fd_append = Z.append, ZD.append, FD.append
    status, f_time, f_cause, f_msg = "ok", None, "", ""
    wall0 = time.perf_counter()
    isfinite = math.isfinite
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
        if lim is not None:
            ua = (min(max(ud[0], -lim[0]), lim[0]), min(max(ud[1], -lim[1]), lim[1]))
        else:
            ua = ud
        u_extend(ua)
        if k == n:
            break
        if not (isfinite(ua[0]) and isfinite(ua[1])):
            status, f_time, f_cause = "failed", tk, "non-finite controller output"
            f_msg = f_msg or f"controller output became non-finite at t = {tk:.6g} s: {ua}"
            break
        try:
            advance(ua)
        except SimulationFailure as exc:
            status, f_time, f_cause, f_msg = "failed", exc.time if exc.time is not None else tk, exc.cause, str(exc)
            break
    wall = time.perf_counter() - wall0
    m = len(Z)
    ud = np.array(UD, dtype=float).reshape(m, 2)
    ua = np.array(U, dtype=float).reshape(m, 2)
    sat = (ua != ud) if lim is not None else np.zeros_like(ua, dtype=bool)
    channels = {
        "z": np.asarray(Z, dtype=float), "z_dot": np.asarray(ZD, dtype=float),
        "drag_force": np.asarray(FD, dtype=float),
        "T_m_demand": ud[:, 0], "T_s_demand": ud[:, 1],
        "T_m_saturated": sat[:, 0].astype(float), "T_s_saturated": sat[:, 1].astype(float),
    }
    manifest = {
        "plant": plant.describe(), "controller": controller.describe(),
        "reference": reference.describe() if reference is not None else None,
        "t0": t0, "t_end": t_end, "control_dt": dt, "x0": x0.tolist(), "z0": z0,
        "torque_limits": list(lim) if lim is not None else None, "alpha_margin": alpha_margin,
        "hold": ("zero-order hold at the control rate" if hold == "zoh"
                 else "continuous (controller evaluated at every integrator stage)"),
    }
    params = getattr(plant, "params", None) or getattr(getattr(plant, "model", None), "params", None)
    if params is not None and hasattr(params, "as_dict"):
        manifest["parameters"] = params.as_dict()
    if metadata:
        manifest.update(metadata)
    return Result(t=ts[:m].copy(), x=np.array(X, dtype=float).reshape(m, 4), u=ua, ref=refs[:m].copy(),
                  channels=channels, status=status, failure_time=f_time, failure_cause=f_cause,
                  failure_message=f_msg, wall_time=wall, manifest=manifest)


def simulate_batch(plant, controller, reference: Reference | None, *, t_end: float, x0, z0=0.0,
                   t0: float = 0.0, torque_limits=None,
                   alpha_margin: float = DEFAULT_ALPHA_MARGIN) -> BatchResult:
    """Run a batch of closed loops, vectorised over the batch.

    ``x0`` (nb, 4); the plant must accept batches (``AnalyticPlant`` with ``rk4``) and the
    controller is called with ``x`` (nb, 4) and the reference sample (6,). Same loop, limits
    and recording as :func:`simulate`; a failure stops the whole batch.
    """
    t_end, t0, _, alpha_margin = _checked_arguments("simulate_batch", plant, controller, reference, t_end=t_end,
                                                    t0=t0, z0=0.0, alpha_margin=alpha_margin)  # z0 may be (nb,)
    lim = _torque_limits(torque_limits, "simulate_batch(torque_limits=...)")
    dt = float(plant.control_dt)
    n = _n_steps(t_end, dt)
    if reference is not None:
        reference.check_horizon(t0 + t_end, margin=alpha_margin)
    x0 = np.asarray(x0, dtype=float)
    if x0.ndim != 2 or x0.shape[1] != 4:
        raise ConfigError(f"x0 of a batch must have shape (nb, 4), got {x0.shape}")
    ts = t0 + dt * np.arange(n + 1)
    refs = reference.sample(ts) if reference is not None else np.full((n + 1, 6), np.nan)
    controller.reset()
    plant.reset(x0, z0=z0, t0=t0)
    nb = x0.shape[0]
    X = np.empty((n + 1, nb, 4))
    U = np.empty((n + 1, nb, 2))
    Z = np.empty((n + 1, nb))
    FD = np.empty((n + 1, nb))
    status, f_time, f_cause = "ok", None, ""
    wall0 = time.perf_counter()
    m = n + 1
    for k in range(n + 1):
        x = plant.state
        X[k] = x
        ch = plant.channels()
        Z[k] = ch["z"]
        FD[k] = ch["drag_force"]
        u = controller(ts[k], x, refs[k])
        if lim is not None:
            u = np.clip(u, -np.asarray(lim), np.asarray(lim))
        U[k] = u
        if k == n:
            break
        try:
            plant.step(u)
        except SimulationFailure as exc:
            status, f_time, f_cause, m = "failed", exc.time, exc.cause, k + 1
            break
    wall = time.perf_counter() - wall0
    return BatchResult(t=ts[:m].copy(), x=X[:m], u=U[:m], ref=refs[:m].copy(),
                       channels={"z": Z[:m], "drag_force": FD[:m]}, status=status, failure_time=f_time,
                       failure_cause=f_cause, wall_time=wall)
