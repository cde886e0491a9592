"""Parameter sets of the robot, pipe and fluid: one source of truth for every model.

A :class:`RobotParams` is a frozen, validated dataclass of SI values. It is loaded from a TOML
file (``table1`` and ``table3`` ship with the package) and feeds the analytic models
(:mod:`pipesim.dynamics`) and the MJCF builder (:mod:`pipesim.multibody.mjcf`) alike.
Derived quantities, both the paper's lumped ones and the exact ones of the corrected model,
are computed here and nowhere else.

Examples
--------
>>> p = load_params("table1")
>>> round(p.pipe_radius, 3)
0.12
>>> p2 = with_overrides(p, {"normal_force": "20"})
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from pipesim.checks import as_float
from pipesim.errors import ParameterError
from pipesim.inputfiles import read_text

__all__ = ["RobotParams", "load_params", "with_overrides", "builtin_param_sets", "STRING_FIELDS", "TYRE_FIELDS"]

_INT_FIELDS = {"n_wheels"}
_STRICTLY_POSITIVE = {
    "n_wheels", "leg_length", "wheel_radius", "stator_wheel_radius", "ring_spacing",
    "rotor_gear_ratio", "steer_gear_ratio",
    "wheel_mass", "rotor_mass", "stator_mass", "leg_mass", "stator_leg_mass", "stator_wheel_mass",
    "rotor_polar_inertia", "wheel_spin_inertia", "wheel_diametral_inertia", "steer_inertia",
    "steer_input_inertia", "steer_input_mass", "stator_wheel_spin_inertia", "spring_stiffness",
}
#: The actuator and contact-patch options (:attr:`RobotParams.rotor_motor_inertia` ...): off at
#: their defaults, which leave every model as it was without them.
ACTUATOR_FIELDS = {
    "rotor_motor_inertia": 0.0, "rotor_gear_ratio": 1.0, "rotor_stall_torque": 0.0, "rotor_no_load_speed": 0.0,
    "steer_motor_inertia": 0.0, "steer_gear_ratio": 1.0, "steer_stall_torque": 0.0, "steer_no_load_speed": 0.0,
    "contact_patch_radius": 0.0,
}
#: The tyre options (:mod:`pipesim.tyres`): at their defaults the wheels are MuJoCo's rigid
#: friction, as a parameter set without them always was.
TYRE_FIELDS = {
    "tyre_law": "rigid", "wheel_material": "", "wall_material": "steel",
    "lateral_creep": 0.0, "longitudinal_creep": 0.0, "spin_creep": 0.0, "relaxation_length": 0.0,
    "spin_creep_scale": 1.0,
}
#: Fields whose values are text, not numbers.
STRING_FIELDS = {"name", "description", "tyre_law", "wheel_material", "wall_material"}
#: Fields a parameter file may leave out (the dataclass default holds).
_OPTIONAL_FIELDS = {"leg_travel"} | set(ACTUATOR_FIELDS) | set(TYRE_FIELDS)
_NON_NEGATIVE = {
    "normal_force", "leg_travel", "axle_friction", "wall_friction", "rotor_damping", "steer_damping",
    "gravity", "fluid_density", "drag_coefficient", "drag_area",
    "rotor_motor_inertia", "rotor_stall_torque", "rotor_no_load_speed",
    "steer_motor_inertia", "steer_stall_torque", "steer_no_load_speed", "contact_patch_radius",
    "lateral_creep", "longitudinal_creep", "spin_creep", "relaxation_length", "spin_creep_scale",
}


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters of robot, pipe and fluid (SI units throughout).

    Naming follows the paper where it has a symbol: ``leg_length`` is ``b``, ``wheel_radius`` is
    ``r``, ``n_wheels`` is ``Gamma``, ``normal_force`` is ``F_N``, ``axle_friction`` is the ``mu``
    of Eq. 13, ``rotor_damping`` is ``K_f``, ``steer_inertia`` is ``I_wheel``.
    ``flow_speed`` is the speed of the fluid *downward* (towards -z, against climbing).
    ``leg_travel`` bounds the compression of the legs in a narrower pipe
    (:meth:`pipesim.pipe.Pipe.seated_params`).

    Actuators and contact patch (optional; the defaults switch them off). Each drive is a DC
    motor behind a gear of ratio ``n`` (motor turns per joint turn): ``*_motor_inertia`` ``J_m``
    is the motor rotor's inertia about its own shaft, seen at the joint as ``n^2 J_m``
    (:attr:`rotor_armature`, :attr:`steer_armature`; MuJoCo joint ``armature``); ``*_stall_torque``
    and ``*_no_load_speed`` are the motor's at its shaft (0: unlimited), seen at the joint as
    ``n T_stall`` and ``w_0 / n`` (:attr:`torque_limits`, :attr:`speed_limits`; the torque-speed
    line is :mod:`pipesim.dynamics.actuators`). Gear losses are not modelled (efficiency 1).
    ``contact_patch_radius`` ``a`` gives each wheel a spin (scrub) friction torque about its
    contact normal of at most ``(2/3) mu a F_N`` (a uniformly loaded circular patch,
    :attr:`scrub_friction`; MuJoCo ``condim`` 4). The rotor drive turns ``phi``, the steering
    drive the differential's input ``alpha``.
    """

    name: str
    description: str
    n_wheels: int
    leg_length: float
    wheel_radius: float
    stator_wheel_radius: float
    ring_spacing: float
    wheel_mass: float
    rotor_mass: float
    stator_mass: float
    leg_mass: float
    stator_leg_mass: float
    stator_wheel_mass: float
    rotor_polar_inertia: float
    wheel_spin_inertia: float
    wheel_diametral_inertia: float
    steer_inertia: float
    steer_input_inertia: float
    steer_input_mass: float
    stator_wheel_spin_inertia: float
    normal_force: float
    spring_stiffness: float
    axle_friction: float
    wall_friction: float
    rotor_damping: float
    steer_damping: float
    gravity: float
    fluid_density: float
    drag_coefficient: float
    drag_area: float
    flow_speed: float
    #: How far a leg can be pushed in from its nominal length [m] (optional in files: 10 mm).
    leg_travel: float = 0.01
    #: Rotor drive: motor rotor inertia [kg m^2], gear ratio [-], stall torque [N m] and
    #: no-load speed [rad/s] at the motor shaft (0: unlimited).
    rotor_motor_inertia: float = 0.0
    rotor_gear_ratio: float = 1.0
    rotor_stall_torque: float = 0.0
    rotor_no_load_speed: float = 0.0
    #: Steering drive: the same four at the steering motor.
    steer_motor_inertia: float = 0.0
    steer_gear_ratio: float = 1.0
    steer_stall_torque: float = 0.0
    steer_no_load_speed: float = 0.0
    #: Radius of each wheel's contact patch [m] (0: point contact, no scrub torque).
    contact_patch_radius: float = 0.0
    #: Wheel-wall contact law, ``"rigid"`` (MuJoCo's friction) or ``"creep"`` (a tyre), and the
    #: tyre's materials and coefficients (0: derived from the materials); see :mod:`pipesim.tyres`.
    tyre_law: str = "rigid"
    wheel_material: str = ""
    wall_material: str = "steel"
    #: Creep coefficients [N per unit creepage] along the axle and the rolling direction.
    lateral_creep: float = 0.0
    longitudinal_creep: float = 0.0
    #: Spin moment per unit spin creepage [N m^2]; relaxation length of the tread [m].
    spin_creep: float = 0.0
    relaxation_length: float = 0.0
    #: Factor on the spin moment (derived or given); 0 removes it.
    spin_creep_scale: float = 1.0
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for f in ("source", *sorted(STRING_FIELDS)):
            value = getattr(self, f)
            if not isinstance(value, str):
                raise ParameterError(
                    f"parameter {f} must be a string, got {value!r} ({type(value).__name__}){self._where()}"
                )
        for f in dataclasses.fields(self):
            if f.name == "source" or f.name in STRING_FIELDS:
                continue
            value = getattr(self, f.name)
            if f.name in _INT_FIELDS:
                if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                    raise ParameterError(
                        f"parameter {f.name} must be an integer, got {value!r} ({type(value).__name__})"
                        f"{self._where()}"
                    )
                value = int(value)
            elif isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ParameterError(
                    f"parameter {f.name} must be a number, got {value!r} ({type(value).__name__}){self._where()}"
                )
            else:
                value = as_float(value)       # numpy scalars become Python floats (float32: the decimal written)
            object.__setattr__(self, f.name, value)
            if not math.isfinite(value):
                raise ParameterError(
                    f"parameter {f.name} must be finite, got {value!r}{self._where()}"
                )
            if f.name in _STRICTLY_POSITIVE and not value > 0:
                raise ParameterError(
                    f"parameter {f.name} must be > 0, got {value!r}{self._where()}"
                )
            if f.name in _NON_NEGATIVE and value < 0:
                raise ParameterError(
                    f"parameter {f.name} must be >= 0, got {value!r}{self._where()}"
                )
        for drive in ("rotor", "steer"):
            if getattr(self, f"{drive}_no_load_speed") > 0 and not getattr(self, f"{drive}_stall_torque") > 0:
                raise ParameterError(
                    f"parameter {drive}_no_load_speed needs {drive}_stall_torque > 0 (the torque-speed line "
                    f"runs from the stall torque to the no-load speed), got {drive}_stall_torque = "
                    f"{getattr(self, f'{drive}_stall_torque')}{self._where()}"
                )
        if self.contact_patch_radius >= self.wheel_radius:
            raise ParameterError(
                f"contact_patch_radius {self.contact_patch_radius} must be smaller than wheel_radius "
                f"r = {self.wheel_radius}{self._where()}"
            )
        self._check_tyre()
        if self.n_wheels < 2:
            raise ParameterError(f"parameter n_wheels must be >= 2, got {self.n_wheels}{self._where()}")
        if self.wheel_radius >= self.pipe_radius:
            raise ParameterError(
                f"wheel_radius r = {self.wheel_radius} must be smaller than the pipe radius "
                f"R = b + r = {self.pipe_radius}{self._where()}"
            )
        if self.leg_travel >= self.leg_length:
            raise ParameterError(
                f"leg_travel {self.leg_travel} must be smaller than leg_length b = {self.leg_length}{self._where()}"
            )
        if self.steer_inertia <= self.wheel_diametral_inertia:
            raise ParameterError(
                "steer_inertia (wheel plus fork about the leg axis) must exceed "
                f"wheel_diametral_inertia (wheel alone), got {self.steer_inertia} <= "
                f"{self.wheel_diametral_inertia}{self._where()}"
            )
        # A rigid body's principal moments obey the triangle inequality; the wheel has
        # (spin, diametral, diametral).
        if self.wheel_spin_inertia > 2 * self.wheel_diametral_inertia:
            raise ParameterError(
                "wheel inertia violates the triangle inequality: wheel_spin_inertia "
                f"{self.wheel_spin_inertia} > 2 * wheel_diametral_inertia{self._where()}"
            )

    def _check_tyre(self) -> None:
        from pipesim.tyres import TYRE_LAWS, material

        if self.tyre_law not in TYRE_LAWS:
            raise ParameterError(f"parameter tyre_law must be one of {', '.join(TYRE_LAWS)}, got "
                                 f"{self.tyre_law!r}{self._where()}")
        try:
            if self.wheel_material:
                material(self.wheel_material)
            material(self.wall_material, key="wall_material")
        except ParameterError as exc:
            raise ParameterError(f"{exc}{self._where()}") from None
        if self.tyre_law == "rigid":
            set_keys = [k for k in ("wheel_material", "lateral_creep", "longitudinal_creep", "spin_creep",
                                    "relaxation_length") if getattr(self, k)]
            if self.spin_creep_scale != 1.0:
                set_keys.append("spin_creep_scale")
            if set_keys:
                raise ParameterError(f"parameter(s) {', '.join(set_keys)} apply to tyre_law 'creep' only, "
                                     f"got tyre_law 'rigid'{self._where()}")
        elif self.contact_patch_radius > 0:
            raise ParameterError(f"contact_patch_radius applies to tyre_law 'rigid' (MuJoCo's torsional friction); "
                                 f"a tyre's spin moment is its own, got contact_patch_radius "
                                 f"{self.contact_patch_radius} with tyre_law 'creep'{self._where()}")
        elif not self.wheel_material:
            missing = [k for k in ("lateral_creep", "longitudinal_creep", "relaxation_length") if not getattr(self, k) > 0]
            if missing:
                raise ParameterError(f"tyre_law 'creep' needs a wheel_material or {', '.join(missing)} > 0"
                                     f"{self._where()}")

    def _where(self) -> str:
        source = self.source if isinstance(self.source, str) else ""
        if source:
            return f" (in {source})"
        return f" (in parameter set {self.name!r})" if isinstance(self.name, str) and self.name else ""

    # ---- derived quantities: geometry -----------------------------------------------------
    @property
    def pipe_radius(self) -> float:
        """``R = b + r`` [m]."""
        return self.leg_length + self.wheel_radius

    @property
    def radius_ratio(self) -> float:
        """``R / r``: wheel spin rate per unit ``phidot / cos(alpha)`` (Eq. 2)."""
        return self.pipe_radius / self.wheel_radius

    # ---- derived quantities of the paper (Eq. 9 and the text after Eq. 15) ----------------
    @property
    def paper_lambda(self) -> float:
        """``lambda``: "the summation of all masses" as the paper counts them, M_m + M_h + Gamma m [kg]."""
        return self.stator_mass + self.rotor_mass + self.n_wheels * self.wheel_mass

    @property
    def paper_alpha_M(self) -> float:
        """Eq. 9: ``alpha_M = M_m + M_h + Gamma m + Gamma I_WX / r^2`` [kg]."""
        return self.paper_lambda + self.n_wheels * self.wheel_spin_inertia / self.wheel_radius**2

    @property
    def paper_alpha_m(self) -> float:
        """Eq. 9: ``alpha_m = m + I_WZ / r^2`` [kg]."""
        return self.wheel_mass + self.wheel_diametral_inertia / self.wheel_radius**2

    # ---- derived quantities of the corrected model ----------------------------------------
    @property
    def leg_transverse_inertia(self) -> float:
        """Fork/slider inertia about any axis normal to the leg, taken equal to its axial one [kg m^2]."""
        return self.leg_axial_inertia

    @property
    def leg_axial_inertia(self) -> float:
        """Fork inertia about the leg axis: ``I_wheel`` less the wheel's own diametral part [kg m^2]."""
        return self.steer_inertia - self.wheel_diametral_inertia

    @property
    def translating_mass(self) -> float:
        """Every mass of the robot: it all moves along the pipe axis together [kg]."""
        g = self.n_wheels
        return (
            self.rotor_mass + self.stator_mass + self.steer_input_mass
            + g * (self.wheel_mass + self.leg_mass)
            + g * (self.stator_wheel_mass + self.stator_leg_mass)
        )

    @property
    def effective_translating_mass(self) -> float:
        """Translating mass plus the stator wheels' spin inertia seen along z, ``Gamma I_sw / r_s^2`` [kg]."""
        return self.translating_mass + (
            self.n_wheels * self.stator_wheel_spin_inertia / self.stator_wheel_radius**2
        )

    @property
    def rotor_base_inertia(self) -> float:
        """Rotor inertia about the pipe axis at ``alpha`` = 0 without the wheels' spin and tilt terms.

        ``I_B + I_input + Gamma [(m + m_leg) b^2 + J_leg_transverse]``: the wheel and leg centres
        are at radius b; the differential's input gear sits on the axis with an isotropic inertia,
        so it turns with the rotor.
        """
        g = self.n_wheels
        return self.rotor_polar_inertia + self.steer_input_inertia + g * (
            (self.wheel_mass + self.leg_mass) * self.leg_length**2 + self.leg_transverse_inertia
        )

    @property
    def steer_total_inertia(self) -> float:
        """Inertia of the steering degree of freedom: ``Gamma I_wheel + I_input`` [kg m^2]."""
        return self.n_wheels * self.steer_inertia + self.steer_input_inertia

    @property
    def axle_friction_torque_max(self) -> float:
        """``Gamma b mu F_N``: Eq. 13's friction torque at ``sin(alpha) = 1`` [N m]."""
        return self.n_wheels * self.leg_length * self.axle_friction * self.normal_force

    # ---- actuators and contact patch (see the class docstring) -----------------------------
    @property
    def rotor_armature(self) -> float:
        """Rotor motor's inertia reflected to ``phi``, ``n^2 J_m`` [kg m^2]."""
        return self.rotor_gear_ratio**2 * self.rotor_motor_inertia

    @property
    def steer_armature(self) -> float:
        """Steering motor's inertia reflected to ``alpha``, ``n^2 J_m`` [kg m^2]."""
        return self.steer_gear_ratio**2 * self.steer_motor_inertia

    @property
    def torque_limits(self) -> tuple[float, float]:
        """``(T_m_max, T_s_max)`` at the joints, ``n T_stall`` [N m] (``inf``: unlimited)."""
        return tuple(self._drive(d)[0] for d in ("rotor", "steer"))

    @property
    def speed_limits(self) -> tuple[float, float]:
        """No-load speeds at the joints ``(phi_dot_0, alpha_dot_0)``, ``w_0 / n`` [rad/s] (``inf``: none)."""
        return tuple(self._drive(d)[1] for d in ("rotor", "steer"))

    def _drive(self, drive: str) -> tuple[float, float]:
        n = getattr(self, f"{drive}_gear_ratio")
        ts, w0 = getattr(self, f"{drive}_stall_torque"), getattr(self, f"{drive}_no_load_speed")
        return (n * ts if ts > 0 else math.inf), (w0 / n if w0 > 0 else math.inf)

    @property
    def has_motor_limits(self) -> bool:
        """Whether either drive has a torque limit (and so perhaps a torque-speed line)."""
        return self.rotor_stall_torque > 0 or self.steer_stall_torque > 0

    @property
    def scrub_friction(self) -> float:
        """Torsional friction coefficient ``(2/3) mu a`` [m]: the largest spin torque per newton of
        normal force of a uniformly loaded circular patch of radius ``a`` (MuJoCo ``friction[1]``)."""
        return 2.0 / 3.0 * self.wall_friction * self.contact_patch_radius

    @property
    def scrub_torque_max(self) -> float:
        """One wheel's largest scrub torque at the spring force, ``(2/3) mu a F_N`` [N m]."""
        return self.scrub_friction * self.normal_force

    def as_dict(self) -> dict[str, Any]:
        """All fields as a plain dict (for manifests and run keys). The actuator options are left
        out where they hold their defaults, so a parameter set without them keeps its run keys."""
        d = dataclasses.asdict(self)
        for key, default in (ACTUATOR_FIELDS | TYRE_FIELDS).items():
            if d[key] == default:
                del d[key]
        return d


