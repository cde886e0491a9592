"""The pipe the robot runs in: one :class:`Pipe` description for every plant, model and file.

A pipe is straight along its axis (world z in the MuJoCo scenes) with an inclination above the
horizontal and an inner radius. ``radius = None`` means the robot's own ``R = b + r`` (the legs
at their nominal length). In a pipe of another radius ``rho`` every leg is compressed by
``R - rho`` (extended if negative): the robot then sits in the pipe as a robot of leg length
``b - (R - rho)`` whose springs press each wheel with ``F_N + k (R - rho)``
(:meth:`Pipe.seated_params`), which is what the analytic models and the MuJoCo plant's imposed
laws use.

Besides these, a pipe holds what the straight, uniform pipe cannot: a radius profile, wall
deposits, weld beads and friction zones. They are parsed and validated here; a plant or model
that cannot represent a non-empty one refuses it (:meth:`Pipe.refuse_features`).

Accepted spellings (:meth:`Pipe.parse`): ``"vertical"``, ``"horizontal"``, an inclination in rad
(number or numeric string), a mapping with the keys of a TOML ``[pipe]`` table, a path to a TOML
file holding a ``[pipe]`` table, or a :class:`Pipe`. The ``[pipe]`` table::

    [pipe]
    inclination = "vertical"                 # or "horizontal" or rad in [-pi/2, pi/2]
    radius = 0.109                           # inner radius [m]; absent: the robot's R = b + r
    radius_profile = [[0.0, 0.11], [0.05, 0.109]]   # [axial position, inner radius] [m]
    transition = 0.01                        # corners of the profile rounded over this length [m]
    [[pipe.deposits]]                        # z, angle, height, length, width, shape
    [[pipe.weld_beads]]                      # z, height, width
    [[pipe.friction_zones]]                  # z, length, wall_friction (angle, width, edge optional)
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import Any, Mapping

from pipesim.errors import ConfigError

__all__ = [
    "Pipe", "Deposit", "WeldBead", "FrictionZone", "PIPE_INCLINATIONS", "PIPE_KEYS", "DEPOSIT_SHAPES",
    "zone_friction", "zone_friction_scalar",
]

#: Named inclinations [rad] above the horizontal.
PIPE_INCLINATIONS = {"vertical": math.pi / 2, "horizontal": 0.0}
#: Keys of a ``[pipe]`` table.
PIPE_KEYS = ("inclination", "radius", "radius_profile", "deposits", "weld_beads", "friction_zones", "transition")
#: Linear pieces that approximate each rounded corner of a radius profile (``transition > 0``).
TRANSITION_PIECES = 8
#: Shapes of a wall deposit.
DEPOSIT_SHAPES = ("cap", "box", "ellipsoid")


#: Largest axial position or length [m] of a pipe feature: MuJoCo's ``mjMAXVAL`` (1e10), beyond
#: which it refuses a state (a robot cannot reach the feature) and a visual mesh overflows.
MAX_AXIAL = 1e10


def _number(where: str, key: str, value: Any, *, positive: bool = False, unit: str = "",
            axial: bool = False) -> float:
    """``value`` as a finite float (``> 0`` if ``positive``; ``|value| <= MAX_AXIAL`` if ``axial``),
    or a ConfigError naming ``key``."""
    ok = not isinstance(value, bool) and isinstance(value, numbers.Real) and math.isfinite(value)
    if ok and positive:
        ok = value > 0
    if not ok:
        need = "a finite number > 0" if positive else "a finite number"
        raise ConfigError(f"{where}: key {key!r} must be {need}{' ' + unit if unit else ''}, got {value!r}")
    if axial and abs(value) > MAX_AXIAL:
        raise ConfigError(f"{where}: key {key!r} must be at most {MAX_AXIAL:g} m in size (MuJoCo's largest "
                          f"coordinate), got {value!r}")
    return float(value)


def _table(where: str, data: Any, keys: tuple[str, ...], required: tuple[str, ...]) -> Mapping[str, Any]:
    """Check a sub-table: a mapping with only ``keys`` and every ``required`` key."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where} must be a table with keys {', '.join(keys)}, got {data!r}")
    for key in data:
        if key not in keys:
            raise ConfigError(f"{where}: key {key!r} is unknown; keys are: {', '.join(keys)}")
    missing = [k for k in required if k not in data]
    if missing:
        raise ConfigError(f"{where}: missing key(s) {', '.join(missing)}")
    return data


