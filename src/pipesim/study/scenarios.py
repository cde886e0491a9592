"""Scenarios: a study as data (TOML), expanded into runs executed through :func:`pipesim.simulate.simulate`.

A scenario file has top-level keys ``name``, ``title``, ``description``, ``paper_figures``, a
``[defaults]`` table of run keys, a ``[quick]`` table of run keys that override every run in the
quick (CI) form, an ``[outputs]`` table and an array ``[[runs]]``. Each run is the defaults
updated by its own keys; a run may hold its own ``[runs.quick]`` table, applied after the
scenario's ``[quick]``. Run keys (:data:`RUN_KEYS`):

``id`` (required, unique slug), ``label``, ``params`` (``table1``, ``table3`` or a TOML file),
``set`` (parameter overrides), ``plant`` (``analytic`` | ``mujoco``), ``model`` (the analytic
plant's equations), ``plant_options``, ``controller`` (``smc`` | ``fl`` | ``lqr`` | ``none``),
``controller_model``, ``controller_options``, ``compensate``, ``inputs_from`` (id of an earlier
run whose recorded inputs ``u`` are replayed open loop; implies ``controller = "none"``),
``reference``, ``drag`` (``none`` | ``eq60`` | ``eq14``), ``flow_speed`` [m/s, downward],
``disturbance`` (``none`` | ``sin``), ``pipe``, ``gravity``, ``t_end`` [s], ``control_dt`` [s],
``hold`` (``zoh`` | ``continuous``), ``torque_limits`` [N m], ``x0``, ``alpha_margin`` [rad],
``tags`` (free labels for figures and the report).

Every key is validated on loading; an error names the key (with the run's id), what was
expected and what was found. Nothing here integrates anything: :func:`execute_run` builds the
plant, controller and reference with the package's factories and calls ``simulate``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from pipesim.errors import ConfigError
from pipesim.inputfiles import read_text
from pipesim.study.figure_registry import FIGURE_KINDS

__all__ = [
    "Scenario", "RunSpec", "load_scenario", "builtin_scenarios", "scenario_path", "execute_run",
    "build_run", "run_cli_options", "RUN_KEYS",
]

_SCENARIO_DIR = "data/scenarios"
_ID_RE = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")

_PLANTS = ("analytic", "mujoco")
_MODELS = ("corrected", "paper")
_CONTROLLERS = ("smc", "fl", "lqr", "none")
_DRAGS = ("none", "eq60", "eq14")
_DISTURBANCES = ("none", "sin")
_HOLDS = ("zoh", "continuous")
#: Run keys whose value is one of a fixed set of names.
_CHOICES = {"plant": _PLANTS, "model": _MODELS, "controller_model": _MODELS, "controller": _CONTROLLERS,
            "drag": _DRAGS, "disturbance": _DISTURBANCES, "hold": _HOLDS}

#: Default value of every run key (``id`` has none and is required).
RUN_DEFAULTS: dict[str, Any] = {
    "label": "", "params": "table1", "set": {}, "plant": "analytic", "model": "corrected",
    "plant_options": {}, "controller": "smc", "controller_model": "corrected",
    "controller_options": {}, "compensate": False, "inputs_from": "", "reference": "eq50",
    "drag": "none", "flow_speed": None, "disturbance": "none", "pipe": "vertical", "gravity": True,
    "t_end": 3.5, "control_dt": 1e-3, "hold": "zoh", "torque_limits": None, "x0": None,
    "alpha_margin": 1.4, "tags": [],
}
RUN_KEYS = ("id",) + tuple(RUN_DEFAULTS)
_SCENARIO_KEYS = ("name", "title", "description", "paper_figures", "defaults", "quick", "outputs", "runs", "sweeps")
_SWEEP_KEYS = ("id", "bases", "axis", "offsets", "t_end", "tolerance", "quick")
_OUTPUT_KEYS = ("figures", "video_run")


def _type_name(v: Any) -> str:
    return type(v).__name__


def _where(scen: str, run: str | None, key: str) -> str:
    return f"scenario {scen!r}" + (f", run {run!r}" if run else "") + f": key {key!r}"


def _check_choice(scen, run, key, v, choices):
    if not isinstance(v, str) or v not in choices:
        raise ConfigError(f"{_where(scen, run, key)} must be one of {', '.join(choices)}, got {v!r}")


def _check_number(scen, run, key, v, *, positive=False, allow_none=False):
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(f"{_where(scen, run, key)} must be a finite number, got {v!r} ({_type_name(v)})")
    if positive and not v > 0:
        raise ConfigError(f"{_where(scen, run, key)} must be > 0, got {v!r}")
    return float(v)


def _check_vector(scen, run, key, v, n):
    if v is None:
        return None
    if not isinstance(v, list) or len(v) != n or not all(
            isinstance(e, (int, float)) and not isinstance(e, bool) and math.isfinite(e) for e in v):
        raise ConfigError(f"{_where(scen, run, key)} must be a list of {n} finite numbers, got {v!r}")
    return tuple(float(e) for e in v)


def _check_table(scen, run, key, v):
    if not isinstance(v, dict):
        raise ConfigError(f"{_where(scen, run, key)} must be a table, got {v!r} ({_type_name(v)})")
    return dict(v)


def _validate_run_values(scen: str, run: str | None, d: Mapping[str, Any]) -> dict[str, Any]:
    """Check the type and range of every run key present in ``d``; unknown keys are refused."""
    out: dict[str, Any] = {}
    for key, v in d.items():
        if key not in RUN_KEYS:
            raise ConfigError(f"{_where(scen, run, key)} is unknown; run keys are: {', '.join(RUN_KEYS)}")
        if key in ("id", "label", "params", "reference", "inputs_from"):
            if not isinstance(v, str):
                raise ConfigError(f"{_where(scen, run, key)} must be a string, got {v!r} ({_type_name(v)})")
            if key == "id" and not _ID_RE.match(v):
                raise ConfigError(f"{_where(scen, run, key)} must be a lower-case slug (a-z, 0-9, _ or -), got {v!r}")
            out[key] = v
        elif key in _CHOICES:
            _check_choice(scen, run, key, v, _CHOICES[key])
            out[key] = v
        elif key in ("set", "plant_options", "controller_options"):
            out[key] = _check_table(scen, run, key, v)
        elif key in ("compensate", "gravity"):
            if not isinstance(v, bool):
                raise ConfigError(f"{_where(scen, run, key)} must be true or false, got {v!r}")
            out[key] = v
        elif key == "flow_speed":
            out[key] = _check_number(scen, run, key, v, allow_none=True)
        elif key in ("t_end", "control_dt", "alpha_margin"):
            out[key] = _check_number(scen, run, key, v, positive=True)
        elif key == "pipe":
            if isinstance(v, str):
                if v not in ("vertical", "horizontal"):
                    raise ConfigError(f"{_where(scen, run, key)} must be 'vertical', 'horizontal' or an "
                                      f"inclination in rad, got {v!r}")
                out[key] = v
            else:
                out[key] = _check_number(scen, run, key, v)
        elif key == "torque_limits":
            out[key] = _check_vector(scen, run, key, v, 2)
        elif key == "x0":
            out[key] = _check_vector(scen, run, key, v, 4)
        elif key == "tags":
            if not isinstance(v, list) or not all(isinstance(e, str) for e in v):
                raise ConfigError(f"{_where(scen, run, key)} must be a list of strings, got {v!r}")
            out[key] = tuple(v)
    return out


@dataclass(frozen=True)
class RunSpec:
    """One run of a scenario, every key resolved (see module docstring for the keys and units)."""

    id: str
    label: str
    params: str
    set: Mapping[str, Any]
    plant: str
    model: str
    plant_options: Mapping[str, Any]
    controller: str
    controller_model: str
    controller_options: Mapping[str, Any]
    compensate: bool
    inputs_from: str
    reference: str
    drag: str
    flow_speed: float | None
    disturbance: str
    pipe: str | float
    gravity: bool
    t_end: float
    control_dt: float
    hold: str
    torque_limits: tuple[float, float] | None
    x0: tuple[float, ...] | None
    alpha_margin: float
    tags: tuple[str, ...]

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (for manifests)."""
        return {f.name: (dict(v) if isinstance(v := getattr(self, f.name), Mapping) else v)
                for f in dataclasses.fields(self)}

    def short(self) -> str:
        """Short description: controller[internal model] on plant[/equations]."""
        if self.controller == "none" or self.inputs_from:
            ctrl = f"replay of {self.inputs_from}" if self.inputs_from else "open loop"
        else:
            ctrl = f"{self.controller.upper()}[{self.controller_model}]"
        plant = self.plant + (f"/{self.model}" if self.plant == "analytic" else "")
        return f"{ctrl} on {plant}"


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: metadata, the runs (full or quick form) and the outputs."""

    name: str
    title: str
    description: str
    paper_figures: tuple[str, ...]
    runs: tuple[RunSpec, ...]
    figures: tuple[str, ...]
    video_run: str
    quick: bool
    source: str
    sweeps: tuple["SweepSpec", ...] = ()

    def run(self, run_id: str) -> RunSpec:
        """The run called ``run_id``."""
        for r in self.runs:
            if r.id == run_id:
                return r
        raise ConfigError(f"scenario {self.name!r} has no run {run_id!r}; runs: {', '.join(r.id for r in self.runs)}")

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(r.id for r in self.runs)


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package."""
    base = resources.files("pipesim") / _SCENARIO_DIR
    return sorted(p.name[:-5] for p in base.iterdir() if p.name.endswith(".toml"))


