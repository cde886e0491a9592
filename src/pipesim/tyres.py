"""Wheel tyres: the wheel-wall contact law, its coefficients from the wheel's material, and the law.

A parameter set chooses the law of every wheel-wall contact (``tyre_law``):

* ``"rigid"``: MuJoCo's own friction (elliptic cone, soft constraint). Below the Coulomb bound it
  behaves as a viscous creep ``F = -(B / R) v_slip`` with ``B / R`` of order 1e4-1e5 N s/m
  (docs/stability.md reads it off the constraint rows): for the robot's dynamics, rolling without
  slip. Kept for the idealised study and for comparison.
* ``"creep"``: Kalker's linear creep theory with a relaxation length (a tyre). The wall's force on a
  wheel along its axle (lateral), along its rolling direction (longitudinal) and its moment about
  the contact normal (spin) are

      steady rolling:  F_y = -C_y nu_y,  F_x = -C_x nu_x,  M_z = -C_z psi

  with the creepages ``nu = v_slip / V`` (slip velocity of the wheel's material at the contact over
  the rolling speed ``V``) and ``psi = omega_n / V`` (spin about the normal over ``V``). Each is
  realised as a Maxwell element, a tread spring ``k = C / sigma`` whose deflection ``y`` relaxes as
  the wheel rolls (Pacejka's single-contact-point transient tyre, *Tire and Vehicle Dynamics*,
  3rd ed., 2012, section 7.2):

      dy/dt = v_slip - (V / sigma) y,     F = -k y,

  which is the creep law ``F = -C v_slip / V`` in steady rolling, a spring (true stiction: no
  creep under a constant side load) when the wheel stands still, and continuous through ``V = 0``.
  The relaxation length is the patch's half-length, ``sigma = c`` (the brush model's value,
  Pacejka section 3.2). Saturation: the tread deflection is bounded so that the tangential force
  ``|(F_x, F_y)| <= mu F_N`` (Coulomb's circle) and ``|M_z| <= (3 pi / 16) mu F_N c`` (the
  pivoting moment of a Hertzian patch); past the bound the patch slides with the bounded force
  along the deflection. This is linear creep clipped at Coulomb (a one-element brush), chosen
  over the cubic brush (Fiala) curve because it keeps Kalker's coefficients exact up to the bound,
  which is what a validation of the creep regime needs; the robot's steady wheel forces are a few
  per cent of ``mu F_N``, where the two laws agree.

Coefficients, given directly (``lateral_creep``, ``longitudinal_creep`` [N], ``spin_creep``
[N m^2], ``relaxation_length`` [m]; ``spin_creep_scale`` multiplies the spin moment, 0 removes it) or derived from ``wheel_material`` on ``wall_material``
(:data:`MATERIALS`): the patch from Hertz for the sphere wheel of radius ``r`` on the concave
wall of radius ``R`` at the normal force, ``c = sqrt(a b) = (3 F_N R_e / (4 E*))^(1/3)``,
``R_e = sqrt(R' R'')`` with the principal relative radii ``R' = r`` (along the pipe axis) and
``R'' = 1 / (1/r - 1/R)`` (round it), ``1/E* = (1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2`` (K. L. Johnson,
*Contact Mechanics*, 1985, section 4.2, eq. 4.41); ``C_x = G c^2 C11``, ``C_y = G c^2 C22`` with
Kalker's coefficients at ``a / b = 1`` (Kalker 1990, Table E.3; the patch is within a few per cent
of round for these wheels: :attr:`Tyre.aspect`) and the pair's ``1/G = (1/G_1 + 1/G_2) / 2``,
``nu = (G / 2)(nu_1/G_1 + nu_2/G_2)``. The spin moment uses the torsional stiffness of a circular
patch in full stick, ``k_z = (8/3) G c^3`` (Lubkin 1951, Johnson section 7.4), so ``C_z = k_z c``.
Derived coefficients follow the normal force as Hertz does (``C_x, C_y ∝ F_N^(2/3)``,
``sigma ∝ F_N^(1/3)``, ``C_z ∝ F_N^(4/3)``); given ones are constants.

Not applied: Kalker's spin-lateral coupling ``C23`` (a lateral force ``G c^3 C23 psi`` from spin and
the matching moment from lateral creep). In steady screw motion the spin creepage is zero (a helix
is a geodesic of the cylinder; ``omega . n`` is the steering rate alone), and the coupling is
antisymmetric, which the implicit integration of the tread (:mod:`pipesim.multibody`) cannot take;
:attr:`Tyre.spin_lateral` reports its size.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass
from importlib import resources

import numpy as np

from pipesim.errors import ParameterError

__all__ = [
    "TYRE_LAWS", "Material", "materials", "material", "kalker_coefficients", "combined_elastic",
    "hertz_patch", "HertzPatch", "Tyre", "tyre_of", "steady_forces",
]

TYRE_LAWS = ("rigid", "creep")
#: Pivoting moment of a Hertzian circular patch in full slip per (mu F_N c): int r p dA / (P a).
PIVOT_FACTOR = 3.0 * math.pi / 16.0
#: Torsional stiffness of a circular patch in full stick per (G c^3) of the pair (Lubkin 1951).
TORSION_FACTOR = 8.0 / 3.0


@dataclass(frozen=True)
class Material:
    """An isotropic elastic material: shear modulus ``G`` [Pa] and Poisson's ratio ``nu``."""

    name: str
    description: str
    shear_modulus: float
    poisson_ratio: float
    source: str

    @property
    def youngs_modulus(self) -> float:
        """``E = 2 G (1 + nu)`` [Pa]."""
        return 2.0 * self.shear_modulus * (1.0 + self.poisson_ratio)


