"""The tyre law (pipesim.tyres): its coefficients, and MuJoCo realising it (single-wheel bench, plant)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipesim.errors import ParameterError
from pipesim.params import load_params, with_overrides
from pipesim.tyres import (combined_elastic, hertz_patch, kalker_coefficients, material, materials, steady_forces,
                           tyre_of)

T3 = load_params("table3")
T1 = load_params("table1")
URETHANE = {"tyre_law": "creep", "wheel_material": "urethane"}
T3U = with_overrides(T3, URETHANE)
T1U = with_overrides(T1, URETHANE)


# ---- coefficients -----------------------------------------------------------------------------

def test_kalker_coefficients_are_the_table_at_its_nodes():
    """Kalker 1990 Table E.3 at a/b = 1 (nu 0, 0.25, 0.5) and at a/b = 0.5, 1/0.5: exact (1e-12)."""
    assert kalker_coefficients(0.0, 1.0) == pytest.approx((3.40, 3.40, 1.33), abs=1e-12)
    assert kalker_coefficients(0.25, 1.0) == pytest.approx((4.12, 3.67, 1.47), abs=1e-12)
    assert kalker_coefficients(0.5, 1.0) == pytest.approx((5.20, 3.98, 1.63), abs=1e-12)
    assert kalker_coefficients(0.25, 0.5) == pytest.approx((3.62, 3.01, 0.929), abs=1e-12)
    assert kalker_coefficients(0.25, 2.0) == pytest.approx((5.10, 4.90, 2.62), abs=1e-12)


def test_kalker_coefficients_interpolate_between_rows_and_refuse_outside_the_table():
    c = kalker_coefficients(0.25, 0.95)          # halfway between rows 0.9 and 1.0
    assert c == pytest.approx(((4.01 + 4.12) / 2, (3.54 + 3.67) / 2, (1.36 + 1.47) / 2), abs=1e-12)
    lo, hi = kalker_coefficients(0.25, 1.0), kalker_coefficients(0.5, 1.0)
    mid = kalker_coefficients(0.4, 1.0)
    assert all(a < m < b for a, m, b in zip(lo, mid, hi))
    with pytest.raises(ParameterError, match="a/b"):
        kalker_coefficients(0.3, 20.0)
    with pytest.raises(ParameterError, match="Poisson"):
        kalker_coefficients(0.6, 1.0)


def test_hertz_patch_on_a_flat_wall_is_the_circle_of_a_sphere():
    """Johnson 1985 eq. 4.22 for a sphere on a flat: c = (3 F r / (4 E*))^(1/3), the patch round
    (the wall radius 1e9 m: flat to 1e-8)."""
    e_star = 30e6
    p = hertz_patch(15.0, 0.01, 1e9, e_star)
    assert p.c == pytest.approx((3 * 15.0 * 0.01 / (4 * e_star)) ** (1 / 3), rel=1e-7)
    assert p.a_axial / p.a_round == pytest.approx(1.0, abs=1e-7)
    # the load law c ~ F^(1/3), and the concave wall lengthens the patch round the pipe
    assert hertz_patch(120.0, 0.01, 0.11, e_star).c / hertz_patch(15.0, 0.01, 0.11, e_star).c == pytest.approx(2.0)
    q = hertz_patch(15.0, 0.01, 0.11, e_star)
    assert q.a_round > q.a_axial and q.c > p.c


def test_a_soft_tread_on_steel_has_twice_its_shear_modulus_and_its_poisson_ratio():
    """Kalker's pair constants: G = 2 G1 G2 / (G1 + G2) -> 2 G1 when G2 >> G1 (urethane on steel:
    within 0.02 %), nu -> nu1; E* -> E1 / (1 - nu1^2)."""
    u, s = material("urethane"), material("steel")
    g, nu, e_star = combined_elastic(u, s)
    assert g == pytest.approx(2 * u.shear_modulus, rel=2e-4)
    assert nu == pytest.approx(u.poisson_ratio, abs=1e-4)
    assert e_star == pytest.approx(u.youngs_modulus / (1 - u.poisson_ratio**2), rel=1e-3)
    assert {"urethane", "rubber", "nylon", "steel"} <= set(materials())


def test_the_derived_coefficients_are_kalkers_formulas():
    """C_y = G c^2 C22, C_x = G c^2 C11 at a/b = 1, sigma = c, C_z = (8/3) G c^4 (Lubkin's torsional
    stiffness times sigma), by hand from the patch; and the Hertz load scaling of each."""
    t = tyre_of(T3U)
    g, nu, e_star = combined_elastic(material("urethane"), material("steel"))
    c = hertz_patch(T3.normal_force, T3.wheel_radius, T3.pipe_radius, e_star).c
    c11, c22, _ = kalker_coefficients(nu, 1.0)
    assert t.lateral == pytest.approx(g * c * c * c22, rel=1e-12)
    assert t.longitudinal == pytest.approx(g * c * c * c11, rel=1e-12)
    assert t.relaxation_length == pytest.approx(c, rel=1e-12)
    assert t.spin == pytest.approx(8 / 3 * g * c**4, rel=1e-12)
    cy, cx, cz, sig, piv = t.at(8 * T3.normal_force)
    assert (cy / t.lateral, cx / t.longitudinal, cz / t.spin, sig / t.relaxation_length) == pytest.approx((4, 4, 16, 2))
    assert 0.9 < t.aspect < 1.0            # the patch is nearly round (Kalker's a/b = 1 holds to a few %)


def test_by_the_creep_criterion_a_urethane_tread_is_stable_and_a_steel_wheel_whirls():
    """docs/stability.md: the robot is stable when k / C exceeds rolling_speed_creep_threshold
    (2.35 1/m at alpha 0.3 on Table 3). The shipped urethane tread's lateral creep gives k / C of
    about 20 (stable); a steel wheel on the steel pipe about 1 (whirls)."""
    from pipesim.stability.rolling import RollingGeometry, rolling_speed_creep_threshold

    thr = rolling_speed_creep_threshold(RollingGeometry.from_params(T3), 0.3, T3.normal_force / T3.spring_stiffness)
    soft = tyre_of(T3U).lateral
    hard = tyre_of(with_overrides(T3, {"tyre_law": "creep", "wheel_material": "steel"})).lateral
    assert T3.spring_stiffness / soft > 2 * thr
    assert T3.spring_stiffness / hard < thr


def test_steady_law_is_linear_then_coulomb():
    t = tyre_of(T3U)
    f = steady_forces(t, (0.01, 0.0, 0.0), 15.0)
    assert f[0] == pytest.approx(-t.lateral * 0.01)
    f = steady_forces(t, (1.0, 1.0, 0.0), 15.0)
    assert math.hypot(f[0], f[1]) == pytest.approx(t.friction * 15.0)
    assert f[1] / f[0] == pytest.approx(t.longitudinal / t.lateral)     # along the linear force's direction


@pytest.mark.parametrize("changes, match", [
    ({"tyre_law": "soft"}, "tyre_law must be one of rigid, creep"),
    ({"tyre_law": "creep"}, "needs a wheel_material or lateral_creep, longitudinal_creep, relaxation_length"),
    ({"wheel_material": "urethane"}, "apply to tyre_law 'creep' only"),
    ({"tyre_law": "creep", "wheel_material": "cheese"}, "wheel_material must be one of .*urethane"),
    ({"tyre_law": "creep", "wheel_material": "urethane", "wall_material": "glass"}, "wall_material must be one of"),
    ({"tyre_law": "creep", "lateral_creep": 100.0, "longitudinal_creep": 100.0}, "relaxation_length > 0"),
    ({"tyre_law": "creep", "wheel_material": "urethane", "lateral_creep": -1.0}, "lateral_creep must be >= 0"),
    ({"tyre_law": "creep", "wheel_material": "urethane", "contact_patch_radius": 1e-3},
     "contact_patch_radius applies to tyre_law 'rigid'"),
])
def test_bad_tyre_keys_are_refused_by_name(changes, match):
    with pytest.raises(ParameterError, match=match):
        with_overrides(T3, changes)


def test_tyre_keys_parse_from_the_command_line_and_stay_out_of_old_run_keys():
    p = with_overrides(T3, {"tyre_law": "creep", "wheel_material": "nylon", "spin_creep_scale": "0"})
    assert (p.tyre_law, p.wheel_material, p.spin_creep_scale) == ("creep", "nylon", 0.0)
    assert tyre_of(p).spin == 0.0
    assert not set(T3.as_dict()) & {"tyre_law", "wheel_material", "lateral_creep"}   # defaults left out
    assert p.as_dict()["tyre_law"] == "creep"
    given = with_overrides(T3, {"tyre_law": "creep", "lateral_creep": 100.0, "longitudinal_creep": 120.0,
                                "relaxation_length": 1e-3})
    t = tyre_of(given)
    assert (t.lateral, t.longitudinal, t.spin, t.relaxation_length, t.hertz_scaling) == (100.0, 120.0, 0.0, 1e-3, False)


# ---- MuJoCo: the single-wheel bench -------------------------------------------------------------

@pytest.fixture(scope="module")
def bench():
    from pipesim.multibody.tyre_bench import bench_of

    return bench_of(T3U)


def _law(b, reading):
    return steady_forces(b.tyre, reading.creepages, reading.normal_force)


@pytest.mark.mujoco
@pytest.mark.parametrize("creepages", [(0.005, 0.0, 0.0), (0.02, 0.0, 0.0), (0.0, 0.01, 0.0), (0.0, 0.03, 0.0),
                                       (0.01, -0.02, 0.0)])
def test_bench_lateral_and_longitudinal_creep_give_the_laws_forces(bench, creepages):
    """Imposed creepages below half the saturation (forces 0.7-6 N against mu F_N = 22.5 N): the
    wall's force read from the carriage's dynamics equals the law within 2 % (measured 1e-10),
    and the law is linear there: the force over the creepage is C_y or C_x."""
    r = bench.roll(creepages, speed=1.0, normal_force=15.0)
    law = _law(bench, r)
    assert np.hypot(*law[:2]) < 0.5 * bench.tyre.friction * 15.0
    assert r.forces[:2] == pytest.approx(tuple(law[:2]), rel=0.02, abs=1e-6)
    assert r.normal_force == pytest.approx(15.0, rel=1e-3)
    if creepages[0]:
        assert -r.forces[0] / r.creepages[0] == pytest.approx(bench.tyre.lateral, rel=0.02)
    if creepages[1]:
        assert -r.forces[1] / r.creepages[1] == pytest.approx(bench.tyre.longitudinal, rel=0.02)


@pytest.mark.mujoco
@pytest.mark.parametrize("psi", [2.0, 10.0])
def test_bench_spin_creep_gives_the_laws_moment(bench, psi):
    """Spin creepage psi [1/m] (the wheel turning about its normal while it rolls): the moment the
    yaw servo holds equals -C_z psi within 2 % (5e-4 and 2.7e-3 N m against half the pivoting
    bound, 0.011 N m)."""
    r = bench.roll((0.0, 0.0, psi), speed=1.0, normal_force=15.0)
    assert r.creepages[2] == pytest.approx(psi, rel=1e-3)
    assert r.forces[2] == pytest.approx(-bench.tyre.spin * r.creepages[2], rel=0.02)
    assert abs(r.forces[2]) < 0.5 * bench.tyre.friction * 15.0 * bench.tyre.pivot_length


@pytest.mark.mujoco
@pytest.mark.parametrize("creepages", [(0.5, 0.0, 0.0), (0.3, 0.3, 0.0), (0.0, -0.4, 0.0)])
def test_bench_full_slip_is_coulomb(bench, creepages):
    """Creepages 5-20 times past the linear range: |(F_y, F_x)| = mu F_N within 2 %, along the
    linear law's direction."""
    r = bench.roll(creepages, speed=1.0, normal_force=15.0)
    assert math.hypot(*r.forces[:2]) == pytest.approx(bench.tyre.friction * 15.0, rel=0.02)
    law = _law(bench, r)
    assert r.forces[:2] == pytest.approx(tuple(law[:2]), rel=0.02, abs=1e-6)