def scenario_path(name_or_file: str | Path) -> tuple[str, str]:
    """``(text, source)`` of a built-in scenario or a TOML file."""
    s = str(name_or_file)
    if s in builtin_scenarios():
        return (resources.files("pipesim") / _SCENARIO_DIR / f"{s}.toml").read_text(encoding="utf-8"), f"built-in {s}"
    p = Path(s)
    if os.path.lexists(p):
        return read_text(p, what="scenario file", expected="a UTF-8 TOML scenario"), str(p)
    raise ConfigError(f"scenario must be one of {', '.join(builtin_scenarios())} or a TOML file, got {s!r} (no such file)")


def load_scenario(name_or_file: str | Path, *, quick: bool = False) -> Scenario:
    """Load and validate a scenario (built-in name or TOML file); ``quick`` applies the quick overrides."""
    text, source = scenario_path(name_or_file)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"cannot parse scenario {source}: {exc}") from None
    return scenario_from_mapping(data, source=source, quick=quick)


def scenario_from_mapping(data: Mapping[str, Any], *, source: str = "mapping", quick: bool = False) -> Scenario:
    """Validate a parsed scenario mapping (see module docstring) and expand its runs."""
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"scenario {source}: key 'name' must be a non-empty string, got {name!r}")
    for key in data:
        if key not in _SCENARIO_KEYS:
            raise ConfigError(f"scenario {name!r}: top-level key {key!r} is unknown; expected one of "
                              f"{', '.join(_SCENARIO_KEYS)}")
    for key in ("title", "description"):
        if not isinstance(data.get(key, ""), str):
            raise ConfigError(f"scenario {name!r}: key {key!r} must be a string, got {data[key]!r}")
    figs = data.get("paper_figures", [])
    if not isinstance(figs, list) or not all(isinstance(f, str) for f in figs):
        raise ConfigError(f"scenario {name!r}: key 'paper_figures' must be a list of strings, got {figs!r}")
    defaults = _validate_run_values(name, "defaults", _check_table(name, None, "defaults", data.get("defaults", {})))
    if "id" in defaults:
        raise ConfigError(f"scenario {name!r}: key 'id' cannot be in [defaults]; each run needs its own")
    quick_over = _validate_run_values(name, "quick", _check_table(name, None, "quick", data.get("quick", {})))
    outputs = _check_table(name, None, "outputs", data.get("outputs", {}))
    for key in outputs:
        if key not in _OUTPUT_KEYS:
            raise ConfigError(f"scenario {name!r}: key 'outputs.{key}' is unknown; expected one of {', '.join(_OUTPUT_KEYS)}")
    ofigs = outputs.get("figures", [])
    if not isinstance(ofigs, list) or not all(isinstance(f, str) for f in ofigs):
        raise ConfigError(f"scenario {name!r}: key 'outputs.figures' must be a list of strings, got {ofigs!r}")
    for f in ofigs:
        if f not in FIGURE_KINDS:
            raise ConfigError(f"scenario {name!r}: key 'outputs.figures' has unknown figure {f!r}; "
                              f"known: {', '.join(FIGURE_KINDS)}")
    raw_runs = data.get("runs")
    if not isinstance(raw_runs, list) or not raw_runs:
        raise ConfigError(f"scenario {name!r}: key 'runs' must be a non-empty array of tables ([[runs]]), got {raw_runs!r}")
    runs: list[RunSpec] = []
    seen: set[str] = set()
    for k, raw in enumerate(raw_runs):
        if not isinstance(raw, dict):
            raise ConfigError(f"scenario {name!r}: runs[{k}] must be a table, got {raw!r}")
        raw = dict(raw)
        rq = raw.pop("quick", {})
        rid = raw.get("id")
        if not isinstance(rid, str):
            raise ConfigError(f"scenario {name!r}: runs[{k}] needs key 'id' (a string), got {rid!r}")
        vals = _validate_run_values(name, rid, raw)
        rq = _validate_run_values(name, f"{rid}.quick", _check_table(name, rid, "quick", rq))
        if rid in seen:
            raise ConfigError(f"scenario {name!r}: run id {rid!r} appears twice")
        merged = dict(RUN_DEFAULTS)
        merged.update(defaults)
        merged.update(vals)
        if quick:
            merged.update(quick_over)
            merged.update(rq)
        if merged["inputs_from"]:
            if merged["inputs_from"] not in seen:
                raise ConfigError(f"scenario {name!r}, run {rid!r}: key 'inputs_from' must name an earlier run, "
                                  f"got {merged['inputs_from']!r}; earlier runs: {', '.join(sorted(seen)) or 'none'}")
            merged["controller"] = "none"
        elif merged["controller"] == "none":
            raise ConfigError(f"scenario {name!r}, run {rid!r}: controller 'none' needs key 'inputs_from' "
                              "(the id of an earlier run whose inputs are replayed)")
        if merged["hold"] == "continuous" and merged["plant"] != "analytic":
            raise ConfigError(f"scenario {name!r}, run {rid!r}: key 'hold' = 'continuous' needs plant 'analytic', "
                              f"got plant {merged['plant']!r}")
        merged["label"] = merged["label"] or rid
        merged["set"] = dict(merged["set"])
        merged["tags"] = tuple(merged["tags"])
        seen.add(rid)
        runs.append(RunSpec(**merged))
    vrun = outputs.get("video_run", runs[0].id)
    if not isinstance(vrun, str) or vrun not in seen:
        raise ConfigError(f"scenario {name!r}: key 'outputs.video_run' must be a run id, got {vrun!r}")
    sweeps = _parse_sweeps(name, data.get("sweeps", []), {r.id: r for r in runs}, quick)
    return Scenario(name=name, title=data.get("title", name), description=data.get("description", ""),
                    paper_figures=tuple(figs), runs=tuple(runs), figures=tuple(ofigs), video_run=vrun,
                    quick=quick, source=source, sweeps=sweeps)