def _data(name: str) -> dict:
    return tomllib.loads((resources.files("pipesim") / "data" / "tyres" / name).read_text(encoding="utf-8"))


@functools.cache
def materials() -> dict[str, Material]:
    """The shipped material table (``data/tyres/materials.toml``), by name."""
    return {k: Material(name=k, description=v["description"], shear_modulus=float(v["shear_modulus"]),
                        poisson_ratio=float(v["poisson_ratio"]), source=v["source"])
            for k, v in _data("materials.toml").items()}


def material(name: str, *, key: str = "wheel_material") -> Material:
    """The material ``name``; a clear error naming ``key`` for an unknown one."""
    table = materials()
    if name not in table:
        raise ParameterError(f"parameter {key} must be one of {', '.join(sorted(table))}, got {name!r}")
    return table[name]


@functools.cache
def _kalker_table() -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    t = _data("kalker_table_e3.toml")
    g, nu = np.array(t["g"]), np.array(t["nu"])
    tabs = {case: np.stack([np.array(t[case][c]) for c in ("C11", "C22", "C23")]) for case in ("a_le_b", "b_le_a")}
    return g, nu, tabs


def kalker_coefficients(nu: float, a_over_b: float) -> tuple[float, float, float]:
    """Kalker's ``(C11, C22, C23)`` at Poisson's ratio ``nu`` in [0, 0.5] and patch aspect ``a / b``
    in [0.1, 10] (``a`` along the rolling direction), Kalker 1990 Table E.3: linear in the aspect
    between the table's rows, quadratic (through nu = 0, 0.25, 0.5) in ``nu``."""
    if not (0.0 <= nu <= 0.5):
        raise ParameterError(f"Poisson's ratio for Kalker's coefficients must be in [0, 0.5], got {nu}")
    if not (0.1 <= a_over_b <= 10.0):
        raise ParameterError(f"contact patch aspect a/b must be in [0.1, 10] for Kalker's table, got {a_over_b}")
    g_rows, nus, tabs = _kalker_table()
    case, g = ("a_le_b", a_over_b) if a_over_b <= 1.0 else ("b_le_a", 1.0 / a_over_b)
    tab = tabs[case]                                   # (3 coefficients, 10 rows, 3 nu)
    at_g = np.array([[np.interp(g, g_rows, tab[c, :, j]) for j in range(3)] for c in range(3)])
    n0, n1, n2 = nus
    w = np.array([(nu - n1) * (nu - n2) / ((n0 - n1) * (n0 - n2)),
                  (nu - n0) * (nu - n2) / ((n1 - n0) * (n1 - n2)),
                  (nu - n0) * (nu - n1) / ((n2 - n0) * (n2 - n1))])
    c11, c22, c23 = at_g @ w
    return float(c11), float(c22), float(c23)