@pytest.mark.mujoco
def test_bench_creep_follows_the_normal_force_as_hertz_says(bench):
    """At twice the normal force the lateral creep coefficient is 2^(2/3) times larger (within 2 %)."""
    r1 = bench.roll((0.01, 0.0, 0.0), speed=1.0, normal_force=15.0)
    r2 = bench.roll((0.01, 0.0, 0.0), speed=1.0, normal_force=30.0)
    assert (r2.forces[0] / r2.creepages[0]) / (r1.forces[0] / r1.creepages[0]) == pytest.approx(2 ** (2 / 3), rel=0.02)


@pytest.mark.mujoco
def test_bench_standing_wheel_does_not_creep_below_coulomb_and_slides_above(bench):
    """A standing wheel pushed along its axle: 5 N (below mu F_N = 22.5 N) holds, creep < 1e-3 mm/s
    (measured 2e-14 m/s: the tread is a spring, not a damper); 30 N slides."""
    held = bench.hold(5.0, normal_force=15.0)
    assert abs(held.creep_speed) < 1e-6
    assert held.callback_forces[0] == pytest.approx(-5.0, rel=1e-3)
    slid = bench.hold(30.0, normal_force=15.0, duration=0.2, window=0.05)
    assert slid.creep_speed > 1e-2