@dataclass(frozen=True)
class SweepSpec:
    """Initial-error sweep (domain of attraction, Figs. 13-14).

    Each base run is repeated from ``x0 = reference(0) + offset`` on ``phi`` or ``alpha``
    (``axis``) for every offset [rad], over ``t_end`` [s]; a run *converges* when it finishes and
    ``|e|`` on that axis at ``t_end`` is below ``tolerance`` [rad].
    """

    id: str
    bases: tuple[str, ...]
    axis: str
    offsets: tuple[float, ...]
    t_end: float
    tolerance: float

    def runs(self, scenario: "Scenario") -> list[tuple[str, float, RunSpec]]:
        """``(base id, offset, RunSpec)`` for every base and offset; ids ``<sweep>_<base>_<k>``."""
        from pipesim.references import make_reference

        out = []
        for b in self.bases:
            base = scenario.run(b)
            r0 = make_reference(base.reference).sample(0.0)
            x0 = [float(r0[0]), float(r0[1]), float(r0[3]), float(r0[4])]
            for k, off in enumerate(self.offsets):
                x = list(x0)
                x[0 if self.axis == "phi" else 2] += off
                spec = dataclasses.replace(base, id=f"{self.id}_{b}_{k}", label=f"{base.label}, offset {off:g} rad",
                                           x0=tuple(x), t_end=self.t_end, tags=base.tags + ("sweep",))
                out.append((b, off, spec))
        return out


