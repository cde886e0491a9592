"""Scenarios: a study as data (TOML), expanded into run descriptions (:class:`~pipesim.runs.RunSpec`).

A scenario file has top-level keys ``name``, ``title``, ``description``, ``paper_figures``, a
``[defaults]`` table of run keys, a ``[quick]`` table of run keys that override every run in the
quick (CI) form, an ``[outputs]`` table, an array ``[[runs]]`` and an array ``[[sweeps]]``. Each
run is the defaults updated by its own keys; a run may hold its own ``[runs.quick]`` table,
applied after the scenario's ``[quick]``. The run keys are those of :class:`~pipesim.runs.RunSpec`
(:data:`~pipesim.runs.RUN_KEYS`; ``id`` is required and unique); ``inputs_from`` (the id of an
earlier run whose recorded inputs ``u`` are replayed open loop) implies ``controller = "none"``.
``pipe`` may be a name, an inclination or a ``[defaults.pipe]`` / ``[runs.pipe]`` table.

Each ``[[sweeps]]`` table names a sweep spec of :mod:`pipesim.sweeps` that the study runs (keys
``id``, ``spec``: a shipped spec or a TOML file, ``num``: at most that many values per grid axis,
``quick = { num = N }``; :class:`SweepSpec`); the domains of attraction (Figs. 13-14) are such
sweeps, and the claims read their summaries as ``"scenario/sweep:ID"``.

An optional array ``[[validation]]`` lists computations that are not one run (e.g. the steered
comparison of the plants; keys ``id``, ``step``, ``base``, ``t_end``, ``quick``;
:class:`ValidationSpec` and :mod:`pipesim.study.steps`). ``pipesim reproduce`` runs and records
sweeps and validation steps like runs.

Every key is validated on loading, options and parameter overrides included; an error names the
key (with the run's id), what was expected and what was found. Nothing here integrates anything:
:func:`pipesim.runs.execute` runs a RunSpec.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from pipesim.checks import check_mapping
from pipesim.errors import ConfigError
from pipesim.inputfiles import read_text
from pipesim.runs.execute import build_params  # noqa: F401  (kept importable here for the figures and claims)
from pipesim.runs.spec import ID_RE, RUN_DEFAULTS, RUN_KEYS, RunSpec, check_run_key
from pipesim.study.figure_registry import FIGURE_KINDS

__all__ = ["Scenario", "SweepSpec", "RunSpec", "load_scenario", "scenario_from_mapping", "builtin_scenarios",
           "scenario_path", "RUN_KEYS", "FIGURE_KINDS"]

_SCENARIO_DIR = "data/scenarios"
_ID_RE = ID_RE

_SCENARIO_KEYS = ("name", "title", "description", "paper_figures", "defaults", "quick", "outputs", "runs", "sweeps",
                  "validation")
_SWEEP_KEYS = ("id", "spec", "num", "quick")
_OUTPUT_KEYS = ("figures", "video_run")
_VALIDATION_KEYS = ("id", "step", "base", "t_end", "quick")


def _where(scen: str, run: str | None, key: str) -> str:
    return f"scenario {scen!r}" + (f", run {run!r}" if run else "") + f": key {key!r}"


def _check_table(scen, run, key, v):
    return check_mapping(v, _where(scen, run, key))


def _check_number(scen, run, key, v, *, positive=False):
    from pipesim.checks import check_number

    return check_number(v, _where(scen, run, key), positive=positive)


def _validate_run_values(scen: str, run: str | None, d: Mapping[str, Any]) -> dict[str, Any]:
    """Each run key of a partial table (``[defaults]``, ``[quick]``, a run) on its own; unknown keys refused.

    The checks that need the whole run (options against the controller, ``set`` against the
    parameter set) are made when the run's :class:`RunSpec` is built.
    """
    out: dict[str, Any] = {}
    for key, v in d.items():
        if key not in RUN_KEYS:
            raise ConfigError(f"{_where(scen, run, key)} is unknown; run keys are: {', '.join(RUN_KEYS)}")
        out[key] = check_run_key(key, v, _where(scen, run, key))
    return out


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
    validation: tuple["ValidationSpec", ...] = ()

    def run(self, run_id: str) -> RunSpec:
        """The run called ``run_id``."""
        for r in self.runs:
            if r.id == run_id:
                return r
        raise ConfigError(f"scenario {self.name!r} has no run {run_id!r}; runs: {', '.join(r.id for r in self.runs)}")

    def validation_of(self, result_id: str) -> "ValidationSpec | None":
        """The validation step whose results include ``result_id`` (``<step id>_<part>``), or None."""
        return next((v for v in self.validation if result_id in v.result_ids), None)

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


def scenario_run_keys(name_or_file: str | Path, run_id: str) -> dict[str, Any]:
    """The resolved run keys (``RunSpec.as_dict()``) of run ``run_id`` of a scenario (full form);
    the reader a sweep spec's base needs (:func:`pipesim.sweeps.load_sweep`)."""
    return load_scenario(name_or_file).run(run_id).as_dict()