_BUILTIN_DIR = "data/params"


def builtin_param_sets() -> list[str]:
    """Names of the parameter sets shipped with the package."""
    base = resources.files("pipesim") / _BUILTIN_DIR
    return sorted(p.name[:-5] for p in base.iterdir() if p.name.endswith(".toml"))


def _field_names() -> set[str]:
    return {f.name for f in dataclasses.fields(RobotParams)}


def params_from_mapping(data: Mapping[str, Any], *, source: str = "") -> RobotParams:
    """Build a :class:`RobotParams` from a flat mapping, refusing unknown or missing keys."""
    names = _field_names() - {"source"}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {', '.join(unknown)} in {source or 'parameter mapping'}; "
            f"known: {', '.join(sorted(names))}"
        )
    missing = sorted(names - set(data) - {"description"} - _OPTIONAL_FIELDS)
    if missing:
        raise ParameterError(f"missing parameter(s) {', '.join(missing)} in {source or 'parameter mapping'}")
    values = dict(data)
    values.setdefault("description", "")
    for key in names & set(values):
        v = values[key]
        if key not in _INT_FIELDS and key not in STRING_FIELDS and isinstance(v, int) and not isinstance(v, bool):
            values[key] = float(v)
    return RobotParams(**values, source=source)


def load_params(name_or_path: str | Path, *, _chain: tuple[str, ...] = ()) -> RobotParams:
    """Load a parameter set by built-in name (``"table1"``, ``"table3"``) or from a TOML file.

    A file may start from another set, ``base = "table3"`` (a built-in name, or a file's path
    relative to this file's folder), and give only what differs: its ``name``, ``description`` and
    every key it writes replace the base's (``table3_tyre`` is Table 3 on urethane tyres)."""
    text_source: str
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ParameterError(
            f"load_params(name_or_path=...) must be one of {', '.join(builtin_param_sets())} or the path of a "
            f"TOML file, got {name_or_path!r} ({type(name_or_path).__name__})"
        )
    s = str(name_or_path)
    if s in builtin_param_sets():
        res = resources.files("pipesim") / _BUILTIN_DIR / f"{s}.toml"
        text = res.read_text(encoding="utf-8")
        text_source = f"built-in {s}"
    else:
        path = Path(s)
        if not os.path.lexists(path):
            raise ParameterError(
                f"params must be one of {', '.join(builtin_param_sets())} or a TOML file, "
                f"got {s!r} (no such file)"
            )
        text = read_text(path, what="params file", expected="a UTF-8 TOML parameter set", error=ParameterError)
        text_source = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"cannot parse parameter file {text_source}: {exc}") from None
    if "base" not in data:
        return params_from_mapping(data, source=text_source)
    base = data.pop("base")
    if not isinstance(base, str) or not base:
        raise ParameterError(f"base in {text_source} must name a parameter set (a built-in name or a TOML file), "
                             f"got {base!r}")
    if base not in builtin_param_sets() and not Path(base).is_absolute() and not text_source.startswith("built-in"):
        base = str(Path(text_source).parent / base)
    if base in _chain or text_source in _chain or len(_chain) > 8:
        raise ParameterError(f"base in {text_source}: the chain of bases {' -> '.join((*_chain, text_source, base))} "
                             "does not end in a set without one")
    start = load_params(base, _chain=(*_chain, text_source))
    names = _field_names() - {"source"}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)} in {text_source}; known: base, "
                             f"{', '.join(sorted(names))}")
    if "name" not in data:
        raise ParameterError(f"missing parameter name in {text_source} (a set with a base names itself)")
    values = {k: (float(v) if isinstance(v, int) and not isinstance(v, bool) and k not in _INT_FIELDS
                  and k not in STRING_FIELDS else v) for k, v in data.items()}
    values.setdefault("description", f"{start.description} ({text_source} on top)")
    try:
        return dataclasses.replace(start, **values, source=text_source)
    except ParameterError:
        raise
    except TypeError as exc:      # a value of the wrong kind reaches __post_init__'s checks first
        raise ParameterError(f"{text_source}: {exc}") from None


def _parse_value(key: str, text: str) -> Any:
    if key in STRING_FIELDS:
        return text
    try:
        if key in _INT_FIELDS:
            return int(text)
        return float(text)
    except ValueError:
        kind = "an integer" if key in _INT_FIELDS else "a number"
        raise ParameterError(f"--set {key}=... expects {kind}, got {text!r}") from None


def with_overrides(params: RobotParams, overrides: Mapping[str, Any]) -> RobotParams:
    """Return a copy with some fields replaced; string values are parsed (for ``--set KEY=VALUE``)."""
    if not isinstance(params, RobotParams):
        raise ParameterError(f"with_overrides(params=...) must be a RobotParams (see load_params), "
                             f"got {params!r} ({type(params).__name__})")
    if not isinstance(overrides, Mapping):
        raise ParameterError(f"with_overrides(overrides=...) must be a mapping of parameter names to values, "
                             f"got {overrides!r} ({type(overrides).__name__})")
    names = _field_names() - {"source"}
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        if key not in names:
            raise ParameterError(
                f"unknown parameter {key!r} in override; known: {', '.join(sorted(names))}"
            )
        changes[key] = _parse_value(key, value) if isinstance(value, str) else value   # numbers: __post_init__
    return dataclasses.replace(params, **changes)