# ---- MuJoCo: the robot on tyres -----------------------------------------------------------------

@pytest.mark.mujoco
def test_the_plant_reports_the_tyre_it_uses():
    from pipesim.plants.mujoco_plant import MujocoPlant

    plant = MujocoPlant(T3U)
    d = plant.describe()["tyre"]
    assert d["law"] == "creep" and d["wheel_material"] == "urethane"
    assert d["lateral_creep_N"] == pytest.approx(tyre_of(T3U).lateral)
    assert MujocoPlant(T3).describe()["tyre"] == {"law": "rigid"}
    assert plant.model.nu == 2 + 18 and int(plant.model.geom("rotor_wheel_0_collision").condim[0]) == 1


@pytest.mark.mujoco
@pytest.mark.parametrize("params", [T3U, T1U], ids=["table3", "table1"])
@pytest.mark.parametrize("alpha", [0.0, 0.6, 0.9])
def test_holding_on_tyres_creeps_less_than_a_hundredth_of_a_millimetre_per_second(params, alpha):
    """Vertical pipe, exact holding torque, steering held: the tyre's tread holds like a spring
    (measured 0.0002-0.004 mm/s over 1-3 s, where MuJoCo's rigid friction creeps 0.12-0.83 mm/s).
    alpha 1.2 is outside: on Table 1 beyond Coulomb's limit (0.98 rad), on Table 3 the load step
    at the start overshoots the undamped tread past it (docs/tyres.md)."""
    from pipesim.study.holding import holding_creep

    r = holding_creep(params, alpha, t_end=2.0)
    assert abs(r["z_dot"]) < 1e-5, r