def combined_elastic(m1: Material, m2: Material) -> tuple[float, float, float]:
    """``(G, nu, E*)`` of a contact pair: Kalker's ``1/G = (1/G_1 + 1/G_2)/2``,
    ``nu = (G/2)(nu_1/G_1 + nu_2/G_2)`` and Hertz's ``1/E* = (1-nu_1^2)/E_1 + (1-nu_2^2)/E_2`` [Pa]."""
    g = 2.0 / (1.0 / m1.shear_modulus + 1.0 / m2.shear_modulus)
    nu = 0.5 * g * (m1.poisson_ratio / m1.shear_modulus + m2.poisson_ratio / m2.shear_modulus)
    e_star = 1.0 / ((1 - m1.poisson_ratio**2) / m1.youngs_modulus + (1 - m2.poisson_ratio**2) / m2.youngs_modulus)
    return g, nu, e_star


@dataclass(frozen=True)
class HertzPatch:
    """Hertz contact of a sphere wheel inside a cylinder: ``c = sqrt(a b)`` [m], semi-axes along the
    pipe axis ``a_axial`` and round it ``a_round`` [m], at ``normal_force`` [N]."""

    c: float
    a_axial: float
    a_round: float
    normal_force: float


def hertz_patch(normal_force: float, wheel_radius: float, wall_radius: float, e_star: float) -> HertzPatch:
    """The patch of a sphere of radius ``wheel_radius`` pressed with ``normal_force`` on the inside
    of a cylinder of radius ``wall_radius``, pair modulus ``e_star`` (Johnson 1985, eqs. 4.41-4.43:
    ``c`` from the equivalent radius ``sqrt(R' R'')``, ``b / a ~ (R' / R'')^(2/3)``)."""
    if not (normal_force > 0 and wheel_radius > 0 and wall_radius > wheel_radius and e_star > 0):
        raise ParameterError(f"Hertz patch needs normal force, e_star > 0 and wall radius > wheel radius, got "
                             f"F_N {normal_force}, r {wheel_radius}, R {wall_radius}, E* {e_star}")
    r_axial = wheel_radius
    r_round = 1.0 / (1.0 / wheel_radius - 1.0 / wall_radius)
    r_e = math.sqrt(r_axial * r_round)
    c = (3.0 * normal_force * r_e / (4.0 * e_star)) ** (1.0 / 3.0)
    ratio = (r_axial / r_round) ** (2.0 / 3.0)          # a_axial / a_round < 1: longer round the pipe
    return HertzPatch(c=c, a_axial=c * math.sqrt(ratio), a_round=c / math.sqrt(ratio), normal_force=normal_force)


@dataclass(frozen=True)
class Tyre:
    """The creep law of one wheel at the reference normal force ``normal_force`` [N].

    ``lateral`` ``C_y`` and ``longitudinal`` ``C_x`` [N per unit creepage], ``spin`` ``C_z`` [N m^2
    per unit spin creepage 1/m], ``relaxation_length`` ``sigma`` [m], ``pivot_length`` [m] (the
    spin moment's bound is ``mu F_N pivot_length``), ``hertz_scaling`` (coefficients follow the
    normal force as Hertz does). With a material: ``patch`` (:class:`HertzPatch`), the pair's
    ``shear_modulus`` and ``poisson_ratio``, ``kalker`` ``(C11, C22, C23)`` and ``spin_lateral``
    ``G c^3 C23`` [N m] (not applied; module docstring).
    """

    lateral: float
    longitudinal: float
    spin: float
    relaxation_length: float
    pivot_length: float
    normal_force: float
    friction: float
    hertz_scaling: bool
    wheel_material: str = ""
    wall_material: str = ""
    patch: HertzPatch | None = None
    shear_modulus: float = 0.0
    poisson_ratio: float = 0.0
    kalker: tuple[float, float, float] = (0.0, 0.0, 0.0)
    spin_lateral: float = 0.0

    @property
    def aspect(self) -> float:
        """Patch aspect ``a_axial / a_round`` of the Hertz patch (1 for given coefficients)."""
        return self.patch.a_axial / self.patch.a_round if self.patch else 1.0

    def at(self, normal_force: float) -> tuple[float, float, float, float, float]:
        """``(C_y, C_x, C_z, sigma, pivot_length)`` at ``normal_force`` [N]."""
        s = (max(normal_force, 0.0) / self.normal_force) ** (1.0 / 3.0) if self.hertz_scaling else 1.0
        return (self.lateral * s * s, self.longitudinal * s * s, self.spin * s**4,
                self.relaxation_length * s, self.pivot_length * s)

    def describe(self) -> dict:
        """The coefficients a run uses, for manifests and ``describe()``."""
        out = {"law": "creep", "lateral_creep_N": self.lateral, "longitudinal_creep_N": self.longitudinal,
               "spin_creep_Nm2": self.spin, "relaxation_length_m": self.relaxation_length,
               "pivot_length_m": self.pivot_length, "reference_normal_force_N": self.normal_force,
               "friction": self.friction, "hertz_scaling": self.hertz_scaling}
        if self.patch is not None:
            out.update({"wheel_material": self.wheel_material, "wall_material": self.wall_material,
                        "patch_c_m": self.patch.c, "patch_aspect": self.aspect,
                        "pair_shear_modulus_Pa": self.shear_modulus, "pair_poisson_ratio": self.poisson_ratio,
                        "kalker_C11_C22_C23": list(self.kalker), "spin_lateral_Nm_not_applied": self.spin_lateral})
        return out