def load_scenario(name_or_file: str | Path, *, quick: bool = False) -> Scenario:
    """Load and validate a scenario (built-in name or TOML file); ``quick`` applies the quick overrides."""
    from pipesim.checks import check_bool

    check_bool(quick, "load_scenario(quick=...)")
    if not isinstance(name_or_file, (str, os.PathLike)):
        raise ConfigError(f"load_scenario(name_or_file=...) must be a scenario name or the path of a TOML file, "
                          f"got {name_or_file!r} ({type(name_or_file).__name__})")
    text, source = scenario_path(name_or_file)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"cannot parse scenario {source}: {exc}") from None
    try:
        return scenario_from_mapping(data, source=source, quick=quick)
    except ConfigError as exc:
        if source.startswith("built-in") or source in str(exc):
            raise
        raise type(exc)(f"{exc} (in {source})") from None       # the file as well as the key


def scenario_from_mapping(data: Mapping[str, Any], *, source: str = "mapping", quick: bool = False) -> Scenario:
    """Validate a parsed scenario mapping (see module docstring) and expand its runs."""
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"scenario {source}: key 'name' must be a non-empty string, got {name!r}")
    if not _ID_RE.match(name):  # it names output folders: no separators, no '..'
        raise ConfigError(f"scenario {source}: key 'name' must be a lower-case slug (a-z, 0-9, _ or -), got {name!r}")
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
            own = {**vals, **(rq if quick else {})}.get("controller", "none")
            if own != "none":
                raise ConfigError(f"scenario {name!r}, run {rid!r}: key 'controller' = {own!r} and key 'inputs_from' "
                                  "contradict each other: a replay of another run's inputs has no controller "
                                  "(leave 'controller' out, or set it to 'none')")
            merged["controller"] = "none"
        seen.add(rid)
        run = RunSpec.from_mapping(merged, where=f"scenario {name!r}, run {rid!r}")
        # a key of the run's own table that means nothing for it ([defaults] serve runs of every kind)
        run.refuse_keys_that_do_not_apply({**vals, **(rq if quick else {})}, f"scenario {name!r}, run {rid!r}")
        runs.append(run)
    sweeps = _parse_sweeps(name, data.get("sweeps", []), source, quick)
    validation = _parse_validation(name, data.get("validation", []), {r.id: r for r in runs}, quick)
    vrun = outputs.get("video_run", runs[0].id)
    filmable = [*seen, *(rid for v in validation for rid in v.result_ids)]
    if not isinstance(vrun, str) or vrun not in filmable:
        raise ConfigError(f"scenario {name!r}: key 'outputs.video_run' must be a run id or a validation step's "
                          f"result id ({', '.join(filmable)}), got {vrun!r}")
    return Scenario(name=name, title=data.get("title", name), description=data.get("description", ""),
                    paper_figures=tuple(figs), runs=tuple(runs), figures=tuple(ofigs), video_run=vrun,
                    quick=quick, source=source, sweeps=sweeps, validation=validation)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep the study runs (domains of attraction, Figs. 13-14): a sweep spec of
    :mod:`pipesim.sweeps` (``spec``: a shipped spec's name or a TOML file, relative to the scenario
    file), its grid axes capped at ``num`` values (None: the spec's own; ``quick`` caps it again
    and the spec's quick form applies). The spec is read by :meth:`load` when the study runs it,
    not with the scenario (its base may name a run of this very scenario)."""

    id: str
    spec: str
    num: int | None
    quick: bool = False

    def load(self):
        """The :class:`pipesim.sweeps.SweepSpec` of this sweep (validated with all its members)."""
        from pipesim.sweeps import load_sweep

        try:
            return load_sweep(self.spec, quick=self.quick, scenario_run=scenario_run_keys, max_num=self.num)
        except ConfigError as exc:
            raise ConfigError(f"sweep {self.id!r}: {exc}") from None


def _id_tables(name: str, raw, array: str, label: str, keys: tuple[str, ...], quick_keys: tuple[str, ...],
               quick: bool):
    """``(id, table)`` of each table of the array of tables ``array`` (``[[sweeps]]``, ``[[validation]]``).

    The id must be a slug, every key one of ``keys``; the table's own ``quick`` table (keys
    ``quick_keys``) is applied when ``quick``. ``label`` names one table in messages (``sweep``).
    """
    if not isinstance(raw, list):
        raise ConfigError(f"scenario {name!r}: key {array!r} must be an array of tables ([[{array}]]), got {raw!r}")
    seen: set[str] = set()
    for k, t in enumerate(raw):
        if not isinstance(t, dict):
            raise ConfigError(f"scenario {name!r}: {array}[{k}] must be a table, got {t!r}")
        tid = t.get("id")
        if not isinstance(tid, str) or not _ID_RE.match(tid):
            raise ConfigError(f"scenario {name!r}: {array}[{k}] key 'id' must be a lower-case slug, got {tid!r}")
        if tid in seen:        # its results are saved under its id: two would write into one folder
            raise ConfigError(f"scenario {name!r}: {label} id {tid!r} appears twice")
        seen.add(tid)
        for key in t:
            if key not in keys:
                raise ConfigError(f"scenario {name!r}, {label} {tid!r}: key {key!r} is unknown; expected one of "
                                  f"{', '.join(keys)}")
        t = dict(t)
        q = t.pop("quick", {})
        if not isinstance(q, dict) or any(key not in quick_keys for key in q):
            raise ConfigError(f"scenario {name!r}, {label} {tid!r}: key 'quick' must be a table of "
                              f"{', '.join(quick_keys)}, got {q!r}")
        if quick:
            t.update(q)
        yield tid, t


def _parse_sweeps(name: str, raw, source: str, quick: bool) -> tuple[SweepSpec, ...]:
    from pipesim.sweeps import builtin_sweeps

    out = []
    for sid, sw in _id_tables(name, raw, "sweeps", "sweep", _SWEEP_KEYS, ("num",), quick):
        spec = sw.get("spec")
        if not isinstance(spec, str) or not spec:
            raise ConfigError(f"scenario {name!r}, sweep {sid!r}: key 'spec' must be a shipped sweep spec "
                              f"({', '.join(builtin_sweeps())}) or a TOML file, got {spec!r}")
        if spec not in builtin_sweeps():
            path = Path(spec) if Path(spec).is_absolute() or source.startswith("built-in") else Path(source).parent / spec
            if not path.is_file():
                raise ConfigError(f"scenario {name!r}, sweep {sid!r}: key 'spec' must be a shipped sweep spec "
                                  f"({', '.join(builtin_sweeps())}) or a TOML file, got {spec!r} (no such file)")
            spec = str(path)
        num = sw.get("num")
        if num is not None and (isinstance(num, bool) or not isinstance(num, int) or num < 1):
            raise ConfigError(f"scenario {name!r}, sweep {sid!r}: key 'num' must be an integer >= 1 (values per grid "
                              f"axis), got {num!r}")
        out.append(SweepSpec(id=sid, spec=spec, num=num, quick=quick))
    return tuple(out)


@dataclass(frozen=True)
class ValidationSpec:
    """A validation step of a scenario (:mod:`pipesim.study.steps`): a computation that is not one run.

    ``step`` names the kind (:data:`pipesim.study.steps.STEPS`), ``base`` the run whose parameters,
    pipe, gravity, control interval and reference it uses, ``t_end`` [s] its horizon (default the
    base run's). Its results are named ``<id>_<part>`` (:attr:`result_ids`).
    """

    id: str
    step: str
    base: str
    t_end: float

    @property
    def result_ids(self) -> tuple[str, ...]:
        from pipesim.study.steps import STEPS

        return tuple(f"{self.id}_{p}" for p in STEPS[self.step].parts)

    def short(self, result_id: str) -> str:
        """Short description of one result of the step."""
        from pipesim.study.steps import STEPS

        return f"validation {self.step} ({result_id.removeprefix(self.id + '_')}): {STEPS[self.step].description}"


def _parse_validation(name: str, raw, runs: Mapping[str, RunSpec], quick: bool) -> tuple[ValidationSpec, ...]:
    from pipesim.study.steps import STEP_NAMES

    out: list[ValidationSpec] = []
    taken = set(runs)
    for vid, v in _id_tables(name, raw, "validation", "validation", _VALIDATION_KEYS, ("t_end",), quick):
        step = v.get("step")
        if not isinstance(step, str) or step not in STEP_NAMES:
            raise ConfigError(f"scenario {name!r}, validation {vid!r}: key 'step' must be one of "
                              f"{', '.join(STEP_NAMES)}, got {step!r}")
        base = v.get("base")
        if base not in runs:
            raise ConfigError(f"scenario {name!r}, validation {vid!r}: key 'base' must name a run, got {base!r}; "
                              f"runs: {', '.join(runs)}")
        t_end = runs[base].t_end if "t_end" not in v else _check_number(name, vid, "t_end", v["t_end"], positive=True)
        spec = ValidationSpec(id=vid, step=step, base=base, t_end=t_end)
        for rid in spec.result_ids:
            if rid in taken:
                raise ConfigError(f"scenario {name!r}, validation {vid!r}: result id {rid!r} is already taken "
                                  "by a run or another validation step")
            taken.add(rid)
        out.append(spec)
    return tuple(out)
