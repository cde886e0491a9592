"""External loads on the robot: fluid drag (Eq. 60, Eq. 14's form) and generic disturbances (Eq. 59).

One definition of each law, used by the analytic plant, the MuJoCo drag plugin and the
controllers that compensate a load. Every load answers, for a batch of states, with

* :meth:`Load.axial_force` ``(t, x, z_dot) -> (...)``: a force along the pipe axis [N, +z up], and
* :meth:`Load.generalized_force` ``(t, x, z_dot, model) -> (..., 2)``: ``(Q_phi, Q_alpha)`` [N m]
  applied directly to the rotor and the steering.

An analytic plant applies ``R tan(alpha) F_axial + Q_phi`` to the phi equation; the MuJoCo plant
applies ``F_axial`` through ``xfrc_applied`` on the stator and ``Q`` on the joints, so the
screw contact carries the axial load as it would in the pipe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipesim.checks import check_instance, found
from pipesim.errors import ConfigError
from pipesim.params import RobotParams
from pipesim.registry import Entry, Option, Registry

__all__ = ["Load", "NoLoad", "Eq60Drag", "Eq14Drag", "SinDisturbance", "make_drag", "make_disturbance",
           "DRAGS", "DISTURBANCES", "DRAG_NAMES", "DISTURBANCE_NAMES", "check_loads"]


class Load:
    """A load on the robot; subclasses override one or both methods."""

    name = "none"

    def axial_force(self, t: float, x: np.ndarray, z_dot: np.ndarray) -> np.ndarray:
        """Force along +z [N], shape ``x.shape[:-1]``."""
        return np.zeros(np.shape(x)[:-1])

    def generalized_force(self, t: float, x: np.ndarray, z_dot: np.ndarray, model) -> np.ndarray:
        """Direct generalized forces ``(Q_phi, Q_alpha)`` [N m], shape ``x.shape[:-1] + (2,)``."""
        return np.zeros(np.shape(x)[:-1] + (2,))

    def axial_force_scalar(self, t: float, x, z_dot: float) -> float:
        """:meth:`axial_force` for one state (``x`` 4 floats, ``z_dot`` a float) as a float [N].

        The default goes through the numpy method; laws whose formula works on floats override it
        with that same formula (the MuJoCo plant evaluates its loads every control interval).
        """
        return float(self.axial_force(t, np.asarray(x, dtype=float), np.float64(z_dot)))

    def generalized_force_scalar(self, t: float, x, z_dot: float, model) -> tuple[float, float]:
        """:meth:`generalized_force` for one state as two floats ``(Q_phi, Q_alpha)`` [N m] (via numpy)."""
        q = self.generalized_force(t, np.asarray(x, dtype=float), np.float64(z_dot), model)
        return float(q[0]), float(q[1])

    def terms(self, ops, t: float, phid, a, ad, m_phi, R: float):
        """``(Q_phi, Q_alpha, F_axial)`` in the form the analytic plants use, for floats (``ops`` =
        :mod:`math`) or arrays (``ops`` = numpy), with the screw kinematics' ``z_dot = R tan(a) phid``.

        ``Q_phi`` here includes ``R tan(a) F_axial``. The generic version goes through the numpy
        methods; the shipped laws override it with their own formula (the same one their numpy
        methods use), because numpy on scalars costs more than the physics.
        """
        arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (phid, a, ad)))
        x = np.stack([np.zeros_like(arrays[0]), *arrays], axis=-1)
        z_dot = R * np.tan(x[..., 2]) * x[..., 1]
        f = self.axial_force(t, x, z_dot)
        q = self.generalized_force(t, x, z_dot, _MassOnly(m_phi))
        q_phi = q[..., 0] + R * np.tan(x[..., 2]) * f
        if ops is math:
            return float(q_phi), float(q[..., 1]), float(f)
        return q_phi, q[..., 1], f

    def describe(self) -> dict:
        return {"name": self.name}


class _MassOnly:
    """Stand-in model that knows only ``m_phi`` (for :meth:`Load.terms`' generic path)."""

    def __init__(self, m_phi):
        self._m_phi = m_phi

    def mass(self, x):
        m = np.broadcast_to(np.asarray(self._m_phi, dtype=float), np.shape(x)[:-1])
        return np.stack([m, np.zeros_like(m)], axis=-1)


class NoLoad(Load):
    """No load."""

    def terms(self, ops, t, phid, a, ad, m_phi, R):
        return 0.0, 0.0, 0.0


@dataclass(frozen=True)
class _FluidSpec:
    density: float
    drag_coefficient: float
    area: float
    flow_speed: float  # speed of the fluid towards -z (downward), m/s; negative means upward flow


class Eq60Drag(Load):
    """Eq. 60 drag along the pipe axis, sign-aware.

    ``F = -A C_D rho u |u|`` with ``u = z_dot - v_fluid`` the robot's axial velocity relative to
    the fluid; the fluid moves towards -z at ``flow_speed``, so ``u = z_dot + flow_speed``. For the
    paper's case (robot climbing, fluid flowing down) ``|F| = A C_D rho (R phi' tan(a) + v)^2`` as
    printed (no factor 1/2). ``half=True`` gives the textbook ``rho u^2 / 2`` form.
    """

    name = "eq60"

    def __init__(self, params: RobotParams, *, flow_speed: float | None = None, half: bool = False,
                 density: float | None = None):
        v = params.flow_speed if flow_speed is None else float(flow_speed)
        rho = params.fluid_density if density is None else float(density)
        for key, val in (("flow_speed", v), ("density", rho)):
            if not math.isfinite(val):
                raise ConfigError(f"{key} must be finite, got {val}")
        if rho < 0:
            raise ConfigError(f"density must be >= 0 kg/m^3, got {rho}")
        self.spec = _FluidSpec(rho, params.drag_coefficient, params.drag_area, v)
        self.half = bool(half)
        self._k = (0.5 if half else 1.0) * params.drag_area * params.drag_coefficient * rho

    def relative_velocity(self, z_dot):
        """Axial velocity of the robot relative to the fluid [m/s] (float or array)."""
        return z_dot + self.spec.flow_speed

    def force(self, z_dot):
        """Eq. 60 at axial velocity ``z_dot`` [m/s]: the one definition, for floats and arrays [N]."""
        u = self.relative_velocity(z_dot)
        return -self._k * u * abs(u)

    def axial_force(self, t, x, z_dot):
        return self.force(np.asarray(z_dot, dtype=float))

    def axial_force_scalar(self, t, x, z_dot):
        return self.force(z_dot)

    def terms(self, ops, t, phid, a, ad, m_phi, R):
        ta = ops.tan(a)
        f = self.force(R * ta * phid)
        return R * ta * f, 0.0, f

    def describe(self) -> dict:
        return {"name": self.name, "density": self.spec.density, "drag_coefficient": self.spec.drag_coefficient,
                "area": self.spec.area, "flow_speed_down": self.spec.flow_speed, "half": self.half}


class Eq14Drag(Load):
    """The drag torque printed in Eq. 14: ``-A C_D b rho sin(a) (R phi' sin(a) + v)^2 / 2`` on phi.

    Kept as printed (``b`` and ``sin`` where the kinematics give ``R`` and ``tan``; no sign
    awareness) so the paper's model can be run as the paper ran it.
    """

    name = "eq14"

    def __init__(self, params: RobotParams, *, flow_speed: float | None = None):
        self.params = params
        self.flow_speed = params.flow_speed if flow_speed is None else float(flow_speed)

    def torque(self, ops, phid, a):
        """The printed torque on phi [N m]: the one definition, ``ops`` numpy or :mod:`math`."""
        p = self.params
        s = ops.sin(a)
        w = p.pipe_radius * phid * s + self.flow_speed
        return -p.drag_area * p.drag_coefficient * p.leg_length * p.fluid_density * s * w * w / 2.0

    def generalized_force(self, t, x, z_dot, model):
        x = np.asarray(x, dtype=float)
        tau = self.torque(np, x[..., 1], x[..., 2])
        return np.stack([tau, np.zeros_like(tau)], axis=-1)

    def terms(self, ops, t, phid, a, ad, m_phi, R):
        return self.torque(ops, phid, a), 0.0, 0.0

    def describe(self) -> dict:
        return {"name": self.name, "flow_speed_down": self.flow_speed}


class SinDisturbance(Load):
    """Eq. 59: ``d(t) = amplitude sin(omega t)`` added to ``phi_ddot`` [rad/s^2], as in Eq. 17.

    Returned as the generalized force ``m_phi(x) d(t)`` of the given ``model`` (the plant's own
    model for an analytic plant, the corrected model for MuJoCo), so the acceleration it adds is
    exactly ``d(t)`` on an analytic plant.
    """

    name = "sin"

    def __init__(self, *, amplitude: float = 1.0, omega: float = 1.0):
        self.amplitude = float(amplitude)
        self.omega = float(omega)

    def acceleration(self, t: float) -> float:
        return self.amplitude * math.sin(self.omega * t)

    def generalized_force(self, t, x, z_dot, model):
        m = model.mass(x)
        q = np.zeros_like(m)
        q[..., 0] = m[..., 0] * self.acceleration(t)
        return q

    def terms(self, ops, t, phid, a, ad, m_phi, R):
        return m_phi * self.acceleration(t), 0.0, 0.0

    def describe(self) -> dict:
        return {"name": self.name, "amplitude": self.amplitude, "omega": self.omega}


def _drag_none(params, **_):
    return NoLoad()


#: Drag laws: names, classes and options (``flow_speed`` is the run's ``--flow-speed``).
DRAGS = Registry.of("drag", [
    Entry("none", _drag_none, "no drag"),
    Entry("eq60", Eq60Drag, "Eq. 60 axial drag, sign-aware (the ADAMS study's)", (
        Option("flow_speed", "number", None, "downward fluid speed V [m/s] (default the parameter set's)",
               flag="--flow-speed"),
        Option("half", "bool", False, "textbook rho u^2 / 2 instead of the printed rho u^2"),
        Option("density", "number", None, "fluid density [kg/m^3] (default the parameter set's)"),
    )),
    Entry("eq14", Eq14Drag, "the drag torque printed in Eq. 14 (the paper model's)", (
        Option("flow_speed", "number", None, "downward fluid speed V [m/s] (default the parameter set's)",
               flag="--flow-speed"),
    )),
])
#: Disturbances: names, classes and options.
DISTURBANCES = Registry.of("disturbance", [
    Entry("none", lambda **_: NoLoad(), "no disturbance"),
    Entry("sin", SinDisturbance, "Eq. 59: d(t) = amplitude sin(omega t) on phi''", (
        Option("amplitude", "number", 1.0, "amplitude [rad/s^2]"),
        Option("omega", "number", 1.0, "angular frequency [rad/s]"),
    )),
])
DRAG_NAMES = DRAGS.names
DISTURBANCE_NAMES = DISTURBANCES.names


def make_drag(name: str, params: RobotParams, *, flow_speed: float | None = None, **options) -> Load:
    """Drag law by name (:data:`DRAGS`): ``none``, ``eq60`` (the ADAMS study's) or ``eq14`` (Eq. 14's printed torque).

    ``flow_speed`` [m/s, downward]: None takes the parameter set's; ignored by ``none``.
    """
    entry = DRAGS.get(name, "drag")
    check_instance(params, "make_drag(params=...)", RobotParams, "a RobotParams (e.g. load_params('table1'))")
    if flow_speed is not None and entry.option("flow_speed") is not None:
        options["flow_speed"] = flow_speed
    options = entry.check_options(options, f"make_drag({name!r})")
    return entry.factory(params, **options)


def make_disturbance(name: str, **options) -> Load:
    """Disturbance by name (:data:`DISTURBANCES`): ``none`` or ``sin`` (Eq. 59, ``d(t) = sin(t)`` by default)."""
    entry = DISTURBANCES.get(name, "disturbance")
    return entry.factory(**entry.check_options(options, f"make_disturbance({name!r})"))


def check_loads(loads, where: str) -> list[Load]:
    """A list or tuple of :class:`Load` objects; a load name or a single load is refused with a hint."""
    if isinstance(loads, (str, bytes, Load)) or not isinstance(loads, (list, tuple)):
        raise ConfigError(f"{where} must be a list of Load objects (e.g. [make_drag('eq60', params)]), "
                          f"got {found(loads)}")
    for k, ld in enumerate(loads):
        if not isinstance(ld, Load):
            raise ConfigError(f"{where} must be a list of Load objects, got {found(ld)} at index {k}")
    return list(loads)
