"""Stability of steady screw motion from Python: one operating point or a sweep of rotor speeds.

:func:`stability` returns the exponents of either plant at an operating point with the
largest growth rate and a verdict; :func:`sweep_speed` does it over speeds. ``plant="mujoco"``
is the Floquet linearisation of the MuJoCo plant (:mod:`pipesim.stability.mujoco_linear`),
``plant="model"`` the independent rolling model (:mod:`pipesim.stability.rolling`; it has no
gravity, springs or masses: its exponents do not depend on them), optionally with a viscous
lateral creep at the wheels (``creep``: a coefficient [N s/m] for every wheel, or ``"mujoco"``:
MuJoCo's own, ``B / R`` of its friction rows at the operating point), which brings in the leg
springs and reproduces MuJoCo's exponents to 0.2-2.6 %. ``plant="kane"`` is the dynamic 3-D
model (:mod:`pipesim.stability.kane3d`: every body's mass and inertia, gravity, leg springs and
dampers; rolling without slip, or with ``creep`` the same lateral creep), linearised about the
steady motion with the speed held by the MuJoCo hold's servo; its ``extra`` holds the steady
state and the mode shapes.

Verdict: ``unstable`` if the largest growth rate ``s`` would multiply a perturbation by more
than 2 over ``horizon`` seconds (``s > ln 2 / horizon``), else ``stable`` (a positive rate below
that bound is reported as too slow to matter over the horizon).

>>> from pipesim.params import load_params
>>> r = stability(load_params("table3"), 10.0, 0.3, plant="model")
>>> r.verdict, round(r.largest_growth, 2)
('unstable', 4.84)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pipesim.errors import ConfigError
from pipesim.params import RobotParams
from pipesim.stability.held import OperatingPoint

__all__ = ["StabilityResult", "stability", "sweep_speed", "check_pipe", "PLANTS", "tyre_creep_coefficients"]

PLANTS = ("mujoco", "model", "kane")


@dataclass
class StabilityResult:
    """Exponents ``rates`` (complex, [1/s], fastest growth first) with a label each (``kinds``:
    the coordinates that carry the mode), the largest growth rate [1/s], the verdict and its
    reason. ``omega`` is the speed used [rad/s] (MuJoCo: rounded to a whole number of steps per
    third of a turn)."""

    plant: str
    omega: float
    alpha: float
    rates: np.ndarray
    kinds: list
    largest_growth: float
    horizon: float
    verdict: str
    reason: str
    extra: dict = field(default_factory=dict)


def _verdict(s: float, horizon: float) -> tuple[str, str]:
    bound = math.log(2.0) / horizon
    if s > bound:
        return "unstable", f"growth {s:.3g} 1/s doubles a perturbation in {math.log(2.0) / s:.3g} s"
    if s > 0:
        return "stable", (f"growth {s:.3g} 1/s is below ln2/{horizon:g} s = {bound:.3g} 1/s: "
                          f"too slow to matter over the {horizon:g} s horizon")
    return "stable", f"no exponent grows (largest real part {s:.3g} 1/s)"


def _creep_coefficients(params: RobotParams, point: OperatingPoint, creep):
    """``None``, one coefficient [N s/m] or MuJoCo's six (``"mujoco"``: read at the operating point)."""
    if creep is None:
        return None
    if isinstance(creep, str):
        if creep == "tyre":
            return tyre_creep_coefficients(params, point.omega, point.alpha)
        if creep != "mujoco":
            raise ConfigError(f"creep must be a number of N s/m, 'mujoco' or 'tyre', got {creep!r}")
        from pipesim.stability.held import HeldScrew

        held = HeldScrew(params, point)
        held.start(0.1, max_offset=math.inf)     # the coefficients need the contacts, not the orbit
        return held.creep_coefficients()
    c = float(creep)
    if not (math.isfinite(c) and c > 0):
        raise ConfigError(f"creep must be a finite number > 0 N s/m, got {creep!r}")
    return c


def tyre_creep_coefficients(params: RobotParams, omega: float, alpha: float) -> np.ndarray:
    """The parameter set's tyre (:mod:`pipesim.tyres`) as the six viscous lateral creep coefficients
    [N s/m] of steady screw motion at ``omega`` [rad/s], ``alpha`` [rad]: ``C_i / V_i`` with the
    rolling speeds ``V = R omega / cos(alpha)`` (rotor wheels, Eq. 2) and ``R |tan(alpha)| omega``
    (stator wheels, rolling at ``z_dot``); the tread's relaxation, the longitudinal creep and the
    spin moment are not in the models that take it."""
    from pipesim.tyres import tyre_of

    if params.tyre_law != "creep":
        raise ConfigError(f"creep 'tyre' needs a parameter set with tyre_law 'creep', got {params.name!r} "
                          f"with tyre_law {params.tyre_law!r}")
    R = params.pipe_radius
    v_rotor, v_stator = R * omega / math.cos(alpha), R * abs(math.tan(alpha)) * omega
    if not (v_rotor > 0 and v_stator > 0):
        raise ConfigError(f"creep 'tyre' needs rolling wheels: omega > 0 and alpha != 0, got omega {omega}, alpha {alpha}")
    c_r = tyre_of(params, wheel_radius=params.wheel_radius).lateral / v_rotor
    c_s = tyre_of(params, wheel_radius=params.stator_wheel_radius).lateral / v_stator
    return np.array([c_r] * 3 + [c_s] * 3)


