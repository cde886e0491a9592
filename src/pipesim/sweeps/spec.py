"""A sweep specification: a base run and the axes varied around it, read from TOML.

A spec file::

    name = "doa_matlab"                 # slug
    title = "..."
    description = "..."
    seed = 1                            # random axes draw from numpy's default_rng(seed)
    samples = 500                       # draws of the random axes (needed if any axis is random)
    batch_size = 64                     # analytic members integrated together in one worker task

    [base]                              # a scenario's run, then run keys replacing its keys...
    scenario = "matlab_study"
    run = "smc_corrected"
    t_end = 4.0                         # ...or only run keys (RunSpec's defaults for the rest)

    [[axes]]                            # a grid: values, or start/stop/num (linear, both ends)
    key = "offset.phi"
    start = -15.0
    stop = 15.0
    num = 31

    [[axes]]                            # a random axis: dist uniform (low, high), normal (mean,
    key = "set.mass"                    # std), lognormal (mean, sigma of log), choice (values)
    dist = "normal"
    mean = 5.0
    std = 0.25

    [outcome]                           # a member is "attracted" if it ends within these errors
    phi_tolerance = 0.05                # [rad]
    alpha_tolerance = 0.05              # [rad]

    [quick]                             # the --quick form: run keys of the base (one that an
    t_end = 0.5                         # axis varies fixes that axis), num (every grid axis), samples
    num = 3

An axis ``key`` is a run key (``controller``, ``t_end``, ``flow_speed``, ...), ``set.PARAMETER``,
``offset.phi|phi_dot|alpha|alpha_dot`` (added to the run's initial state: its ``x0``, or the
reference at t = 0), or ``controller_options.NAME``, ``plant_options.NAME``, ``drag_options.NAME``,
``disturbance_options.NAME``, or ``variant``: its ``values`` are tables of a ``name`` and run keys
applied together (``{ name = "lqr_table2", controller = "lqr", controller_options = { gains =
"table2" } }``), the name in the summary. Members are the Cartesian product of the grid axes (first axis
slowest) times the ``samples`` draws of the random axes (drawn all at once, axis by axis, in
file order), so a member's inputs depend on the spec alone.

:func:`load_sweep` validates the whole spec and every member's :class:`~pipesim.runs.RunSpec`
before anything runs; every error is one line naming the key or the member.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from pipesim.checks import check_int, check_mapping, check_number, check_str, found
from pipesim.errors import ConfigError, PipesimError
from pipesim.runs.spec import ID_RE, RUN_KEYS, RunSpec

__all__ = ["Axis", "Member", "SweepSpec", "load_sweep", "sweep_from_mapping", "builtin_sweeps", "OFFSET_KEYS"]

_SWEEP_DIR = "data/sweeps"
_TOP_KEYS = ("name", "title", "description", "seed", "samples", "batch_size", "base", "axes", "outcome", "quick")
_GRID_KEYS = ("key", "values", "start", "stop", "num")
_DISTS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "lognormal": ("mean", "sigma"),
          "choice": ("values",)}
#: ``offset.NAME`` -> index in the state (phi, phi_dot, alpha, alpha_dot).
OFFSET_KEYS = {"phi": 0, "phi_dot": 1, "alpha": 2, "alpha_dot": 3}
_OPTION_TABLES = ("controller_options", "plant_options", "drag_options", "disturbance_options")
#: Keys an axis may not vary: they name or describe the member, or replay another run.
_FIXED_RUN_KEYS = ("id", "label", "tags", "inputs_from")
#: Members of a sweep at most (the summary of 10^6 members is ~200 MB; refuse typos like num = 1e7).
MAX_MEMBERS = 1_000_000


def builtin_sweeps() -> list[str]:
    """Names of the sweep specs shipped with the package."""
    base = resources.files("pipesim") / _SWEEP_DIR
    return sorted(p.name[:-5] for p in base.iterdir() if p.name.endswith(".toml"))


@dataclass(frozen=True)
class Axis:
    """One varied key: ``values`` for a grid, or a distribution ``dist`` with its ``args``."""

    key: str
    values: tuple[Any, ...] = ()
    dist: str = ""
    args: Mapping[str, Any] = field(default_factory=dict)

    @property
    def random(self) -> bool:
        return bool(self.dist)

    @property
    def column(self) -> str:
        """Its column in the summary table."""
        return self.key

    def draw(self, rng: np.random.Generator, n: int) -> list[Any]:
        """``n`` draws of a random axis."""
        a = self.args
        if self.dist == "uniform":
            v = rng.uniform(a["low"], a["high"], n)
        elif self.dist == "normal":
            v = rng.normal(a["mean"], a["std"], n)
        elif self.dist == "lognormal":
            v = rng.lognormal(a["mean"], a["sigma"], n)
        else:
            idx = rng.integers(0, len(a["values"]), n)
            return [a["values"][i] for i in idx]
        return [float(e) for e in v]


@dataclass(frozen=True)
class Member:
    """One run of a sweep: its index, the axis values and the validated RunSpec."""

    index: int
    inputs: Mapping[str, Any]
    run: RunSpec

    @property
    def key(self) -> str:
        return self.run.key()


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: metadata, base run, axes, the members (full or quick form)."""

    name: str
    title: str
    description: str
    seed: int
    samples: int
    batch_size: int
    base: RunSpec
    axes: tuple[Axis, ...]
    phi_tolerance: float
    alpha_tolerance: float
    quick: bool
    source: str
    text: str
    members: tuple[Member, ...] = ()
    max_num: int | None = None

    def digest(self) -> str:
        """Hash of what determines the members (the spec text, the quick flag, a ``max_num`` cap)."""
        d = {"text": self.text, "quick": self.quick, **({"max_num": self.max_num} if self.max_num else {})}
        return hashlib.sha256(json.dumps(d).encode()).hexdigest()