# ---- stability of steady screw motion on tyres: MuJoCo against the 3-D model ---------------------

#: The 3-D model has no spin moment: both without it.
T3U_NO_SPIN = with_overrides(T3U, {"spin_creep_scale": 0.0})


@pytest.mark.mujoco
@pytest.mark.slow
@pytest.mark.parametrize("omega, alpha", [
    (2.0, 0.3), (10.0, 0.3), (2.0, 0.8), (10.0, 0.8),
    pytest.param(40.0, 0.3, marks=pytest.mark.xfail(strict=True, reason=(
        "measured -17.84 against the 3-D model's -14.53 1/s (23 %): the stator's leg-spring mode, "
        "where MuJoCo's leg-normal wall planes part from the true cylinder (docs/tyres.md)"))),
    pytest.param(40.0, 0.8, marks=pytest.mark.xfail(strict=True, reason=(
        "measured -7.68 against -7.13 1/s (7.7 %), the same mode (docs/tyres.md)"))),
])
def test_whirl_exponents_on_tyres_agree_with_the_3d_model(omega, alpha):
    """Table 3, urethane tread, horizontal, zero gravity: MuJoCo's Floquet exponents (the tread's
    deflections among the states) against Kane's 3-D model with the same lateral creep C / V,
    within 5 % in the leading exponent (measured 0.4 %, 1.1 %, 3.2 %, 3.0 %). Both decay: the tread
    makes the robot stable where rigid wheels whirl. At 40 rad/s they part (xfail, strict: it fails
    the suite once it passes)."""
    from pipesim.stability.analysis import stability

    k = stability(T3U_NO_SPIN, omega, alpha, plant="kane")
    f = stability(T3U_NO_SPIN, omega, alpha, plant="mujoco")
    assert k.largest_growth < 0 and f.largest_growth < 0
    assert f.largest_growth == pytest.approx(k.largest_growth, rel=0.05)
    lead = f.rates[np.argmax(f.rates.real)]
    assert abs(lead.imag) == pytest.approx(abs(k.rates[np.argmax(k.rates.real)].imag), abs=0.05 * abs(lead))