def _built(cls, where: str, values: Mapping[str, Any]):
    """``cls(**values)``, its refusal (which names the class) naming ``where`` instead."""
    try:
        return cls(**values)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {str(exc).removeprefix(cls.__name__ + ': ')}") from None


def _set(obj, key: str, value: Any) -> None:
    object.__setattr__(obj, key, value)


@dataclass(frozen=True)
class Deposit:
    """A solid deposit on the wall (pipe frame: z along the axis from the robot's start, angle as phi).

    ``z`` centre [m], ``angle`` centre [rad], ``height`` radial protrusion [m] (> 0), ``length``
    axial extent [m] (> 0), ``width`` angular extent [rad] (> 0, at most 2 pi), ``shape`` one of
    :data:`DEPOSIT_SHAPES`. Checked when made (a refusal names the key).
    """

    z: float
    angle: float
    height: float
    length: float
    width: float
    shape: str = "cap"

    KEYS = ("z", "angle", "height", "length", "width", "shape")

    def __post_init__(self):
        where = type(self).__name__
        if not isinstance(self.shape, str) or self.shape not in DEPOSIT_SHAPES:
            raise ConfigError(f"{where}: key 'shape' must be one of {', '.join(DEPOSIT_SHAPES)}, got {self.shape!r}")
        _set(self, "z", _number(where, "z", self.z, unit="m", axial=True))
        _set(self, "angle", _number(where, "angle", self.angle, unit="rad"))
        _set(self, "height", _number(where, "height", self.height, positive=True, unit="m"))
        _set(self, "length", _number(where, "length", self.length, positive=True, unit="m", axial=True))
        _set(self, "width", _deposit_width(where, self.width))

    @classmethod
    def from_mapping(cls, data: Any, *, where: str) -> "Deposit":
        return _built(cls, where, _table(where, data, cls.KEYS, cls.KEYS[:5]))


def _deposit_width(where: str, value: Any) -> float:
    width = _number(where, "width", value, positive=True, unit="rad")
    if width > 2.0 * math.pi + 1e-12:
        raise ConfigError(f"{where}: key 'width' must be at most 2 pi = {2.0 * math.pi:.6g} rad (the whole "
                          f"circumference), got {width!r}")
    return width


@dataclass(frozen=True)
class WeldBead:
    """A ring bump around the whole wall: ``z`` centre [m], ``height`` [m] (> 0), axial ``width`` [m] (> 0)."""

    z: float
    height: float
    width: float

    KEYS = ("z", "height", "width")

    def __post_init__(self):
        where = type(self).__name__
        _set(self, "z", _number(where, "z", self.z, unit="m", axial=True))
        _set(self, "height", _number(where, "height", self.height, positive=True, unit="m"))
        _set(self, "width", _number(where, "width", self.width, positive=True, unit="m", axial=True))

    @classmethod
    def from_mapping(cls, data: Any, *, where: str) -> "WeldBead":
        return _built(cls, where, _table(where, data, cls.KEYS, cls.KEYS))