def _options_of(plant: str) -> tuple[str, ...]:
    """The keyword options ``stability(plant=...)`` passes on: floquet's and the held plant's
    (mujoco), Kane3D.screw's (kane), none (model)."""
    import inspect

    if plant == "mujoco":
        from pipesim.stability.held import HeldScrew
        from pipesim.stability.mujoco_linear import floquet

        sig = [n for n, q in inspect.signature(floquet).parameters.items() if q.kind is q.KEYWORD_ONLY]
        return tuple(sig) + tuple(n for n in HeldScrew.__dataclass_fields__ if n not in ("params", "point"))
    if plant == "kane":
        from pipesim.stability.kane3d import Kane3D

        return tuple(n for n, q in inspect.signature(Kane3D.screw).parameters.items() if q.kind is q.KEYWORD_ONLY)
    return ()


def check_pipe(pipe, params: RobotParams, plants, where: str):
    """``pipe`` parsed, refused (one line naming ``where``) where the analysis of one of ``plants``
    would not use it as given: a feature beyond a straight pipe of one radius (steady screw motion
    has none), or, for ``model`` and ``kane`` (which hold the robot in a pipe of its own radius
    ``R = b + r``), a radius other than ``R``."""
    from pipesim.pipe import Pipe

    p = Pipe.parse(pipe, where=where)
    p.refuse_features(f"{where}: the stability analyses", "steady screw motion in a straight pipe of one radius")
    held = [pl for pl in plants if pl != "mujoco"]
    if held and p.radius is not None and p.radius != params.pipe_radius:
        raise ConfigError(f"{where}: plant {held[0]!r} holds the robot in a pipe of its own radius R = b + r = "
                          f"{params.pipe_radius:g} m (only plant 'mujoco' seats it in another), got radius "
                          f"{p.radius:g} m{' in ' + p.source if p.source else ''}")
    return p


def _check_arguments(params, omega, alpha, plant, pipe, gravity, horizon, creep, options, func="stability"):
    """The arguments of :func:`stability` checked by name (one line each); returns them normalised."""
    from pipesim.checks import check_bool, check_choice, check_instance, check_number

    check_instance(params, f"{func}(params=...)", RobotParams, "a RobotParams (e.g. load_params('table3'))")
    if params.n_wheels != 3:
        raise ConfigError(f"{func}(params=...): every plant of the analysis has three wheels per ring (the MJCF's), "
                          f"got n_wheels {params.n_wheels}{params._where()}")
    omega = check_number(omega, f"{func}(omega=...)", positive=True)
    alpha = check_number(alpha, f"{func}(alpha=...)")
    if not abs(alpha) < 0.5 * math.pi - 1e-3:
        raise ConfigError(f"{func}(alpha=...) must be a steering angle in (-pi/2, pi/2) rad, got {alpha!r}")
    check_choice(plant, f"{func}(plant=...)", PLANTS)
    check_pipe(pipe, params, (plant,), f"{func}(pipe=...)")
    gravity = check_bool(gravity, f"{func}(gravity=...)")
    if gravity and plant == "model":
        raise ConfigError(f"{func}(gravity=True) does not apply to plant 'model': the rolling model has no gravity "
                          f"(its exponents do not depend on it); plant 'kane' or 'mujoco' has")
    horizon = check_number(horizon, f"{func}(horizon=...)", positive=True)
    if creep is not None:
        if plant == "mujoco":
            raise ConfigError(f"{func}(creep=...) applies to plant model or kane (MuJoCo has its own contact "
                              f"creep), got creep={creep!r} with plant 'mujoco'")
        if not (creep in ("mujoco", "tyre") if isinstance(creep, str) else
                isinstance(creep, (int, float, np.integer, np.floating)) and not isinstance(creep, (bool, np.bool_))):
            raise ConfigError(f"{func}(creep=...) must be a number of N s/m > 0, 'mujoco' or 'tyre', got {creep!r} "
                              f"({type(creep).__name__})")
        if not isinstance(creep, str):
            check_number(creep, f"{func}(creep=...)", positive=True)
    known = _options_of(plant)
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ConfigError(f"{func}: option(s) {', '.join(unknown)} do not apply to plant {plant!r}; its options: "
                          f"{', '.join(known) or 'none'}")
    return omega, alpha, pipe, gravity, horizon