def _where(name: str, key: str) -> str:
    return f"sweep {name!r}: key {key!r}"


def _check_target(name: str, key: Any, i: int) -> str:
    label = f"sweep {name!r}, axis {i + 1}: key 'key'"
    check_str(key, label, non_empty=True)
    head, _, tail = key.partition(".")
    if tail:
        if head == "offset":
            if tail not in OFFSET_KEYS:
                raise ConfigError(f"{label} {key!r}: offsets are offset.{', offset.'.join(OFFSET_KEYS)}")
            return key
        if head == "set" or head in _OPTION_TABLES:
            return key
        raise ConfigError(f"{label} {key!r} is unknown; an axis varies a run key, set.PARAMETER, "
                          f"offset.NAME or {'.NAME, '.join(_OPTION_TABLES)}.NAME")
    if key == "variant":
        return key
    if key in _FIXED_RUN_KEYS or key not in RUN_KEYS:
        raise ConfigError(f"{label} {key!r} is unknown or fixed; an axis varies one of the run keys "
                          f"{', '.join(k for k in RUN_KEYS if k not in _FIXED_RUN_KEYS)}, set.PARAMETER, "
                          f"offset.NAME or an option (controller_options.NAME, ...)")
    return key


def _parse_axis(name: str, raw: Any, i: int, quick_num: int | None) -> Axis:
    where = f"sweep {name!r}, axis {i + 1}"
    check_mapping(raw, where)
    key = _check_target(name, raw.get("key"), i)
    where = f"sweep {name!r}, axis {key!r}"
    if key == "variant":
        return _parse_variants(where, raw)
    if "dist" in raw:
        dist = raw["dist"]
        if dist not in _DISTS:
            raise ConfigError(f"{where}: key 'dist' must be one of {', '.join(_DISTS)}, got {found(dist)}")
        allowed = ("key", "dist") + _DISTS[dist]
        for k in raw:
            if k not in allowed:
                raise ConfigError(f"{where}: key {k!r} does not apply to dist {dist!r}; its keys: {', '.join(allowed)}")
        for k in _DISTS[dist]:
            if k not in raw:
                raise ConfigError(f"{where}: dist {dist!r} needs key {k!r}")
        args = {k: raw[k] for k in _DISTS[dist]}
        if dist == "choice":
            if not isinstance(args["values"], list) or not args["values"]:
                raise ConfigError(f"{where}: key 'values' must be a non-empty list, got {found(args['values'])}")
            args["values"] = tuple(args["values"])
        else:
            for k in _DISTS[dist]:
                args[k] = check_number(args[k], f"{where}: key {k!r}")
            if dist == "uniform" and not args["low"] < args["high"]:
                raise ConfigError(f"{where}: an empty range, low = {args['low']!r} must be < high = {args['high']!r}")
            if dist == "normal" and not args["std"] > 0:
                raise ConfigError(f"{where}: key 'std' must be > 0, got {args['std']!r}")
            if dist == "lognormal" and not args["sigma"] > 0:
                raise ConfigError(f"{where}: key 'sigma' must be > 0, got {args['sigma']!r}")
        return Axis(key=key, dist=dist, args=args)
    for k in raw:
        if k not in _GRID_KEYS:
            raise ConfigError(f"{where}: key {k!r} is unknown; a grid axis has {', '.join(_GRID_KEYS)} "
                              f"(a random axis: dist and {', '.join(sorted({a for v in _DISTS.values() for a in v}))})")
    if "values" in raw:
        if any(k in raw for k in ("start", "stop", "num")):
            raise ConfigError(f"{where}: give 'values' or 'start', 'stop', 'num', not both")
        vals = raw["values"]
        if not isinstance(vals, list) or not vals:
            raise ConfigError(f"{where}: key 'values' must be a non-empty list, got {found(vals)}")
        return Axis(key=key, values=tuple(vals))
    for k in ("start", "stop", "num"):
        if k not in raw:
            raise ConfigError(f"{where}: a grid axis needs 'values' or 'start', 'stop' and 'num' (missing {k!r})")
    a = check_number(raw["start"], f"{where}: key 'start'")
    b = check_number(raw["stop"], f"{where}: key 'stop'")
    num = check_int(raw["num"], f"{where}: key 'num'", minimum=1)
    if quick_num is not None:
        num = min(num, quick_num)
    if num > 1 and not a < b:
        raise ConfigError(f"{where}: an empty range, start = {a!r} must be < stop = {b!r}")
    if not math.isfinite(b - a):
        raise ConfigError(f"{where}: the range from start = {a!r} to stop = {b!r} is wider than a float holds")
    return Axis(key=key, values=tuple(float(v) for v in np.linspace(a, b, num)))