def _parse_sweeps(name: str, raw, runs: Mapping[str, RunSpec], quick: bool) -> tuple[SweepSpec, ...]:
    if not isinstance(raw, list):
        raise ConfigError(f"scenario {name!r}: key 'sweeps' must be an array of tables ([[sweeps]]), got {raw!r}")
    out = []
    for k, sw in enumerate(raw):
        if not isinstance(sw, dict):
            raise ConfigError(f"scenario {name!r}: sweeps[{k}] must be a table, got {sw!r}")
        sid = sw.get("id")
        if not isinstance(sid, str) or not _ID_RE.match(sid):
            raise ConfigError(f"scenario {name!r}: sweeps[{k}] key 'id' must be a lower-case slug, got {sid!r}")
        for key in sw:
            if key not in _SWEEP_KEYS:
                raise ConfigError(f"scenario {name!r}, sweep {sid!r}: key {key!r} is unknown; expected one of "
                                  f"{', '.join(_SWEEP_KEYS)}")
        sw = dict(sw)
        q = sw.pop("quick", {})
        if not isinstance(q, dict) or any(key not in ("offsets", "t_end", "tolerance") for key in q):
            raise ConfigError(f"scenario {name!r}, sweep {sid!r}: key 'quick' must be a table of offsets, t_end, "
                              f"tolerance, got {q!r}")
        if quick:
            sw.update(q)
        bases = sw.get("bases")
        if not isinstance(bases, list) or not bases or not all(isinstance(b, str) for b in bases):
            raise ConfigError(f"scenario {name!r}, sweep {sid!r}: key 'bases' must be a non-empty list of run ids, "
                              f"got {bases!r}")
        for b in bases:
            if b not in runs:
                raise ConfigError(f"scenario {name!r}, sweep {sid!r}: key 'bases' names unknown run {b!r}")
        axis = sw.get("axis")
        if axis not in ("phi", "alpha"):
            raise ConfigError(f"scenario {name!r}, sweep {sid!r}: key 'axis' must be 'phi' or 'alpha', got {axis!r}")
        offs = sw.get("offsets")
        if not isinstance(offs, list) or not offs or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in offs):
            raise ConfigError(f"scenario {name!r}, sweep {sid!r}: key 'offsets' must be a non-empty list of "
                              f"numbers [rad], got {offs!r}")
        t_end = _check_number(name, sid, "t_end", sw.get("t_end"), positive=True)
        tol = _check_number(name, sid, "tolerance", sw.get("tolerance"), positive=True)
        out.append(SweepSpec(id=sid, bases=tuple(bases), axis=axis, offsets=tuple(float(v) for v in sorted(offs)),
                             t_end=t_end, tolerance=tol))
    return tuple(out)


