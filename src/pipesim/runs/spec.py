"""The one description of a run: :class:`RunSpec`.

Every way of starting a run builds one (``pipesim run`` from its flags, a scenario's ``[[runs]]``
table, the Python API) and hands it to :func:`pipesim.runs.execute.execute`. A RunSpec is
validated key by key when it is made (names against the registries, each ``*_options`` key
against its entry's options, each ``set`` key against the parameter set's fields, numbers and
their ranges); an error names the key, what was expected and what was found.

Keys (:data:`RUN_KEYS`; units SI, angles in rad):

``id`` (slug), ``label``, ``params`` (``table1``, ``table3`` or a TOML file), ``set`` (parameter
overrides), ``plant`` (:data:`pipesim.plants.PLANTS`), ``model`` (the analytic plant's equations,
:data:`pipesim.dynamics.MODELS`), ``plant_options``, ``controller``
(:data:`pipesim.controllers.CONTROLLERS`), ``controller_model``, ``controller_options``,
``compensate``, ``inputs`` (CSV ``t,T_m,T_s`` replayed by controller ``none``), ``inputs_from``
(id of an earlier run of a scenario whose recorded inputs are replayed), ``reference``
(:data:`pipesim.references.REFERENCES`, a CSV file, or ``none`` in open loop), ``drag``
(:data:`pipesim.loads.DRAGS`), ``flow_speed`` [m/s, downward; None: the parameter set's; kept
only for a drag that takes it], ``drag_options``, ``disturbance``
(:data:`pipesim.loads.DISTURBANCES`), ``disturbance_options``, ``pipe``
(:class:`pipesim.pipe.Pipe`, or any spelling :meth:`Pipe.parse` accepts), ``gravity``,
``t_end`` [s], ``control_dt`` [s], ``hold`` (``zoh`` | ``continuous``), ``torque_limits`` [N m],
``x0``, ``alpha_margin`` [rad], ``tags``.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import re
from dataclasses import InitVar, dataclass, field
from pathlib import Path
from typing import Any, Mapping

from pipesim.checks import check_bool, check_choice, check_mapping, check_number, check_str, check_vector, found
from pipesim.errors import ConfigError, PipesimError
from pipesim.pipe import Pipe

__all__ = ["RunSpec", "RUN_DEFAULTS", "RUN_KEYS", "check_run_key", "ID_RE"]

#: A run id (and scenario name part of a path): lower-case slug.
ID_RE = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")
_HOLDS = ("zoh", "continuous")


def registries():
    """``{run key: Registry}`` of the keys whose value is a registry name."""
    from pipesim.controllers import CONTROLLERS
    from pipesim.dynamics import MODELS
    from pipesim.loads import DISTURBANCES, DRAGS
    from pipesim.plants import PLANTS
    from pipesim.references import REFERENCES

    return {"plant": PLANTS, "model": MODELS, "controller_model": MODELS, "controller": CONTROLLERS,
            "drag": DRAGS, "disturbance": DISTURBANCES, "reference": REFERENCES}


class _Where:
    """How a key is named in messages: a flag (``--t-end``) or ``<where>: key 't_end'``."""

    def __init__(self, where: str, names: Mapping[str, str] | None):
        self.where = where
        self.names = dict(names or {})

    def __call__(self, key: str) -> str:
        if key in self.names:
            return self.names[key]
        return f"{self.where}: key {key!r}" if self.where else f"key {key!r}"

    def name(self, key: str) -> str:
        """The key alone: its flag, or ``key 'k'``."""
        return self.names.get(key, f"key {key!r}")

    def prefix(self) -> str:
        return f"{self.where}: " if self.where else ""


def check_run_key(key: str, v: Any, label: str) -> Any:
    """One run key on its own (type, range, registry name), normalised; ``label`` names it.

    Checks that need other keys (options against the chosen entry, ``set`` against the parameter
    set, the horizon against the control interval) are made by :class:`RunSpec`.
    """
    if key == "id":
        check_str(v, label)
        if not ID_RE.match(v):
            raise ConfigError(f"{label} must be a lower-case slug (a-z, 0-9, _ or -), got {v!r}")
        return v
    if key in ("label", "inputs_from", "inputs"):
        return check_str(v, label)
    if key == "params":
        return check_str(v, label, non_empty=True)
    if key == "reference":
        check_str(v, label, non_empty=True)
        reg = registries()["reference"]
        if v in reg or v == "none":
            return v
        if not os.path.lexists(v):  # what else can go wrong with the file, its reader says
            raise ConfigError(f"{label} must be one of {', '.join(reg.names)}, none (open loop) or a CSV file, "
                              f"got {v!r}" + (" (no such file)" if v.lower().endswith(".csv") else ""))
        return v
    if key in ("plant", "model", "controller_model", "controller", "drag", "disturbance"):
        return registries()[key].get(v, label).name
    if key in ("set", "plant_options", "controller_options", "drag_options", "disturbance_options"):
        return check_mapping(v, label)
    if key in ("compensate", "gravity"):
        return check_bool(v, label)
    if key == "flow_speed":
        return check_number(v, label, allow_none=True)
    if key in ("t_end", "control_dt", "alpha_margin"):
        return check_number(v, label, positive=True)
    if key == "hold":
        return check_choice(v, label, _HOLDS)
    if key == "pipe":
        return Pipe.parse(v, where=label)
    if key == "torque_limits":
        return check_vector(v, label, 2, allow_none=True, positive=True)
    if key == "x0":
        return check_vector(v, label, 4, allow_none=True)
    if key == "tags":
        if not isinstance(v, (list, tuple)) or not all(isinstance(e, str) for e in v):
            raise ConfigError(f"{label} must be a list of strings, got {found(v)}")
        return tuple(v)
    raise ConfigError(f"{label} is unknown; run keys are: {', '.join(RUN_KEYS)}")


@functools.lru_cache(maxsize=8)
def _builtin_params(name: str):
    from pipesim.params import load_params

    return load_params(name)


def _load_params(name: str):
    from pipesim.params import builtin_param_sets, load_params

    return _builtin_params(name) if name in builtin_param_sets() else load_params(name)


def _file_digest(path: str) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as exc:
        raise ConfigError(f"cannot read {path!r}: {exc.strerror or exc}") from None


@dataclass(frozen=True)
class RunSpec:
    """One run, every key resolved (see the module docstring for the keys and units).

    Made with keywords (``RunSpec(controller="fl", t_end=1.0)``), :meth:`from_mapping` or
    :meth:`replace`; each validates everything. ``where`` and ``names`` only shape messages:
    ``where`` says where the description comes from (``"scenario 'x', run 'y'"``), ``names``
    maps keys to the command-line flags that set them (``{"t_end": "--t-end"}``).
    """

    id: str = "run"
    label: str = ""
    params: str = "table1"
    set: Mapping[str, Any] = field(default_factory=dict)
    plant: str = "analytic"
    model: str = "corrected"
    plant_options: Mapping[str, Any] = field(default_factory=dict)
    controller: str = "smc"
    controller_model: str = "corrected"
    controller_options: Mapping[str, Any] = field(default_factory=dict)
    compensate: bool = False
    inputs: str = ""
    inputs_from: str = ""
    reference: str = "eq50"
    drag: str = "none"
    flow_speed: float | None = None
    drag_options: Mapping[str, Any] = field(default_factory=dict)
    disturbance: str = "none"
    disturbance_options: Mapping[str, Any] = field(default_factory=dict)
    pipe: Pipe = field(default_factory=Pipe)
    gravity: bool = True
    t_end: float = 3.5
    control_dt: float = 1e-3
    hold: str = "zoh"
    torque_limits: tuple[float, float] | None = None
    x0: tuple[float, ...] | None = None
    alpha_margin: float = 1.4
    tags: tuple[str, ...] = ()
    where: InitVar[str | None] = None
    names: InitVar[Mapping[str, str] | None] = None

    def __post_init__(self, where, names):
        lab = _Where(f"run {self.id!r}" if where is None else where, names)
        put = functools.partial(object.__setattr__, self)
        for f in dataclasses.fields(self):
            put(f.name, check_run_key(f.name, getattr(self, f.name), lab(f.name)))
        self._check_together(lab, put)

    def _check_together(self, lab: _Where, put) -> None:
        """The checks that need several keys (options, parameter overrides, horizon, replay)."""
        reg = registries()
        put("label", self.label or self.id)
        put("controller_options", reg["controller"].get(self.controller).check_options(
            self.controller_options, lab("controller_options"), data=True))
        put("plant_options", reg["plant"].get(self.plant).check_options(
            self.plant_options, lab("plant_options"), data=True))
        if reg["drag"].get(self.drag).option("flow_speed") is None:
            put("flow_speed", None)  # a drag without a fluid speed: the key has no meaning for this run
        if "flow_speed" in self.drag_options:
            raise ConfigError(f"{lab('drag_options')}: the fluid speed is the run's key 'flow_speed', not a drag option")
        put("drag_options", reg["drag"].get(self.drag).check_options(
            self.drag_options, lab("drag_options"), data=True))
        put("disturbance_options", reg["disturbance"].get(self.disturbance).check_options(
            self.disturbance_options, lab("disturbance_options"), data=True))
        put("set", self._check_set(lab))
        if self.hold == "continuous" and self.plant != "analytic":
            raise ConfigError(f"{lab('hold')} = 'continuous' needs plant 'analytic', got plant {self.plant!r}")
        if self.inputs and self.inputs_from:
            raise ConfigError(f"{lab('inputs')}: give the inputs file or 'inputs_from', not both")
        if (self.inputs or self.inputs_from) and self.controller != "none":
            raise ConfigError(f"{lab('inputs' if self.inputs else 'inputs_from')} is only used with controller "
                              f"'none', got controller {self.controller!r}")
        if self.controller == "none" and not (self.inputs or self.inputs_from):
            raise ConfigError(f"{lab.prefix()}controller 'none' (open-loop replay) needs {lab.name('inputs')} FILE.csv "
                              "with columns t,T_m,T_s (or, in a scenario, 'inputs_from' an earlier run)")
        if self.inputs and not os.path.lexists(self.inputs):
            raise ConfigError(f"{lab('inputs')} must be a CSV file t,T_m,T_s, got {self.inputs!r} (no such file)")
        if self.reference == "none" and self.controller != "none":
            raise ConfigError(f"{lab('reference')} 'none' is for open loop (controller 'none'), got controller "
                              f"{self.controller!r}")
        ratio = self.t_end / self.control_dt
        if ratio < 1e12:  # beyond, the step limit of execute() refuses the run with its own message
            n = round(ratio)
            if n < 1 or abs(n * self.control_dt - self.t_end) > 1e-9 * max(1.0, self.t_end):
                raise ConfigError(f"{lab('t_end')} must be a whole number of control intervals of "
                                  f"{self.control_dt:g} s, got t_end = {self.t_end!r}")

    def _check_set(self, lab: _Where) -> dict[str, Any]:
        """``set`` checked against the parameter set's fields; the resolved values returned."""
        from pipesim.params import STRING_FIELDS, RobotParams, with_overrides

        try:
            base = _load_params(self.params)
        except PipesimError as exc:
            raise ConfigError(f"{lab.prefix()}{exc}") from None
        if not self.set:
            return {}
        fields = [f.name for f in dataclasses.fields(RobotParams) if f.name != "source"]
        for key, v in self.set.items():
            if key not in fields:
                raise ConfigError(f"{lab('set')}: parameter {key!r} is unknown; parameters: {', '.join(fields)}")
            if key in STRING_FIELDS:
                check_str(v, f"{lab('set')}: {key}")
            elif not isinstance(v, str):  # strings are the command line's, parsed by with_overrides
                check_number(v, f"{lab('set')}: {key}")
        try:
            p = with_overrides(base, self.set)
        except PipesimError as exc:
            raise ConfigError(f"{lab.prefix()}{exc}") from None
        return {key: getattr(p, key) for key in self.set}

    # ---- construction --------------------------------------------------------------------

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any], *, where: str | None = None,
                     names: Mapping[str, str] | None = None) -> "RunSpec":
        """A RunSpec from a mapping of run keys (a TOML table, :meth:`as_dict`); unknown keys refused."""
        check_mapping(d, where or "run")
        for key in d:
            if key not in RUN_KEYS:
                label = names.get(key) if names and key in names else (f"{where}: key {key!r}" if where
                                                                       else f"key {key!r}")
                raise ConfigError(f"{label} is unknown; run keys are: {', '.join(RUN_KEYS)}")
        return cls(**d, where=where, names=names)

    def replace(self, **keys) -> "RunSpec":
        """A copy with some keys changed, validated again."""
        return RunSpec.from_mapping({**self.as_dict(), **keys}, where=f"run {self.id!r}")

    # ---- views -------------------------------------------------------------------------------

    def as_dict(self) -> dict[str, Any]:
        """The resolved description as plain JSON-able values (lists, dicts; the pipe as its table)."""
        def plain(v):
            if isinstance(v, Pipe):
                return v.as_dict()
            if isinstance(v, Mapping):
                return {k: plain(e) for k, e in v.items()}
            if isinstance(v, (list, tuple)):
                return [plain(e) for e in v]
            return v
        return {f.name: plain(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def option_files(self) -> dict[str, str]:
        """``{"controller_options.gains_from": path, ...}``: every option of kind ``file``
        (:data:`pipesim.registry.OPTION_KINDS`) this run sets, on its plant, controller, drag and
        disturbance."""
        reg = registries()
        out = {}
        for key, kind in (("plant_options", "plant"), ("controller_options", "controller"),
                          ("drag_options", "drag"), ("disturbance_options", "disturbance")):
            entry = reg[kind].get(getattr(self, kind))
            for name, v in getattr(self, key).items():
                opt = entry.option(name)
                if opt is not None and opt.kind == "file" and v:
                    out[f"{key}.{name}"] = str(v)
        return out

    def files(self) -> dict[str, dict[str, str]]:
        """Every file the run reads, ``{what: {"path": as given, "sha256": of its bytes now}}``:
        ``params`` (a parameter file, not a built-in set), ``pipe`` (a pipe file), ``reference`` and
        ``inputs`` (CSV files), ``controller`` (a user controller's source) and each option of kind
        ``file`` (:meth:`option_files`, e.g. ``controller_options.gains_from``). A file that does not
        exist (yet) is left out: building the run refuses it. Recorded in the manifest's ``files``."""
        from pipesim.controllers.user import user_source
        from pipesim.params import builtin_param_sets

        paths = {}
        if self.params not in builtin_param_sets():
            paths["params"] = self.params
        if self.pipe.source:
            paths["pipe"] = self.pipe.source
        for k in ("reference", "inputs"):
            if getattr(self, k):
                paths[k] = getattr(self, k)
        paths.update(self.option_files())
        out = {k: {"path": p, "sha256": _file_digest(p)} for k, p in paths.items() if Path(p).is_file()}
        src = user_source(self.controller)
        if src is not None and src["sha256"]:
            out["controller"] = {"path": src.get("file") or src["path"], "sha256": src["sha256"]}
        return dict(sorted(out.items()))

    def key(self) -> str:
        """A stable hash (hex sha256) of what determines the run's result.

        Covers every key but ``id``, ``label`` and ``tags``, the resolved parameter values (so the
        contents of a parameter file), the pipe's resolved table (so the contents of a pipe file),
        and the contents (SHA-256) of the reference and inputs files, of a user controller's
        source file and of every file an option names (:meth:`option_files`, e.g. the LQR's
        ``gains_from``), so a saved run whose manifest holds the same key can be kept instead of
        run again. A replay (``inputs_from``) is keyed by its source's id; its caller must check
        the source too.
        """
        d = self.as_dict()
        for k in ("id", "label", "tags"):
            d.pop(k)
        p = _load_params(self.params)
        if self.set:
            from pipesim.params import with_overrides

            p = with_overrides(p, self.set)
        pd = p.as_dict()
        pd.pop("source", None)
        # the parameter and pipe files enter through their resolved values above (a comment
        # changed in them is the same run); a user controller by its source's digest below
        files = {k: f["sha256"] for k, f in self.files().items() if k not in ("params", "pipe", "controller")}
        from pipesim.controllers.user import user_source

        src = user_source(self.controller)
        if src is not None:
            files["controller"] = src["sha256"]
        text = json.dumps({"run": d, "parameters": pd, "files": files}, sort_keys=True, default=str)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    @property
    def n_steps(self) -> float:
        """Control intervals in the horizon, ``t_end / control_dt`` (a float: it may be huge)."""
        return self.t_end / self.control_dt

    def refuse_keys_that_do_not_apply(self, keys, where: str) -> None:
        """Refuse (:class:`ConfigError`) any of ``keys`` given for this run that means nothing for it,
        as ``pipesim run`` refuses the flag: ``model`` off the analytic plant, ``flow_speed`` without
        a drag that takes it, ``controller_model`` or ``compensate`` without a controller. For keys the
        user set for this run alone (a scenario run's own table, a sweep's axes), not defaults."""
        from pipesim.loads import DRAGS

        names = [e.name for e in DRAGS]
        takes_flow = self.drag not in names or DRAGS.get(self.drag).option("flow_speed") is not None
        for key, applies, why in (
                ("model", self.plant == "analytic", f"plant {self.plant!r} (the analytic plant's equations)"),
                ("flow_speed", takes_flow, f"drag {self.drag!r}"),
                ("controller_model", self.controller != "none", "controller 'none'"),
                ("compensate", self.controller != "none", "controller 'none'")):
            if key in keys and not applies:
                raise ConfigError(f"{where}: key {key!r} does not apply to {why}")

    def short(self) -> str:
        """Short description: controller[internal model] on plant[/equations]."""
        if self.controller == "none":
            ctrl = f"replay of {self.inputs_from or self.inputs}"
        elif registries()["controller"].is_resolved(self.controller):
            ctrl = f"{self.controller}[{self.controller_model}]"
        else:
            ctrl = f"{self.controller.upper()}[{self.controller_model}]"
        plant = self.plant + (f"/{self.model}" if self.plant == "analytic" else "")
        return f"{ctrl} on {plant}"


#: Default value of every run key (``label`` empty: the id).
RUN_DEFAULTS: dict[str, Any] = {
    f.name: f.default if f.default is not dataclasses.MISSING else f.default_factory()
    for f in dataclasses.fields(RunSpec)}
RUN_KEYS: tuple[str, ...] = tuple(RUN_DEFAULTS)
