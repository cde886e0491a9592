"""Your own controller: a class named ``FILE.py:Class`` or ``module:Class``.

:data:`pipesim.controllers.CONTROLLERS` resolves such a name into a registry
:class:`~pipesim.registry.Entry` (:func:`resolve_user_controller`), so a user's class is run like a
built-in one: ``pipesim run --controller my_ctrl.py:PD``, ``controller = "mypkg.ctrl:PD"`` in a
scenario, ``RunSpec(controller="my_ctrl.py:PD")`` or ``make_controller("my_ctrl.py:PD", ...)``.

The class follows :class:`pipesim.controllers.Controller`: ``__call__(t, x, r) -> u`` with ``x``
(4,) = (phi, phi', alpha, alpha') [rad, rad/s], ``r`` (6,) = (phi_d, phi_d', phi_d'', alpha_d,
alpha_d', alpha_d'') and ``u`` (2,) = (T_m, T_s) [N m]; optionally ``call_scalar(t, x, r)`` on
floats, ``reset()`` and ``describe() -> dict``. Subclassing ``Controller`` is not required.

It is constructed with the keyword arguments its ``__init__`` declares among :data:`CONTEXT`
(``params``: the run's :class:`~pipesim.params.RobotParams`; ``model``: the analytic model named
by the run's ``controller_model``; ``loads``: the run's drag and disturbance laws; ``control_dt``
[s]; ``compensate``: the run's flag), and with its other keyword arguments as the entry's options
(``--controller-option KEY=VALUE``, a scenario's ``controller_options``). Before the run it is
called once at ``t = 0`` with zero state and reference (then ``reset()``): a class that does not
load, does not follow the interface or returns the wrong shape is refused with one line.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from pipesim.controllers.base import Controller
from pipesim.errors import ConfigError
from pipesim.registry import Entry, Option

__all__ = ["CONTEXT", "is_user_spec", "resolve_user_controller", "user_source", "UserController"]

#: Keyword arguments a user's controller may declare to receive from the run.
CONTEXT = ("params", "model", "loads", "control_dt", "compensate")

_CACHE: dict[tuple, Entry] = {}


def _split(name: str) -> tuple[str, str] | None:
    """``(source, class name)`` of ``FILE.py:Class`` or ``module:Class``, else None."""
    src, sep, cls = name.rpartition(":")
    if not sep or not src or not cls.isidentifier():
        return None
    if not src.endswith(".py") and not all(p.isidentifier() for p in src.split(".")):
        return None
    return src, cls


def is_user_spec(name: Any) -> bool:
    """Whether ``name`` has the form ``FILE.py:Class`` or ``module:Class``."""
    return isinstance(name, str) and _split(name) is not None


def _digest(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def user_source(name: str) -> dict | None:
    """Where the class of ``name`` comes from: ``{"file" or "module", "path", "sha256"}`` (None if
    ``name`` is not a user controller or its source cannot be found)."""
    parts = _split(name) if isinstance(name, str) else None
    if parts is None:
        return None
    src, _cls = parts
    if src.endswith(".py"):
        path = os.path.abspath(src)
        return {"file": src, "path": path, "sha256": _digest(path)} if os.path.isfile(path) else None
    try:
        found = importlib.util.find_spec(src)
    except (ImportError, ValueError):
        found = None
    origin = getattr(found, "origin", None)
    if not origin or not os.path.isfile(origin):
        return {"module": src, "path": None, "sha256": None}
    return {"module": src, "path": origin, "sha256": _digest(origin)}


def _load_module(src: str, where: str, name: str):
    if src.endswith(".py"):
        path = os.path.abspath(src)
        if not os.path.isfile(path):
            raise ConfigError(f"{where} {name!r}: no such file {src!r}")
        digest = _digest(path)
        modname = f"pipesim_user_{Path(path).stem}_{digest[:12]}"
        if modname in sys.modules:
            return sys.modules[modname]
        spec = importlib.util.spec_from_file_location(modname, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[modname] = module          # dataclasses and pickling look the module up
        try:
            spec.loader.exec_module(module)
        except BaseException as exc:
            del sys.modules[modname]
            if isinstance(exc, KeyboardInterrupt):
                raise
            raise ConfigError(f"{where} {name!r}: {src} does not load: {_one_line(exc)}") from None
        return module
    try:
        return importlib.import_module(src)
    except ModuleNotFoundError as exc:
        if os.getcwd() not in sys.path and exc.name and src.split(".")[0] == exc.name.split(".")[0]:
            sys.path.insert(0, os.getcwd())    # the console script has no cwd on its path; python -m has
            try:
                return importlib.import_module(src)
            except Exception as exc2:  # noqa: BLE001 - any error of the user's module is one line
                raise ConfigError(f"{where} {name!r}: module {src!r} does not load: {_one_line(exc2)}") from None
        raise ConfigError(f"{where} {name!r}: module {src!r} does not load: {_one_line(exc)}") from None
    except Exception as exc:  # noqa: BLE001
        raise ConfigError(f"{where} {name!r}: module {src!r} does not load: {_one_line(exc)}") from None


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    if isinstance(exc, SyntaxError) and exc.lineno:
        text = f"{exc.msg} (line {exc.lineno})"
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _load_class(name: str, where: str):
    src, clsname = _split(name)
    module = _load_module(src, where, name)
    cls = getattr(module, clsname, None)
    if cls is None:
        classes = sorted(k for k, v in vars(module).items() if inspect.isclass(v) and v.__module__ == module.__name__)
        raise ConfigError(f"{where} {name!r}: {src} has no class {clsname!r} (its classes: "
                          f"{', '.join(classes) or 'none'})")
    if not inspect.isclass(cls):
        raise ConfigError(f"{where} {name!r}: {clsname} in {src} is a {type(cls).__name__}, not a class")
    if getattr(cls, "__call__", None) is None or "__call__" not in {k for c in cls.__mro__[:-1] for k in vars(c)}:
        raise ConfigError(f"{where} {name!r}: class {clsname} has no __call__(t, x, r) -> (T_m, T_s); "
                          "see pipesim.controllers.Controller")
    if inspect.isabstract(cls):
        missing = ", ".join(sorted(getattr(cls, "__abstractmethods__", ())))
        raise ConfigError(f"{where} {name!r}: class {clsname} is abstract (not implemented: {missing})")
    return cls


def _signature(cls, where: str, name: str):
    try:
        sig = inspect.signature(cls)
    except (TypeError, ValueError):
        return [], []
    context, options = [], []
    for p in sig.parameters.values():
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        if p.kind == p.POSITIONAL_ONLY:
            raise ConfigError(f"{where} {name!r}: {cls.__name__}.__init__ argument {p.name!r} is positional-only; "
                              "pipesim passes every argument by keyword")
        if p.name in CONTEXT:
            context.append(p.name)
        else:
            options.append(p)
    return context, options


def resolve_user_controller(name: str, where: str = "controller", *, probe: bool = False) -> Entry | None:
    """The registry entry of the class named ``name`` (``FILE.py:Class`` or ``module:Class``).

    None if ``name`` is not of that form; with ``probe`` only the form is checked. Raises
    :class:`ConfigError` (one line: what is wrong) if the class does not load or does not
    follow the interface. Entries are cached per name and file contents.
    """
    if not is_user_spec(name):
        return None
    if probe:
        return Entry(name, None, "a user's controller")
    src, _ = _split(name)
    stamp = None
    if src.endswith(".py"):
        try:
            st = os.stat(src)
            stamp = (os.path.abspath(src), st.st_mtime_ns, st.st_size)
        except OSError:
            raise ConfigError(f"{where} {name!r}: no such file {src!r}") from None
    key = (name, stamp)
    if key in _CACHE:
        return _CACHE[key]
    cls = _load_class(name, where)
    context, params = _signature(cls, where, name)
    required = tuple(p.name for p in params if p.default is inspect.Parameter.empty)
    options = tuple(
        Option(p.name, "value", None if p.default is inspect.Parameter.empty else _plain(p.default),
               f"option of {cls.__name__}" + (" (required)" if p.name in required else ""))
        for p in params)

    def factory(*, model=None, inputs=None, loads=(), compensate=False, name=name, params=None, control_dt=None,
                **opts):
        missing = [r for r in required if r not in opts]
        if missing:
            raise ConfigError(f"controller {name!r} needs option {missing[0]!r} (--controller-option "
                              f"{missing[0]}=VALUE, or controller_options in a scenario)")
        run_context = {"params": params, "model": model, "loads": tuple(loads), "control_dt": control_dt,
                       "compensate": compensate}
        kwargs = {k: run_context[k] for k in context}
        try:
            inner = cls(**kwargs, **opts)
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - the user's constructor: one line, whatever it raised
            raise ConfigError(f"controller {name!r}: {cls.__name__}({', '.join([*kwargs, *opts])}) raised "
                              f"{_one_line(exc)}") from None
        return UserController(inner, name, source=user_source(name), options=opts, context=tuple(context))

    entry = Entry(name, factory, f"{cls.__module__}.{cls.__qualname__} (a user's controller)", options)
    _CACHE[key] = entry
    return entry


def _plain(v: Any) -> Any:
    return v if isinstance(v, (int, float, str, bool, type(None))) else repr(v)


class UserController(Controller):
    """A user's controller as pipesim runs it: calls checked, errors as one line.

    Parameters
    ----------
    inner : object
        The user's instance (``inner(t, x, r) -> (T_m, T_s)``).
    name : str
        Its ``FILE.py:Class`` / ``module:Class`` name.
    source, options, context
        For :meth:`describe`: where the class came from, its options and the run's arguments it took.
    """

    def __init__(self, inner, name: str, *, source: dict | None = None, options: dict | None = None,
                 context: tuple[str, ...] = ()):
        self.inner = inner
        self.name = name
        self.source = source
        self.options = dict(options or {})
        self.context = context
        own = getattr(inner, "call_scalar", None)
        self._scalar = own if callable(own) else None
        self._probe()

    def _where(self) -> str:
        return f"controller {self.name!r}"

    def _probe(self) -> None:
        """Call the law once on zero state and reference at t = 0 (array and float paths), then reset."""
        t, x, r = 0.0, np.zeros(4), np.zeros(6)
        try:
            u = self.inner(t, x, r)
        except (Exception, SystemExit) as exc:  # noqa: BLE001
            raise ConfigError(f"{self._where()}: __call__(t=0, x=zeros(4), r=zeros(6)) raised {_one_line(exc)}") from None
        self._check_shape(u, (2,), "__call__(t, x (4,), r (6,))", ConfigError)
        if self._scalar is not None:
            try:
                us = self._scalar(t, (0.0,) * 4, (0.0,) * 6)
            except (Exception, SystemExit) as exc:  # noqa: BLE001
                raise ConfigError(f"{self._where()}: call_scalar(t=0, x=4 zeros, r=6 zeros) raised "
                                  f"{_one_line(exc)}") from None
            self._check_shape(us, (2,), "call_scalar(t, x, r)", ConfigError)
        own = getattr(self.inner, "describe", None)
        if callable(own):                # its result goes into the manifest: checked now, not at the save
            try:
                d = own()
            except (Exception, SystemExit) as exc:  # noqa: BLE001
                raise ConfigError(f"{self._where()}: describe() raised {_one_line(exc)}") from None
            problem = _not_json(d)
            if problem:
                raise ConfigError(f"{self._where()}: describe() must return a dict of JSON values (numbers, "
                                  f"strings, lists, dicts), {problem}")
        self.reset()

    def _check_shape(self, u, shape, call: str, error=ValueError):
        try:
            arr = np.asarray(u, dtype=float)
        except (TypeError, ValueError):
            raise error(f"{self._where()}: {call} must return (T_m, T_s) numbers, got {type(u).__name__} "
                        f"{u!r:.60}") from None
        if arr.shape != shape:
            raise error(f"{self._where()}: {call} must return shape {shape} (T_m, T_s), got shape {arr.shape}")
        return arr

    def __call__(self, t, x, r):
        x = np.asarray(x, dtype=float)
        r = np.asarray(r, dtype=float)
        try:
            u = self.inner(t, x, r)
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - the run records it as the controller's failure
            raise ValueError(f"{type(exc).__name__}: {exc}") from exc
        return self._check_shape(u, np.broadcast_shapes(x.shape[:-1], r.shape[:-1]) + (2,),
                                 f"__call__(t, x {x.shape}, r {r.shape})")

    def call_scalar(self, t, x, r):
        try:
            u = self._scalar(t, x, r) if self._scalar is not None else self.inner(t, np.asarray(x, dtype=float),
                                                                                 np.asarray(r, dtype=float))
            return float(u[0]), float(u[1])
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - ValueError: simulate records the run as failed
            raise ValueError(f"{type(exc).__name__}: {exc}") from exc

    def reset(self) -> None:
        reset = getattr(self.inner, "reset", None)
        if callable(reset):
            reset()

    def describe(self) -> dict:
        d = {"controller": self.name, "class": f"{type(self.inner).__module__}.{type(self.inner).__qualname__}",
             "source": self.source, "options": self.options, "receives": list(self.context)}
        own = getattr(self.inner, "describe", None)
        if callable(own):
            try:
                own_d = own()
                problem = _not_json(own_d)
                d["own"] = f"describe() {problem}" if problem else own_d
            except (Exception, SystemExit) as exc:  # noqa: BLE001 - a manifest entry, never a failed run
                d["own"] = f"describe() raised {_one_line(exc)}"
        return d


def _not_json(d: Any) -> str:
    """Why ``d`` (what a user's ``describe()`` returned) cannot be stored in a manifest, or ``""``."""
    import json

    def plain(v):                 # what the manifest writer turns into JSON types (numpy values, paths)
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, Path):
            return str(v)
        raise TypeError(f"Object of type {type(v).__name__} is not JSON serializable")

    if not isinstance(d, dict):
        return f"got {type(d).__name__} {d!r:.60}"
    try:
        json.dumps(d, default=plain)
    except (TypeError, ValueError) as exc:
        return f"got a value that is not: {exc}"
    return ""