@pytest.mark.mujoco
@pytest.mark.slow
@pytest.mark.parametrize("lateral_creep, verdict", [(3000.0, "unstable"), (300.0, "stable")])
def test_a_creep_coefficient_past_the_threshold_makes_both_whirl(lateral_creep, verdict):
    """k / C = 1 (C = 3000 N, below the creep model's 2.35 1/m threshold) whirls on both plants at
    10 rad/s, alpha 0.3 (measured: 3-D model +2.903, MuJoCo +2.886 1/s); k / C = 10 decays on both
    (-5.299 / -5.418)."""
    from pipesim.stability.analysis import stability

    p = with_overrides(T3U_NO_SPIN, {"lateral_creep": lateral_creep})
    assert stability(p, 10.0, 0.3, plant="kane").verdict == verdict
    assert stability(p, 10.0, 0.3, plant="mujoco").verdict == verdict


@pytest.mark.mujoco
@pytest.mark.slow
def test_at_high_speed_the_leg_normal_wall_is_what_separates_mujoco_from_the_3d_model():
    """Table 3, urethane, alpha 0.3, 100 rad/s: the leading mode is the stator on its leg springs
    (about 55 rad/s), lightly damped. The 3-D model (a true cylinder) gives -1.65 1/s; MuJoCo with
    its default wall planes normal to each leg -8.25, and with planes normal to the pipe wall -4.07
    (measured): the wall's geometry, not the tyre, carries most of the difference (docs/tyres.md)."""
    from pipesim.stability.analysis import stability
    from pipesim.stability.held import OperatingPoint
    from pipesim.stability.mujoco_linear import floquet

    kane = stability(T3U_NO_SPIN, 100.0, 0.3, plant="kane").largest_growth
    rate = {}
    for normal in ("leg", "pipe"):
        f = floquet(T3U_NO_SPIN, OperatingPoint(100.0, 0.3), shoot=1,
                    plant_options={"wall_normal": normal, "wall_update": "step"})
        rate[normal] = f.largest_growth()
    assert rate["leg"] < rate["pipe"] < kane < 0
    assert abs(rate["pipe"] - kane) < 0.5 * abs(rate["leg"] - kane)


@pytest.mark.mujoco
@pytest.mark.slow
def test_the_free_oscillation_loses_to_the_tyres_what_their_law_dissipates():
    """Table 3, urethane, 20 rad/s, alpha 0.6, no friction or damping, a 0.01 N m/rad steering
    spring, 2 s (the experiment that loses nearly everything to MuJoCo's soft friction). Without
    the spin moment the steering swing grows until the wheels slide and 92 % of the energy goes,
    and the tyres' forces do that work to 0.1 % (measured; bound 2 %). With the spin
    moment the tread holds the steering: 0.065 % goes, 78 % of it into the treads and the rest into
    the constraint rows (the soft normal contacts), and the balance closes to 1.1 %."""
    from pipesim.study.holding import oscillation_energy

    free = oscillation_energy(with_overrides(T3U, {"spin_creep_scale": 0.0}))
    lost = free["energy0"] - free["energy1"]
    assert free["lost"] > 0.5
    assert -free["tyre_work"] == pytest.approx(lost, rel=0.02)
    held = oscillation_energy(T3U)
    lost = held["energy0"] - held["energy1"]
    assert 0 < held["lost"] < 0.01
    assert abs(held["residual"]) < 0.02 * lost
    assert -held["tyre_work"] > 0.5 * lost