def _parse_variants(where: str, raw: Mapping[str, Any]) -> Axis:
    """``key = "variant"``: ``values`` is a list of tables, each a ``name`` and run keys applied together."""
    for k in raw:
        if k not in ("key", "values"):
            raise ConfigError(f"{where}: key {k!r} is unknown; a variant axis has key and values")
    vals = raw.get("values")
    if not isinstance(vals, list) or not vals:
        raise ConfigError(f"{where}: key 'values' must be a non-empty list of tables (name and run keys), "
                          f"got {found(vals)}")
    tables = {}
    for j, t in enumerate(vals):
        check_mapping(t, f"{where}, value {j + 1}")
        nm = t.get("name")
        check_str(nm, f"{where}, value {j + 1}: key 'name'", non_empty=True)
        if nm in tables:
            raise ConfigError(f"{where}: variant name {nm!r} appears twice")
        for k in t:
            if k != "name" and (k not in RUN_KEYS or k in _FIXED_RUN_KEYS):
                raise ConfigError(f"{where}, variant {nm!r}: key {k!r} is unknown or fixed; run keys: "
                                  f"{', '.join(k for k in RUN_KEYS if k not in _FIXED_RUN_KEYS)}")
        tables[nm] = {k: v for k, v in t.items() if k != "name"}
    return Axis(key="variant", values=tuple(tables), args={"tables": tables})


def _base_run(name: str, raw: Any, quick: bool, quick_keys: Mapping[str, Any], scenario_run=None) -> RunSpec:
    check_mapping(raw, _where(name, "base"))
    raw = dict(raw)
    scen, run = raw.pop("scenario", None), raw.pop("run", None)
    for k in raw:
        if k not in RUN_KEYS:
            raise ConfigError(f"sweep {name!r}, base: key {k!r} is unknown; the base has 'scenario', 'run' "
                              f"and run keys: {', '.join(RUN_KEYS)}")
    keys: dict[str, Any] = {}
    if scen is not None:
        check_str(scen, f"sweep {name!r}, base: key 'scenario'", non_empty=True)
        if run is None:
            raise ConfigError(f"sweep {name!r}, base: key 'scenario' needs key 'run' (the id of one of its runs)")
        check_str(run, f"sweep {name!r}, base: key 'run'")
        if scenario_run is None:
            raise ConfigError(f"sweep {name!r}, base: a scenario's run needs the scenario reader: "
                              "load_sweep(..., scenario_run=pipesim.study.scenarios.scenario_run_keys)")
        try:
            keys = dict(scenario_run(scen, run))
        except PipesimError as exc:
            raise ConfigError(f"sweep {name!r}, base: {exc}") from None
        if keys.get("inputs_from"):
            raise ConfigError(f"sweep {name!r}, base: run {run!r} replays another run ('inputs_from'); "
                              "a sweep member runs on its own")
    elif run is not None:
        raise ConfigError(f"sweep {name!r}, base: key 'run' needs key 'scenario'")
    keys.update(raw)
    if quick:
        keys.update(quick_keys)
    keys["id"] = "base"
    keys["label"] = ""
    try:
        return RunSpec.from_mapping(keys, where=f"sweep {name!r}, base")
    except PipesimError as exc:
        raise ConfigError(str(exc)) from None