def tyre_of(params, *, wheel_radius: float | None = None, normal_force: float | None = None) -> Tyre | None:
    """The tyre of a parameter set (a :class:`~pipesim.params.RobotParams`), None for ``rigid``.

    ``wheel_radius`` (default the rotor wheels' ``r``) and ``normal_force`` (default ``F_N``) pick the
    wheel; the wall is the pipe of radius ``R = b + r``. Coefficients the set gives (> 0) win over
    the derived ones.
    """
    if params.tyre_law == "rigid":
        return None
    r = params.wheel_radius if wheel_radius is None else wheel_radius
    fn = params.normal_force if normal_force is None else normal_force
    mu = params.wall_friction
    if not fn > 0:
        raise ParameterError(f"tyre_law 'creep' needs normal_force > 0 N, got {fn}")
    given = {"lateral": params.lateral_creep, "longitudinal": params.longitudinal_creep,
             "spin": params.spin_creep, "relaxation_length": params.relaxation_length}
    if not params.wheel_material:
        sigma = given["relaxation_length"]
        return Tyre(lateral=given["lateral"], longitudinal=given["longitudinal"],
                    spin=given["spin"] * params.spin_creep_scale,
                    relaxation_length=sigma, pivot_length=PIVOT_FACTOR * sigma, normal_force=fn, friction=mu,
                    hertz_scaling=False)
    wheel, wall = material(params.wheel_material), material(params.wall_material, key="wall_material")
    g, nu, e_star = combined_elastic(wheel, wall)
    patch = hertz_patch(fn, r, params.pipe_radius, e_star)
    c = patch.c
    c11, c22, c23 = kalker_coefficients(nu, 1.0)
    derived = {"lateral": g * c * c * c22, "longitudinal": g * c * c * c11,
               "spin": TORSION_FACTOR * g * c**4, "relaxation_length": c}
    vals = {k: (given[k] if given[k] > 0 else derived[k]) for k in derived}
    return Tyre(lateral=vals["lateral"], longitudinal=vals["longitudinal"], spin=vals["spin"] * params.spin_creep_scale,
                relaxation_length=vals["relaxation_length"], pivot_length=PIVOT_FACTOR * c, normal_force=fn,
                friction=mu, hertz_scaling=True, wheel_material=wheel.name, wall_material=wall.name, patch=patch,
                shear_modulus=g, poisson_ratio=nu, kalker=(c11, c22, c23), spin_lateral=g * c**3 * c23)


def steady_forces(tyre: Tyre, creepages, normal_force: float) -> np.ndarray:
    """The law in steady rolling: ``(F_y, F_x, M_z)`` [N, N, N m] at ``creepages`` ``(nu_y, nu_x, psi)``
    ([-, -, 1/m]) and ``normal_force`` [N]: linear creep, the force clipped to Coulomb's circle
    ``mu F_N`` along its direction and the moment to ``mu F_N pivot_length``."""
    nu_y, nu_x, psi = (float(v) for v in creepages)
    cy, cx, cz, _, piv = tyre.at(normal_force)
    f = np.array([-cy * nu_y, -cx * nu_x])
    lim = tyre.friction * normal_force
    mag = float(np.hypot(*f))
    if mag > lim:
        f *= lim / mag
    m = -cz * psi
    mlim = tyre.friction * normal_force * piv
    return np.array([f[0], f[1], max(-mlim, min(mlim, m))])