@pytest.mark.mujoco
@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.9])
def test_steady_climb_on_tyres_advances_as_the_corrected_models_creep_says(alpha):
    """Vertical, gravity on, 10 rad/s held (the held screw: MuJoCo's own speed servo), Table 3
    urethane: the climbing load makes the rotor wheels creep along their axles, and the screw
    advances less than Eq. 1 (measured 50 % of it at alpha 0.1, 82 % at 0.3, 80 % at 0.9). The
    corrected model's creep (``z_dot = R tan(a) phi' - q sec^3(a) |phi'|``) gives the plant's
    z_dot within 5 % (measured 2.9 %, 0.8 %, 4.2 %), where Eq. 1 is 18-98 % off."""
    from pipesim.dynamics.corrected import CorrectedModel
    from pipesim.stability.held import HeldScrew, OperatingPoint

    held = HeldScrew(T3U, OperatingPoint(10.0, alpha, "vertical", True))
    held.start(0.3, max_offset=math.inf)
    d, ix = held.data, held.plant.idx
    z0, t0 = float(d.qpos[ix.stator_qpos + 2]), float(d.time)
    held.advance(int(round(0.5 / held.dt)))
    z_dot = (float(d.qpos[ix.stator_qpos + 2]) - z0) / (float(d.time) - t0)
    phid = float(d.qvel[ix.rotor_dof])
    model = CorrectedModel(T3U, pipe="vertical", gravity=True)
    predicted = float(model.axial_velocity(np.array([0.0, phid, alpha, 0.0])))
    eq1 = T3.pipe_radius * math.tan(alpha) * phid
    assert z_dot == pytest.approx(predicted, rel=0.05)
    assert abs(z_dot - eq1) > 0.15 * eq1


# ---- parameter sets on tyres: a set with a base --------------------------------------------------

def test_the_shipped_tyre_sets_are_the_tables_but_for_the_wheels():
    import dataclasses

    for table in ("table1", "table3"):
        a, b = load_params(table), load_params(f"{table}_tyre")
        differ = {f.name for f in dataclasses.fields(a) if f.compare and getattr(a, f.name) != getattr(b, f.name)}
        assert differ == {"name", "description", "tyre_law", "wheel_material"}, differ
        assert tyre_of(b).wheel_material == "urethane"


def test_a_parameter_file_can_start_from_another_set(tmp_path):
    (tmp_path / "mine.toml").write_text('base = "table3"\nname = "mine"\nnormal_force = 20.0\n', encoding="utf-8")
    (tmp_path / "mine_tyre.toml").write_text('base = "mine.toml"\nname = "mine_tyre"\ntyre_law = "creep"\n'
                                             'wheel_material = "rubber"\n', encoding="utf-8")
    p = load_params(tmp_path / "mine_tyre.toml")
    assert (p.name, p.normal_force, p.wheel_material, p.leg_length) == ("mine_tyre", 20.0, "rubber", T3.leg_length)
    (tmp_path / "loop_a.toml").write_text('base = "loop_b.toml"\nname = "a"\n', encoding="utf-8")
    (tmp_path / "loop_b.toml").write_text('base = "loop_a.toml"\nname = "b"\n', encoding="utf-8")
    with pytest.raises(ParameterError, match="chain of bases"):
        load_params(tmp_path / "loop_a.toml")
    (tmp_path / "bad.toml").write_text('base = "table3"\nname = "bad"\nwheel_radiuss = 0.02\n', encoding="utf-8")
    with pytest.raises(ParameterError, match="unknown parameter.*wheel_radiuss"):
        load_params(tmp_path / "bad.toml")
    (tmp_path / "noname.toml").write_text('base = "table3"\nnormal_force = 20.0\n', encoding="utf-8")
    with pytest.raises(ParameterError, match="missing parameter name"):
        load_params(tmp_path / "noname.toml")
    (tmp_path / "badval.toml").write_text('base = "table3"\nname = "x"\nnormal_force = "lots"\n', encoding="utf-8")
    with pytest.raises(ParameterError, match="normal_force must be a number"):
        load_params(tmp_path / "badval.toml")
    (tmp_path / "nobase.toml").write_text('base = "table9"\nname = "x"\n', encoding="utf-8")
    with pytest.raises(ParameterError, match="table9"):
        load_params(tmp_path / "nobase.toml")