# ------------------------------------------------------------------------------------------------
# building and executing a run through the package's public API

@dataclass
class BuiltRun:
    """The objects of one run, ready for :func:`pipesim.simulate.simulate`."""

    spec: RunSpec
    params: Any
    plant: Any
    controller: Any
    reference: Any
    simulate_kwargs: dict = field(default_factory=dict)


def build_params(spec: RunSpec):
    """The run's parameter set with its overrides."""
    from pipesim.params import load_params, with_overrides

    p = load_params(spec.params)
    return with_overrides(p, spec.set) if spec.set else p


def build_loads(spec: RunSpec, params) -> list:
    """Drag and disturbance loads of the run (``none`` dropped)."""
    from pipesim.loads.laws import make_disturbance, make_drag

    loads = [make_drag(spec.drag, params, flow_speed=spec.flow_speed), make_disturbance(spec.disturbance)]
    return [ld for ld in loads if ld.name != "none"]


def build_run(spec: RunSpec, *, results: Mapping[str, Any] | None = None) -> BuiltRun:
    """Plant, controller and reference of ``spec`` from the package's factories.

    ``results`` maps earlier run ids to their :class:`~pipesim.simulate.Result` (needed by
    ``inputs_from`` runs: the recorded ``u`` is replayed with zero-order hold, starting from the
    recorded initial state).
    """
    from pipesim.controllers import make_controller
    from pipesim.controllers.openloop import OpenLoopReplay
    from pipesim.dynamics import make_model
    from pipesim.plants import make_plant
    from pipesim.references import make_reference

    params = build_params(spec)
    loads = build_loads(spec, params)
    plant = make_plant(spec.plant, params, model=spec.model, pipe=spec.pipe, loads=loads,
                       control_dt=spec.control_dt, gravity=spec.gravity, **dict(spec.plant_options))
    reference = make_reference(spec.reference)
    x0 = None if spec.x0 is None else np.asarray(spec.x0, dtype=float)
    if spec.inputs_from:
        src = (results or {}).get(spec.inputs_from)
        if src is None:
            raise ConfigError(f"run {spec.id!r} replays the inputs of {spec.inputs_from!r}, which has no result")
        controller = OpenLoopReplay(src.t, src.u[:, 0], src.u[:, 1], interpolation="zoh",
                                    source=f"run {spec.inputs_from}")
        x0 = np.asarray(src.x[0], dtype=float) if x0 is None else x0
    else:
        cmodel = make_model(spec.controller_model, params, pipe=spec.pipe, gravity=spec.gravity)
        opts = dict(spec.controller_options)
        if spec.controller == "lqr":
            opts.setdefault("control_dt", spec.control_dt)
        controller = make_controller(spec.controller, model=cmodel, loads=loads, compensate=spec.compensate, **opts)
    kwargs = {"t_end": spec.t_end, "x0": x0, "torque_limits": spec.torque_limits,
              "alpha_margin": spec.alpha_margin, "hold": spec.hold}
    return BuiltRun(spec=spec, params=params, plant=plant, controller=controller, reference=reference,
                    simulate_kwargs=kwargs)