@dataclass(frozen=True)
class FrictionZone:
    """A patch of the wall with its own friction coefficient (e.g. a wet patch).

    ``z`` centre [m] and ``length`` axial extent [m] (> 0): the zone covers
    ``|z' - z| <= length / 2``; ``wall_friction`` its Coulomb coefficient (>= 0; the wall
    elsewhere has the robot's ``wall_friction``); ``angle`` centre [rad] (same frame as ``phi``
    and a deposit's angle) and ``width`` angular extent [rad] (0 < width <= 2 pi, default the
    whole circumference). ``edge`` [m] (default 0: a sharp border): the coefficient changes
    linearly from the wall's to the zone's over this distance inside each border (axial borders
    by ``edge`` along the axis, angular ones over the same arc length on the wall), at most
    half the length (and half the arc of the width, checked against the robot's radius).
    Checked when made (a refusal names the key).
    """

    z: float
    length: float
    wall_friction: float
    angle: float = 0.0
    width: float = 2.0 * math.pi
    edge: float = 0.0

    KEYS = ("z", "length", "wall_friction", "angle", "width", "edge")

    def __post_init__(self):
        where = type(self).__name__
        mu = _number(where, "wall_friction", self.wall_friction)
        if mu < 0:
            raise ConfigError(f"{where}: key 'wall_friction' must be >= 0, got {mu!r}")
        length = _number(where, "length", self.length, positive=True, unit="m", axial=True)
        width = _number(where, "width", self.width, positive=True, unit="rad")
        if width > 2.0 * math.pi + 1e-12:
            raise ConfigError(f"{where}: key 'width' must be at most 2 pi = {2.0 * math.pi:.6g} rad (the whole "
                              f"circumference), got {width!r}")
        edge = _number(where, "edge", self.edge, unit="m")
        if not 0.0 <= edge <= 0.5 * length:
            raise ConfigError(f"{where}: key 'edge' must lie in [0, length / 2 = {0.5 * length:g}] m, got {edge!r}")
        _set(self, "z", _number(where, "z", self.z, unit="m", axial=True))
        _set(self, "length", length)
        _set(self, "wall_friction", mu)
        _set(self, "angle", _number(where, "angle", self.angle, unit="rad"))
        _set(self, "width", min(width, 2.0 * math.pi))
        _set(self, "edge", edge)

    @classmethod
    def from_mapping(cls, data: Any, *, where: str) -> "FrictionZone":
        d = _table(where, data, cls.KEYS, cls.KEYS[:3])
        if "angle" in d and "width" not in d:
            raise ConfigError(f"{where}: key 'angle' places a patch of 'width' rad, and 'width' is missing (without "
                              "it the zone covers the whole circumference: leave 'angle' out, or give 'width')")
        return _built(cls, where, d)

    @property
    def full_circle(self) -> bool:
        """True if the zone covers the whole circumference."""
        return self.width >= 2.0 * math.pi - 1e-12

    def as_row(self) -> list[float]:
        """``[z, length / 2, angle, width / 2 (>= pi: whole circumference), wall_friction, edge]``:
        the numbers the plants' friction look-ups use (the native wall callback's layout)."""
        return [self.z, 0.5 * self.length, self.angle, math.pi if self.full_circle else 0.5 * self.width,
                self.wall_friction, self.edge]


def zone_friction(rows, base: float, z, angle, radius):
    """Wall friction coefficient at axial position(s) ``z`` [m], azimuth(s) ``angle`` [rad] on a
    wall of radius ``radius`` [m] (arrays broadcast): ``base`` outside every zone, the zone's
    coefficient inside, blended linearly over each zone's ``edge``. ``rows``: the zones'
    :meth:`FrictionZone.as_row` ((n, 6); zones do not overlap, so at most one applies)."""
    import numpy as np

    rows = np.asarray(rows, dtype=float).reshape(-1, 6)
    zc, hl, ac, hw, mu, edge = rows.T
    z, angle, radius = np.broadcast_arrays(np.asarray(z, dtype=float), np.asarray(angle, dtype=float),
                                           np.asarray(radius, dtype=float))
    dz = hl - np.abs(z[..., None] - zc)                                       # >= 0 inside axially [m]
    da = (hw - np.abs(np.remainder(angle[..., None] - ac + math.pi, 2.0 * math.pi) - math.pi)) * radius[..., None]
    inside = np.minimum(dz, np.where(hw >= math.pi, np.inf, da))              # distance inside [m]
    sharp = edge <= 0
    w = np.where(sharp, inside >= 0, np.clip(inside / np.where(sharp, 1.0, edge), 0.0, 1.0))
    val = np.where(w >= 1, mu, base + w * (mu - base))
    hit = w > 0
    j = np.argmax(hit, axis=-1)[..., None]
    out = np.where(hit.any(axis=-1), np.take_along_axis(val, j, axis=-1)[..., 0], float(base))
    return float(out) if out.ndim == 0 else out


def zone_friction_scalar(rows, base: float, z: float, angle: float, radius: float) -> float:
    """:func:`zone_friction` at one point, on Python floats (the MuJoCo plant's per-step update:
    faster than numpy for a few zones); the same arithmetic."""
    for zc, hl, ac, hw, mu, edge in rows:
        inside = hl - abs(z - zc)
        if hw < math.pi:
            da = (hw - abs((angle - ac + math.pi) % (2.0 * math.pi) - math.pi)) * radius
            if da < inside:
                inside = da
        if edge <= 0:
            w = 1.0 if inside >= 0 else 0.0
        else:
            w = min(max(inside / edge, 0.0), 1.0)
        if w >= 1:
            return mu
        if w > 0:
            return base + w * (mu - base)
    return base