def _initial_state(run: RunSpec) -> np.ndarray:
    """The state a run starts from without offsets: its ``x0`` or its reference at t = 0."""
    if run.x0 is not None:
        return np.asarray(run.x0, dtype=float)
    if run.reference == "none":
        return np.zeros(4)
    from pipesim.references import make_reference

    r = make_reference(run.reference).sample(0.0)
    return np.array([r[0], r[1], r[3], r[4]], dtype=float)


def _check_horizon(run: RunSpec, where: str, seen: dict[tuple, str]) -> None:
    """The reference must stay clear of the singular margin over the member's horizon (once per
    reference, horizon and margin)."""
    if run.reference == "none":
        return
    k = (run.reference, run.t_end, run.alpha_margin)
    if k not in seen:
        from pipesim.references import make_reference

        try:
            make_reference(run.reference).check_horizon(run.t_end, margin=run.alpha_margin)
            seen[k] = ""
        except PipesimError as exc:
            seen[k] = " ".join(str(exc).split())
    if seen[k]:
        raise ConfigError(f"{where}: {seen[k]}")


def _plain(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def member_keys(base: Mapping[str, Any], inputs: Mapping[str, Any], x_start: np.ndarray,
                variants: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """The run keys of one member: ``base`` (``RunSpec.as_dict()``) with the axis values applied
    (a variant's run keys first, then the other axes on top)."""
    keys = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in base.items()}
    if "variant" in inputs:
        keys.update(variants[inputs["variant"]])
    x = None
    for key, v in inputs.items():
        head, _, tail = key.partition(".")
        if key == "variant":
            continue
        if not tail:
            keys[key] = v
        elif head == "offset":
            x = x_start.copy() if x is None else x
            x[OFFSET_KEYS[tail]] += v
        else:
            keys[head] = {**keys[head], tail: v}
    if x is not None:
        keys["x0"] = [float(e) for e in x]
    return keys


def _members(name: str, base: RunSpec, axes: tuple[Axis, ...], samples: int, seed: int) -> tuple[Member, ...]:
    grids = [a for a in axes if not a.random]
    rnd = [a for a in axes if a.random]
    rng = np.random.default_rng(seed)
    draws = {a.key: a.draw(rng, samples) for a in rnd}
    n_grid = math.prod(len(a.values) for a in grids)
    n = n_grid * (samples if rnd else 1)
    if n > MAX_MEMBERS:
        raise ConfigError(f"sweep {name!r} has {n} members, beyond the limit of {MAX_MEMBERS}")
    x_start = _initial_state(base)
    base_d = base.as_dict()
    variants = next((a.args["tables"] for a in axes if a.key == "variant"), None)
    out = []
    alpha_limit = math.pi / 2 - 1e-3
    horizons: dict[tuple, str] = {}
    fits: dict[str, str] = {}
    for idx, combo in enumerate(itertools.product(*(a.values for a in grids), *( [range(samples)] if rnd else []))):
        inputs = {a.key: _plain(v) for a, v in zip(grids, combo)}
        if rnd:
            j = combo[-1]
            inputs.update({a.key: _plain(draws[a.key][j]) for a in rnd})
        inputs = {a.key: inputs[a.key] for a in axes}      # file order
        keys = member_keys(base_d, inputs, x_start, variants)
        keys["id"] = f"m{idx:06d}"
        keys["label"] = ""
        where = f"sweep {name!r}, member {idx} ({', '.join(f'{k} = {v!r}' for k, v in inputs.items())})"
        try:
            run = RunSpec.from_mapping(keys, where=where)
        except PipesimError as exc:
            raise ConfigError(str(exc)) from None
        if run.x0 is not None and abs(run.x0[2]) >= alpha_limit:
            raise ConfigError(f"{where}: initial alpha {run.x0[2]!r} rad is at or beyond the screw's singular "
                              f"limit |alpha| < {alpha_limit:.4f} rad")
        _check_horizon(run, where, horizons)
        _check_pipe_fits(run, where, fits)
        varied = {a.key for a in axes}            # an axis over a key the member ignores varies nothing
        if variants and "variant" in inputs:
            varied |= set(variants[inputs["variant"]])
        run.refuse_keys_that_do_not_apply(varied, where)
        out.append(Member(index=idx, inputs=inputs, run=run))
    return tuple(out)


def _check_pipe_fits(run: RunSpec, where: str, seen: dict) -> None:
    """Refuse, before anything runs, a member whose robot cannot sit in its pipe (a radius or
    profile point beyond the legs' reach, a deposit or bead taller than the travel left, overlapping
    deposits), whose plant cannot represent the pipe's features, or whose parameters the MuJoCo
    model cannot take (other than three wheels, no leg travel): the checks the plants make when
    they are built, without building them. ``seen`` caches one result per parameter set and pipe."""
    from pipesim.pipe import Pipe
    from pipesim.runs.execute import build_params

    key = json.dumps([run.params, run.set, run.plant, run.pipe], sort_keys=True, default=str)
    if key in seen:
        if seen[key]:
            raise ConfigError(f"{where}: {seen[key]}")
        return
    try:
        params = build_params(run)
        pipe = Pipe.parse(run.pipe)
        allowed = ("radius_profile", "friction_zones") + (("deposits", "weld_beads") if run.plant == "mujoco" else ())
        pipe.refuse_features(f"the {run.plant} plant", "the pipe features " + ", ".join(allowed), allowed=allowed)
        pipe.seated_params(params)
        pipe.check_for(params)
        if run.plant == "mujoco":
            from pipesim.multibody.mjcf import check_params

            check_params(params)
    except PipesimError as exc:
        seen[key] = str(exc)
        raise ConfigError(f"{where}: {exc}") from None
    seen[key] = ""


def _check_options(func: str, quick: Any, scenario_run: Any) -> None:
    from pipesim.checks import check_bool

    check_bool(quick, f"{func}(quick=...)")            # quick='no' was taken as true
    if scenario_run is not None and not callable(scenario_run):
        raise ConfigError(f"{func}(scenario_run=...) must be a function (scenario, run id) -> run keys, such as "
                          f"pipesim.study.scenarios.scenario_run_keys, or None; got {found(scenario_run)}")


def sweep_from_mapping(data: Mapping[str, Any], *, source: str = "mapping", text: str | None = None,
                       quick: bool = False, scenario_run=None, max_num: int | None = None) -> SweepSpec:
    """Validate a parsed spec (see the module docstring); every member's RunSpec is built.

    ``max_num``: at most that many values on every ``start``/``stop``/``num`` axis (a coarser
    form of the same grid, e.g. the one a study runs; the quick form's ``num`` caps it further).

    ``scenario_run(scenario, run_id) -> mapping of run keys`` reads a base that names a scenario's
    run (scenarios live in a layer above: :func:`pipesim.study.scenarios.scenario_run_keys`)."""
    check_mapping(data, "sweep spec")
    _check_options("sweep_from_mapping", quick, scenario_run)
    name = data.get("name", "")
    check_str(name, "sweep spec: key 'name'", non_empty=True)
    if not ID_RE.match(name):
        raise ConfigError(f"sweep spec: key 'name' must be a lower-case slug (a-z, 0-9, _ or -), got {name!r}")
    for k in data:
        if k not in _TOP_KEYS:
            raise ConfigError(f"{_where(name, k)} is unknown; a sweep has {', '.join(_TOP_KEYS)}")
    seed = check_int(data.get("seed", 0), _where(name, "seed"), minimum=0)
    qraw = check_mapping(data.get("quick", {}), _where(name, "quick"))
    quick_num = quick_samples = None
    quick_keys: dict[str, Any] = {}
    for k, v in qraw.items():
        if k == "num":
            quick_num = check_int(v, f"sweep {name!r}, quick: key 'num'", minimum=1)
        elif k == "samples":
            quick_samples = check_int(v, f"sweep {name!r}, quick: key 'samples'", minimum=1)
        elif k in RUN_KEYS and k not in _FIXED_RUN_KEYS:
            quick_keys[k] = v
        else:
            raise ConfigError(f"sweep {name!r}, quick: key {k!r} is unknown; the quick form has num, samples "
                              "and run keys of the base")
    raw_axes = data.get("axes", [])
    if not isinstance(raw_axes, list) or not raw_axes:
        raise ConfigError(f"{_where(name, 'axes')} must be a non-empty array of tables [[axes]], got {found(raw_axes)}")
    if max_num is not None:
        max_num = check_int(max_num, f"sweep {name!r}: max_num", minimum=1)
    cap = min(v for v in (max_num, quick_num if quick else None, math.inf) if v is not None)
    cap = None if cap == math.inf else int(cap)
    axes = tuple(_parse_axis(name, a, i, cap) for i, a in enumerate(raw_axes))
    if quick:   # a run key of the quick form that an axis varies fixes that axis to its value
        axes = tuple(Axis(key=a.key, values=(quick_keys[a.key],)) if a.key in quick_keys and not a.random else a
                     for a in axes)
    seen = set()
    for a in axes:
        if a.key in seen:
            raise ConfigError(f"sweep {name!r}: axis {a.key!r} appears twice")
        seen.add(a.key)
    if "x0" in seen and any(k.startswith("offset.") for k in seen):
        raise ConfigError(f"sweep {name!r}: axes 'x0' and 'offset.*' together are ambiguous; vary one of them")
    has_random = any(a.random for a in axes)
    if has_random and "samples" not in data:
        raise ConfigError(f"sweep {name!r}: random axes need key 'samples' (the number of draws)")
    if not has_random and "samples" in data:
        raise ConfigError(f"{_where(name, 'samples')} is for random axes; this sweep has none")
    samples = check_int(data.get("samples", 1), _where(name, "samples"), minimum=1)
    if quick and quick_samples is not None:
        samples = min(samples, quick_samples)
    batch = check_int(data.get("batch_size", 64), _where(name, "batch_size"), minimum=1)
    oraw = check_mapping(data.get("outcome", {}), _where(name, "outcome"))
    for k in oraw:
        if k not in ("phi_tolerance", "alpha_tolerance"):
            raise ConfigError(f"sweep {name!r}, outcome: key {k!r} is unknown; keys: phi_tolerance, alpha_tolerance")
    tol_phi = check_number(oraw.get("phi_tolerance", 0.05), f"sweep {name!r}, outcome: key 'phi_tolerance'",
                           positive=True)
    tol_alpha = check_number(oraw.get("alpha_tolerance", 0.05), f"sweep {name!r}, outcome: key 'alpha_tolerance'",
                             positive=True)
    for k in ("title", "description"):
        if k in data:
            check_str(data[k], _where(name, k))
    base = _base_run(name, data.get("base", {}), quick, quick_keys, scenario_run)
    members = _members(name, base, axes, samples, seed)
    return SweepSpec(name=name, title=str(data.get("title", name)), description=str(data.get("description", "")),
                     seed=seed, samples=samples, batch_size=batch, base=base, axes=axes, phi_tolerance=tol_phi,
                     alpha_tolerance=tol_alpha, quick=quick, source=source,
                     text=text if text is not None else json.dumps(data, sort_keys=True, default=str),
                     members=members, max_num=max_num)


def load_sweep(name_or_file: str | os.PathLike, *, quick: bool = False, scenario_run=None,
               max_num: int | None = None) -> SweepSpec:
    """A shipped spec by name or a TOML file, validated with all its members (``scenario_run``,
    ``max_num``: see :func:`sweep_from_mapping`; ``pipesim sweep`` passes the scenario reader)."""
    from pipesim.inputfiles import read_text

    if not isinstance(name_or_file, (str, os.PathLike)):
        raise ConfigError(f"load_sweep(name_or_file=...) must be a shipped spec's name ({', '.join(builtin_sweeps())}) "
                          f"or the path of a TOML file, got {found(name_or_file)}")
    _check_options("load_sweep", quick, scenario_run)
    s = str(name_or_file)
    if s in builtin_sweeps():
        text = (resources.files("pipesim") / _SWEEP_DIR / f"{s}.toml").read_text(encoding="utf-8")
        source = f"built-in {s}"
    elif os.path.lexists(s):
        text = read_text(Path(s), what="sweep spec", expected="a UTF-8 TOML sweep spec")
        source = s
    else:
        raise ConfigError(f"SPEC must be one of {', '.join(builtin_sweeps())} or a TOML file, got {s!r} (no such file)")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"sweep spec {source}: not valid TOML ({exc})") from None
    try:
        return sweep_from_mapping(data, source=source, text=text, quick=quick, scenario_run=scenario_run,
                                  max_num=max_num)
    except ConfigError as exc:
        if source.startswith("built-in") or source in str(exc):
            raise
        raise type(exc)(f"{exc} (in {source})") from None       # the file as well as the key