class WallClockGuard:
    """A plant proxy that stops a run cleanly once it has used ``limit`` seconds of wall time.

    Every attribute is the wrapped plant's; :meth:`step` and :meth:`step_feedback` first check the
    clock (the latter also inside the integrator, through the feedback law) and raise
    :class:`~pipesim.errors.SimulationFailure` with cause ``"wall-time limit"``, which the runner
    records as a failed run with the rows computed so far. Needed because the paper model's
    stiffness can slow its implicit integrator to a crawl once a run leaves the reference.
    """

    def __init__(self, plant, limit: float):
        self._plant = plant
        self._limit = float(limit)
        self._t0: float | None = None

    def __getattr__(self, name):
        return getattr(self._plant, name)

    def _check(self):
        import time

        from pipesim.errors import SimulationFailure

        now = time.perf_counter()
        if self._t0 is None:
            self._t0 = now
        elif now - self._t0 > self._limit:
            raise SimulationFailure(f"run stopped after {self._limit:g} s of wall time at t = {self._plant.t:.4g} s",
                                    time=float(self._plant.t), cause="wall-time limit")

    def reset(self, *args, **kwargs):
        self._t0 = None
        return self._plant.reset(*args, **kwargs)

    def step(self, u):
        self._check()
        return self._plant.step(u)


class _FeedbackWallClockGuard(WallClockGuard):
    """:class:`WallClockGuard` for plants with continuous feedback (``step_feedback``)."""

    def step_feedback(self, law):
        self._check()

        def guarded(t, x):
            self._check()
            return law(t, x)

        return self._plant.step_feedback(guarded)