_FEATURES = (  # (attribute, singular, plural) of the features beyond a straight uniform pipe
    ("radius_profile", "a radius profile of {n} point", "a radius profile of {n} points"),
    ("deposits", "{n} deposit", "{n} deposits"),
    ("weld_beads", "{n} weld bead", "{n} weld beads"),
    ("friction_zones", "{n} friction zone", "{n} friction zones"),
)


@dataclass(frozen=True)
class Pipe:
    """A pipe.

    Attributes
    ----------
    inclination : float
        Angle of the axis above the horizontal [rad], in [-pi/2, pi/2]; pi/2 is the paper's
        vertical pipe (the robot climbs along +z against gravity).
    radius : float or None
        Inner radius [m]; None: the robot's ``R = b + r``.
    radius_profile : tuple of (z, radius)
        Piecewise-linear inner radius along the axis [m], z strictly increasing; empty: none.
        Exclusive with ``radius``.
    transition : float
        Length [m] over which each interior corner of ``radius_profile`` is rounded (a parabola
        tangent to both segments, so the cone angle changes continuously); 0: sharp corners.
        At most the shorter neighbouring segment.
    deposits, weld_beads, friction_zones : tuples of :class:`Deposit`, :class:`WeldBead`, :class:`FrictionZone`
    source : str
        The file it was read from, named in refusals ("pipe (FILE.toml): ..."); ignored by ``==``.
    """

    inclination: float = math.pi / 2
    radius: float | None = None
    radius_profile: tuple[tuple[float, float], ...] = ()
    deposits: tuple[Deposit, ...] = ()
    weld_beads: tuple[WeldBead, ...] = ()
    friction_zones: tuple[FrictionZone, ...] = ()
    transition: float = 0.0
    #: Where the pipe was read from (a file path), for messages; not part of the description.
    source: str = dataclasses.field(default="", compare=False)

    def __post_init__(self):
        inc = self.inclination
        if isinstance(inc, bool) or not isinstance(inc, numbers.Real) or not math.isfinite(inc):
            raise ConfigError(f"pipe inclination must be a finite number of rad, got {inc!r}")
        if not -math.pi / 2 <= inc <= math.pi / 2:
            raise ConfigError(f"pipe inclination must lie in [-pi/2, pi/2] rad, got {inc!r}")
        object.__setattr__(self, "inclination", float(inc))
        r = self.radius
        if r is not None:
            if isinstance(r, bool) or not isinstance(r, numbers.Real) or not (math.isfinite(r) and r > 0):
                raise ConfigError(f"pipe radius must be a finite number > 0 m, got {r!r}")
            object.__setattr__(self, "radius", float(r))
        raw = self.radius_profile
        if isinstance(raw, (str, bytes)) or not isinstance(raw, (list, tuple)):
            raise ConfigError(f"pipe radius_profile must be a list of [z, radius] pairs [m], got {raw!r}")
        for i, pt in enumerate(raw):
            if isinstance(pt, (str, bytes)) or not isinstance(pt, (list, tuple)) or len(pt) != 2:
                raise ConfigError(f"pipe radius_profile point {i} must be [z, radius], got {pt!r}")
        prof = tuple(tuple(pt) for pt in raw)
        for i, pt in enumerate(prof):
            _number(f"pipe radius_profile point {i}", "z", pt[0], unit="m", axial=True)
            _number(f"pipe radius_profile point {i}", "radius", pt[1], positive=True, unit="m")
            if i and not pt[0] > prof[i - 1][0]:
                raise ConfigError(f"pipe radius_profile: z must increase strictly, got {prof[i - 1][0]!r} "
                                  f"then {pt[0]!r} at point {i}")
        if prof and len(prof) < 2:
            raise ConfigError(f"pipe radius_profile needs at least 2 points, got {len(prof)}")
        if prof and r is not None:
            raise ConfigError("pipe: give 'radius' or 'radius_profile', not both")
        object.__setattr__(self, "radius_profile", tuple((float(z), float(rr)) for z, rr in prof))
        tr = self.transition
        if isinstance(tr, bool) or not isinstance(tr, numbers.Real) or not (math.isfinite(tr) and tr >= 0):
            raise ConfigError(f"pipe transition must be a finite number >= 0 m, got {tr!r}")
        object.__setattr__(self, "transition", float(tr))
        for i in range(1, len(prof) - 1):
            seg = min(prof[i][0] - prof[i - 1][0], prof[i + 1][0] - prof[i][0])
            if tr > seg:
                raise ConfigError(f"pipe transition {tr:g} m is longer than a segment next to radius_profile "
                                  f"point {i} (z = {prof[i][0]:g} m, shorter segment {seg:g} m)")
        for attr, kind in (("deposits", Deposit), ("weld_beads", WeldBead), ("friction_zones", FrictionZone)):
            items = tuple(getattr(self, attr))
            for i, item in enumerate(items):
                if not isinstance(item, kind):
                    raise ConfigError(f"pipe {attr}[{i}] must be a {kind.__name__}, got {item!r}")
            object.__setattr__(self, attr, items)
        zones = self.friction_zones
        for i in range(len(zones)):
            for j in range(i + 1, len(zones)):
                a, b = zones[i], zones[j]
                dang = abs(math.remainder(a.angle - b.angle, 2.0 * math.pi))
                if abs(a.z - b.z) < 0.5 * (a.length + b.length) and (
                        a.full_circle or b.full_circle or dang < 0.5 * (a.width + b.width)):
                    raise ConfigError(
                        f"pipe friction_zones[{i}] (z = {a.z:g} m, length {a.length:g} m) and friction_zones[{j}] "
                        f"(z = {b.z:g} m, length {b.length:g} m) overlap: axial gap {abs(a.z - b.z):.4g} m < "
                        f"{0.5 * (a.length + b.length):.4g} m"
                        + ("" if a.full_circle or b.full_circle else
                           f" and angular gap {dang:.4g} rad < {0.5 * (a.width + b.width):.4g} rad"))

    # ---- reading -----------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """``vertical``, ``horizontal`` or the inclination in rad as text (for labels and scenes)."""
        for nm, v in PIPE_INCLINATIONS.items():
            if self.inclination == v:
                return nm
        return f"{self.inclination:g}"

    def radius_for(self, params) -> float:
        """Inner radius [m] of this (uniform) pipe for the robot ``params``: ``radius`` or ``R = b + r``."""
        return params.pipe_radius if self.radius is None else self.radius

    def leg_compression(self, params) -> float:
        """``R - rho`` [m]: how far each leg is pushed in from its nominal length (negative: extended)."""
        return params.pipe_radius - self.radius_for(params)

    def seated_params(self, params, *, where: str = ""):
        """The robot ``params`` as it sits in this pipe: leg length ``b - (R - rho)``, so that
        ``R`` becomes ``rho``, and normal force ``F_N + k (R - rho)``.

        Every derived quantity follows (``pipe_radius``, ``radius_ratio``, ``rotor_base_inertia``,
        Eq. 13's ``axle_friction_torque_max``). A radius the legs cannot reach is refused with the
        numbers: compression beyond ``leg_travel``, or an extension that leaves the spring no
        force (``F_N + k (R - rho) <= 0``). Returns ``params`` itself when ``rho = R``.
        """
        if self.radius is None or self.radius == params.pipe_radius:
            return params
        where = where or self._label()
        rho, R, k = self.radius, params.pipe_radius, params.spring_stiffness
        dr = R - rho
        if dr > params.leg_travel:
            raise ConfigError(
                f"{where}: radius {rho:g} m needs every leg compressed by {1e3 * dr:.4g} mm (R = b + r = {R:g} m), "
                f"beyond the leg travel of {1e3 * params.leg_travel:.4g} mm (smallest radius "
                f"{R - params.leg_travel:g} m)")
        fn = params.normal_force + k * dr
        if fn <= 0:
            raise ConfigError(
                f"{where}: radius {rho:g} m extends every leg by {-1e3 * dr:.4g} mm (R = b + r = {R:g} m): "
                f"the spring force F_N + k (R - rho) = {params.normal_force:g} + {k:g} x ({dr:.4g}) = {fn:.4g} N "
                f"<= 0, the wheels leave the wall (largest radius below {R + params.normal_force / k:g} m)")
        return dataclasses.replace(params, leg_length=params.leg_length - dr, normal_force=fn)

    def seated_summary(self, params) -> dict[str, float]:
        """``pipe_radius`` rho [m], ``leg_compression`` R - rho [m] and ``normal_force``
        F_N + k (R - rho) [N] of the robot ``params`` in this pipe (for manifests)."""
        seated = self.seated_params(params)
        return {"pipe_radius": seated.pipe_radius, "leg_compression": self.leg_compression(params),
                "normal_force": seated.normal_force}

    # ---- the pipe along its axis ----------------------------------------------------------------
    def radius_profile_table(self, params) -> tuple["np.ndarray", "np.ndarray"]:
        """``(z (n,), rho (n,))`` [m] of the inner radius along the axis: the ``radius_profile``
        points, or one point ``(0, rho)`` of a uniform pipe. Beyond the first and last points the
        radius stays constant (:meth:`radius_at`)."""
        import numpy as np

        if self.radius_profile:
            pts = np.array(self.radius_profile, dtype=float)
            if self.transition > 0 and len(pts) > 2:
                return self._rounded(pts)
            return pts[:, 0].copy(), pts[:, 1].copy()
        return np.zeros(1), np.array([self.radius_for(params)], dtype=float)

    def _rounded(self, pts):
        """The profile with each interior corner replaced by the parabola tangent to both segments
        over ``transition`` (centred on the corner), sampled as :data:`TRANSITION_PIECES` chords."""
        import numpy as np

        h = 0.5 * self.transition
        zs, rs = [pts[0, 0]], [pts[0, 1]]
        for i in range(1, len(pts) - 1):
            s0 = (pts[i, 1] - pts[i - 1, 1]) / (pts[i, 0] - pts[i - 1, 0])
            s1 = (pts[i + 1, 1] - pts[i, 1]) / (pts[i + 1, 0] - pts[i, 0])
            z0, r0 = pts[i, 0] - h, pts[i, 1] - s0 * h
            u = np.linspace(0.0, 2.0 * h, TRANSITION_PIECES + 1)
            # r(u) = r0 + s0 u + (s1 - s0) u^2 / (4 h): slope s0 at u = 0, s1 at u = 2h
            r = r0 + s0 * u + (s1 - s0) * u * u / (4.0 * h)
            for zu, ru in zip(z0 + u, r):
                if zu > zs[-1] + 1e-12:
                    zs.append(zu)
                    rs.append(ru)
        if pts[-1, 0] > zs[-1] + 1e-12:
            zs.append(pts[-1, 0])
            rs.append(pts[-1, 1])
        return np.array(zs), np.array(rs)

    def radius_at(self, params, z):
        """Inner radius ``rho(z)`` [m] at axial position(s) ``z`` [m] (piecewise linear, constant
        beyond the profile's ends); ``z`` float or array, same shape out."""
        import numpy as np

        zs, rs = self.radius_profile_table(params)
        out = np.interp(z, zs, rs)
        return float(out) if np.ndim(out) == 0 else out

    def slope_at(self, params, z):
        """``d rho / d z`` at ``z`` (the tangent of the wall's cone angle; 0 beyond the ends and in
        a uniform pipe). At a profile point the slope of the segment that starts there."""
        import numpy as np

        zs, rs = self.radius_profile_table(params)
        z_arr = np.asarray(z, dtype=float)
        if len(zs) < 2:
            out = np.zeros_like(z_arr)
        else:
            seg = np.diff(rs) / np.diff(zs)
            i = np.clip(np.searchsorted(zs, z_arr, side="right") - 1, 0, len(seg) - 1)
            out = np.where((z_arr < zs[0]) | (z_arr >= zs[-1]), 0.0, seg[i])
        return float(out) if np.ndim(out) == 0 else out

    def wall_friction_at(self, params, z, angle):
        """The wall's friction coefficient at axial position(s) ``z`` [m] and azimuth(s) ``angle``
        [rad]: the robot's ``wall_friction``, or a friction zone's (:func:`zone_friction`)."""
        if not self.friction_zones:
            import numpy as np

            out = np.full(np.broadcast(np.asarray(z), np.asarray(angle)).shape, float(params.wall_friction))
            return float(out) if out.ndim == 0 else out
        return zone_friction([zn.as_row() for zn in self.friction_zones], params.wall_friction, z, angle,
                             self.radius_at(params, z))

    def at(self, params, z: float) -> "Pipe":
        """The uniform pipe of this one's inclination and local radius ``rho(z)`` (no other feature)."""
        return Pipe(inclination=self.inclination, radius=self.radius_at(params, z), source=self.source)

    def check_for(self, params) -> None:
        """Refuse, with the numbers, a pipe the robot ``params`` cannot sit in or pass: a radius of the
        profile beyond the legs' reach (each point as :meth:`seated_params` does), a deposit or weld
        bead taller than the leg travel left at its position, or two deposits that overlap."""
        where = self._label()
        zs, rs = self.radius_profile_table(params)
        if self.radius_profile:
            for i, (zi, ri) in enumerate(zip(zs, rs)):
                Pipe(inclination=self.inclination, radius=float(ri)).seated_params(
                    params, where=f"{where}: radius_profile point {i} (z = {zi:g} m)")
        for attr, items in (("deposits", self.deposits), ("weld_beads", self.weld_beads)):
            for i, item in enumerate(items):
                left = params.leg_travel - (params.pipe_radius - self.radius_at(params, item.z))
                if item.height >= left:
                    raise ConfigError(
                        f"{where}: {attr}[{i}] at z = {item.z:g} m is {1e3 * item.height:.4g} mm high, the legs have "
                        f"{1e3 * left:.4g} mm of travel left there (leg_travel {1e3 * params.leg_travel:.4g} mm); "
                        "the wheels could not climb it")
        for i, zone in enumerate(self.friction_zones):
            rho = self.radius_at(params, zone.z)
            if not zone.full_circle and zone.edge > 0.5 * zone.width * rho:
                raise ConfigError(
                    f"{where}: friction_zones[{i}] edge {zone.edge:g} m is longer than half its arc "
                    f"({0.5 * zone.width:g} rad x {rho:g} m = {0.5 * zone.width * rho:.4g} m)")
        deps = self.deposits
        for i in range(len(deps)):
            for j in range(i + 1, len(deps)):
                a, b = deps[i], deps[j]
                dang = abs(math.remainder(a.angle - b.angle, 2.0 * math.pi))
                if abs(a.z - b.z) < 0.5 * (a.length + b.length) and dang < 0.5 * (a.width + b.width):
                    raise ConfigError(
                        f"{where}: deposits[{i}] (z = {a.z:g} m, angle {a.angle:g} rad) and deposits[{j}] "
                        f"(z = {b.z:g} m, angle {b.angle:g} rad) overlap: axial gap {abs(a.z - b.z):.4g} m < "
                        f"{0.5 * (a.length + b.length):.4g} m and angular gap {dang:.4g} rad < "
                        f"{0.5 * (a.width + b.width):.4g} rad")

    def _label(self) -> str:
        return f"pipe ({self.source})" if self.source else "pipe"

    def features(self) -> list[str]:
        """Descriptions of the features beyond a straight pipe of one radius (empty if none)."""
        out = []
        for attr, one, many in _FEATURES:
            n = len(getattr(self, attr))
            if n:
                out.append((one if n == 1 else many).format(n=n))
        return out

    def refuse_features(self, who: str, represents: str, *, allowed: tuple[str, ...] = ()) -> None:
        """Raise a ConfigError if this pipe has a feature (other than ``allowed`` attribute names)
        that ``who`` cannot represent: "``who`` represents ``represents``; got ...".
        """
        got = []
        for attr, one, many in _FEATURES:
            n = len(getattr(self, attr))
            if n and attr not in allowed:
                got.append((one if n == 1 else many).format(n=n))
        if got:
            src = f" in {self.source}" if self.source else ""
            raise ConfigError(f"{who} represent{'' if who.endswith('s') else 's'} {represents}; "
                              f"got {' and '.join(got)}{src}")

    def as_dict(self) -> dict[str, Any]:
        """The ``[pipe]`` table of this pipe, every key (for manifests; :meth:`parse` reads it back)."""
        return {
            "inclination": self.inclination, "radius": self.radius,
            "radius_profile": [list(pt) for pt in self.radius_profile],
            "deposits": [dataclasses.asdict(d) for d in self.deposits],
            "weld_beads": [dataclasses.asdict(b) for b in self.weld_beads],
            "friction_zones": [dataclasses.asdict(f) for f in self.friction_zones],
            "transition": self.transition,
        }

    # ---- parsing -----------------------------------------------------------------------------
    @classmethod
    def parse(cls, value: Any, *, where: str = "pipe") -> "Pipe":
        """A :class:`Pipe` from any accepted spelling (see module docstring).

        ``where`` names the argument in error messages (e.g. ``"--pipe"``).
        """
        if isinstance(value, Pipe):
            return value
        if isinstance(value, bool):
            raise ConfigError(f"{where} must be 'vertical', 'horizontal', an inclination in rad, a [pipe] table "
                              f"or a TOML file, got {value!r}")
        if isinstance(value, numbers.Real):
            return cls._make(where, inclination=value)
        if isinstance(value, Mapping):
            return cls.from_mapping(value, where=where)
        if isinstance(value, str):
            if value in PIPE_INCLINATIONS:
                return cls(inclination=PIPE_INCLINATIONS[value])
            try:
                inc = float(value)
            except ValueError:
                inc = None
            if inc is not None:
                return cls._make(where, inclination=inc)
            if value.lower().endswith(".toml"):
                return cls.from_toml(value, where=where)
        raise ConfigError(f"{where} must be 'vertical', 'horizontal', an inclination in rad, a [pipe] table or a "
                          f"TOML file, got {value!r}")

    @classmethod
    def _make(cls, where: str, **kw) -> "Pipe":
        try:
            return cls(**kw)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, where: str = "pipe") -> "Pipe":
        """A pipe from the keys of a ``[pipe]`` table; unknown keys are refused."""
        for key in data:
            if key not in PIPE_KEYS:
                raise ConfigError(f"{where}: key {key!r} is unknown; [pipe] keys are: {', '.join(PIPE_KEYS)}")
        kw: dict[str, Any] = {}
        if "inclination" in data:
            inc = data["inclination"]
            if isinstance(inc, str):
                if inc not in PIPE_INCLINATIONS:
                    raise ConfigError(f"{where}: key 'inclination' must be 'vertical', 'horizontal' or a number "
                                      f"of rad, got {inc!r}")
                inc = PIPE_INCLINATIONS[inc]
            elif isinstance(inc, bool) or not isinstance(inc, numbers.Real):
                raise ConfigError(f"{where}: key 'inclination' must be 'vertical', 'horizontal' or a number "
                                  f"of rad, got {inc!r}")
            kw["inclination"] = inc
        if data.get("radius") is not None:
            kw["radius"] = _number(where, "radius", data["radius"], positive=True, unit="m")
        if "radius_profile" in data:
            prof = data["radius_profile"]
            if not isinstance(prof, (list, tuple)) or any(
                    not isinstance(pt, (list, tuple)) or len(pt) != 2 for pt in prof):
                raise ConfigError(f"{where}: key 'radius_profile' must be a list of [z, radius] pairs [m], "
                                  f"got {prof!r}")
            kw["radius_profile"] = prof
        if "transition" in data:
            if not data.get("radius_profile") and data["transition"] != 0:   # as_dict writes 0 without a profile
                raise ConfigError(f"{where}: key 'transition' rounds the corners of 'radius_profile', and there is "
                                  f"no radius_profile; got transition = {data['transition']!r}")
            kw["transition"] = _number(where, "transition", data["transition"], unit="m")
        for key, kind in (("deposits", Deposit), ("weld_beads", WeldBead), ("friction_zones", FrictionZone)):
            if key in data:
                items = data[key]
                if not isinstance(items, (list, tuple)):
                    raise ConfigError(f"{where}: key {key!r} must be a list of tables ([[pipe.{key}]]), "
                                      f"got {items!r}")
                kw[key] = tuple(kind.from_mapping(it, where=f"{where}: {key}[{i}]") for i, it in enumerate(items))
        return cls._make(where, **kw)

    @classmethod
    def from_toml(cls, path: str, *, where: str = "pipe") -> "Pipe":
        """A pipe from the ``[pipe]`` table of a TOML file."""
        import tomllib
        from pathlib import Path

        from pipesim.inputfiles import read_text

        text = read_text(Path(path), what=f"{where} file", expected="a UTF-8 TOML file with a [pipe] table")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{where}: cannot read {path!r} as TOML: {exc}") from None
        table = data.get("pipe")
        if not isinstance(table, dict):
            raise ConfigError(f"{where}: {path!r} has no [pipe] table")
        other = [k for k in data if k != "pipe"]
        if other:
            raise ConfigError(f"{where} ({path}): top-level key {other[0]!r} is unknown; a pipe file holds one "
                              "[pipe] table (its deposits, beads and zones are [[pipe.deposits]], ...)")
        return dataclasses.replace(cls.from_mapping(table, where=f"{where} ({path})"), source=str(path))