def stability(params: RobotParams, omega: float, alpha: float, *, plant: str = "mujoco",
              pipe: str | float = "horizontal", gravity: bool = False, horizon: float = 5.0,
              creep: float | str | None = None, **options) -> StabilityResult:
    """Exponents of steady screw motion at rotor speed ``omega`` [rad/s] and ``alpha`` [rad].

    ``options``: keyword arguments of :func:`~pipesim.stability.mujoco_linear.floquet`
    (``plant="mujoco"``) or :meth:`~pipesim.stability.kane3d.Kane3D.screw` (``plant="kane"``)."""
    omega, alpha, pipe, gravity, horizon = _check_arguments(params, omega, alpha, plant, pipe, gravity, horizon,
                                                            creep, options)
    point = OperatingPoint(omega, alpha, pipe, gravity)
    if creep is None and plant != "mujoco" and params.tyre_law == "creep":
        creep = "tyre"          # the parameter set's tyre, as the MuJoCo plant has it
    if plant == "mujoco":
        from pipesim.stability.mujoco_linear import floquet

        fl = floquet(params, point, **options)
        idx = fl.physical()
        rates, kinds = fl.rates[idx], [fl.kinds[i] for i in idx]
        s = float(rates.real.max())
        extra = {"period": fl.period, "steps": fl.steps, "seconds": fl.seconds, "residual": fl.residual,
                 "offset": fl.offset, "roll_drift": fl.roll_drift}
        om = fl.omega
    elif plant == "kane":
        from pipesim.stability.kane3d import Kane3D

        c = _creep_coefficients(params, point, creep)
        k3 = Kane3D(params, contact="rolling" if c is None else "creep", creep=c, pipe=pipe, gravity=gravity)
        lin = k3.screw(omega, alpha, **options)
        idx = [i for i, kd in enumerate(lin.kinds) if kd != "neutral"]
        rates, kinds = lin.rates[idx], [lin.kinds[i] for i in idx]
        s = float(rates.real.max())
        om = omega
        extra = {"creep": None if c is None else np.broadcast_to(c, (6,)).tolist(), "steady": lin.steady,
                 "linearisation": lin, "modes": [lin.mode_table(i) for i in idx]}
    else:
        from pipesim.stability.rolling import RollingGeometry, creep_exponents, floquet_exponents

        geo = RollingGeometry.from_params(params)
        om = omega
        if creep is None:
            kin = floquet_exponents(geo, alpha)
            keep = np.abs(kin.kappa) > 1e-9            # the stator's roll: neutral
            if not keep.any():                         # alpha = 0: every direction is neutral
                keep[:] = True
            rates = kin.kappa[keep] * omega
            extra = {"kappa": kin.kappa, "creep": None}
        else:
            c = _creep_coefficients(params, point, creep)
            rates = creep_exponents(geo, alpha, omega, params.spring_stiffness, params.normal_force, c)
            extra = {"creep": np.broadcast_to(c, (6,)).tolist()}
        kinds = ["offset/tilt" if abs(r) > 1e-9 else "neutral" for r in rates]
        s = float(rates.real.max())
    verdict, reason = _verdict(s, horizon)
    return StabilityResult(plant=plant, omega=om, alpha=alpha, rates=rates, kinds=kinds, largest_growth=s,
                           horizon=horizon, verdict=verdict, reason=reason, extra=extra)


def sweep_speed(params: RobotParams, speeds, alpha: float, *, plants=("mujoco", "model"), creep=None,
                **kwargs) -> list[dict]:
    """Rows ``{"speed", "<plant>_growth", "<plant>_frequency", "<plant>_verdict"}`` for each speed.

    A MuJoCo point that fails (e.g. a divergence) keeps the other rows and records the error in
    ``"<plant>_error"``.
    """
    from pipesim.checks import check_number

    if isinstance(speeds, (str, bytes)) or not hasattr(speeds, "__len__") or len(speeds) == 0:
        raise ConfigError(f"sweep_speed(speeds=...) must be a non-empty list of rotor speeds [rad/s], got {speeds!r}")
    speeds = [check_number(w, f"sweep_speed(speeds=...)[{k}]", positive=True) for k, w in enumerate(speeds)]
    if isinstance(plants, str) or not hasattr(plants, "__len__") or len(plants) == 0 \
            or any(p not in PLANTS for p in plants):
        raise ConfigError(f"sweep_speed(plants=...) must be a non-empty list of {', '.join(PLANTS)}, got {plants!r}")
    known = {"pipe", "gravity", "horizon"}
    for plant in plants:      # the arguments once, up front: a bad one is refused, not recorded in every row
        _check_arguments(params, speeds[0], alpha, plant, kwargs.get("pipe", "horizontal"),
                         kwargs.get("gravity", False), kwargs.get("horizon", 5.0),
                         creep if plant != "mujoco" else None, {k: v for k, v in kwargs.items() if k not in known},
                         func="sweep_speed")
    rows = []
    for w in speeds:
        row = {"speed": float(w)}
        for plant in plants:
            try:
                r = stability(params, float(w), alpha, plant=plant, creep=creep if plant != "mujoco" else None,
                              **kwargs)
            except (ConfigError, ValueError, np.linalg.LinAlgError) as exc:
                row[f"{plant}_error"] = str(exc)
                continue
            top = int(np.argmax(r.rates.real))
            row[f"{plant}_growth"] = r.largest_growth
            row[f"{plant}_frequency"] = float(abs(r.rates[top].imag))
            row[f"{plant}_verdict"] = r.verdict
            if plant == "mujoco":
                row["mujoco_speed"] = r.omega
        rows.append(row)
    return rows