def execute_run(spec: RunSpec, *, results: Mapping[str, Any] | None = None, scenario: str = "",
                wall_limit: float | None = None):
    """Build and run ``spec`` with :func:`pipesim.simulate.simulate`; returns ``(Result, BuiltRun)``.

    ``wall_limit`` [s]: stop the run (recorded as failed, cause ``"wall-time limit"``) after that
    much wall time.
    """
    from pipesim.simulate import simulate

    built = build_run(spec, results=results)
    meta = {"parameters": built.params.as_dict(), "scenario": scenario, "run": spec.as_dict()}
    plant = built.plant
    if wall_limit is not None:
        cls = _FeedbackWallClockGuard if hasattr(plant, "step_feedback") else WallClockGuard
        plant = cls(plant, wall_limit)
    res = simulate(plant, built.controller, built.reference, metadata=meta, **built.simulate_kwargs)
    return res, built


# ------------------------------------------------------------------------------------------------
# scenario -> options of ``pipesim run``

def run_cli_options(name_or_file: str | Path, *, index: int = 0, quick: bool = False) -> dict[str, Any]:
    """Options of ``pipesim run`` (argparse ``dest`` names, string values as on the command line) for run ``index``.

    Keys: ``params``, ``overrides`` (list of ``KEY=VALUE``), ``plant``, ``model``, ``controller``,
    ``controller_model``, ``reference``, ``drag``, ``flow_speed``, ``disturbance``, ``pipe``,
    ``x0``, ``t_end``, ``control_dt``, ``hold``, ``torque_limit``, ``alpha_margin``,
    ``compensate``, ``no_gravity``, plus ``integrator``, ``switching``, ``boundary_layer``,
    ``lqr_gains``, ``feedforward`` where the run sets them. Runs that replay another run's
    inputs (``inputs_from``) cannot be expressed as one ``pipesim run`` and are refused.
    """
    scen = load_scenario(name_or_file, quick=quick)
    if not isinstance(index, int) or not 0 <= index < len(scen.runs):
        raise ConfigError(f"--run must be an index 0..{len(scen.runs) - 1} of scenario {scen.name!r}, got {index!r}")
    r = scen.runs[index]
    if r.inputs_from:
        raise ConfigError(f"run {index} ({r.id!r}) of scenario {scen.name!r} replays the inputs of run "
                          f"{r.inputs_from!r}; use 'pipesim reproduce' for it")
    o: dict[str, Any] = {
        "params": r.params, "overrides": [f"{k}={v}" for k, v in r.set.items()], "plant": r.plant,
        "model": r.model, "controller": r.controller, "controller_model": r.controller_model,
        "reference": r.reference, "drag": r.drag,
        "flow_speed": None if r.flow_speed is None else repr(r.flow_speed), "disturbance": r.disturbance,
        "pipe": r.pipe if isinstance(r.pipe, str) else repr(r.pipe),
        "x0": None if r.x0 is None else ",".join(repr(v) for v in r.x0),
        "t_end": repr(r.t_end), "control_dt": repr(r.control_dt), "hold": r.hold,
        "torque_limit": None if r.torque_limits is None else ",".join(repr(v) for v in r.torque_limits),
        "alpha_margin": repr(r.alpha_margin), "compensate": r.compensate, "no_gravity": not r.gravity,
    }
    po, co = dict(r.plant_options), dict(r.controller_options)
    if "integrator" in po:
        o["integrator"] = po.pop("integrator")
    mapping = {"switching": "switching", "boundary_layer": "boundary_layer", "gains": "lqr_gains",
               "feedforward": "feedforward"}
    for k, dest in mapping.items():
        if k in co:
            v = co.pop(k)
            o[dest] = v if isinstance(v, str) else repr(v)
    if po or co:
        raise ConfigError(f"run {r.id!r} of scenario {scen.name!r} sets options pipesim run has no flag for: "
                          f"{', '.join(sorted(list(po) + list(co)))}")
    return o


def apply_to_namespace(args, name_or_file: str | Path, *, index: int = 0, quick: bool = False,
                       explicit: Sequence[str] = ()) -> Any:
    """Set the run options of a scenario on an argparse namespace of ``pipesim run``.

    Attributes named in ``explicit`` (options the user typed) are kept; the rest come from the
    scenario. Returns ``args``.
    """
    for k, v in run_cli_options(name_or_file, index=index, quick=quick).items():
        if k not in explicit:
            setattr(args, k, v)
    return args
