"""Wall friction by zone: the MuJoCo plant's wall contacts take the coefficient of the zone under
each wheel (Python and native wall updates alike), the recorded channels show it, and a robot
climbing into a wet patch slips where and when the kinematics say its rotor wheels enter it."""

import math

import numpy as np
import pytest

from pipesim.controllers import make_controller
from pipesim.dynamics import make_model
from pipesim.errors import ConfigError
from pipesim.params import load_params
from pipesim.pipe import Pipe
from pipesim.plants.mujoco_plant import MujocoPlant
from pipesim.references import PolynomialReference
from pipesim.simulate import simulate

P = load_params("table3")
R = P.pipe_radius
W, A = 5.0, 0.4                                   # phi_dot [rad/s], alpha [rad] of the climb
ZDOT = R * math.tan(A) * W                        # Eq. 1: 0.2325 m/s
T_ENTER = 0.3                                     # the rotor wheels reach the zone's lower border then
Z_BORDER = P.ring_spacing + ZDOT * T_ENTER        # rotor ring starts at z = ring_spacing
# Coulomb need of each rotor wheel climbing steadily: W_robot / (3 F_N cos(alpha)) = 0.534
MU_NEED = P.translating_mass * P.gravity / (3 * P.normal_force * math.cos(A))
GRIP = 3 * P.normal_force * math.cos(A) / P.translating_mass   # axial grip per unit mu [m/s^2]


def _wet(mu, edge=0.0, **kw):
    zone = {"z": Z_BORDER + 0.05, "length": 0.1, "wall_friction": mu, "edge": edge, **kw}
    return {"inclination": "vertical", "friction_zones": [zone]}


def _climb(pipe, wall_update="auto", t_end=0.4, **kw):
    pl = MujocoPlant(P, pipe=pipe, check_failures=False, wall_update=wall_update, **kw)
    smc = make_controller("smc", model=make_model("corrected", P))
    return simulate(pl, smc, PolynomialReference(phi=(W, 0.0), alpha=(A,)), t_end=t_end, x0=np.array([0, W, A, 0]))


def _onset(res, level=0.005):
    k = np.nonzero(np.abs(res.channels["screw_slip"]) > level)[0]
    return res.t[k[0]] if k.size else None


@pytest.mark.parametrize("wall_update", ["native", "step"])
def test_climbing_into_a_wet_patch_slips_where_the_rotor_wheels_enter_it(wall_update):
    """mu = 0.3 from Z_BORDER up (below the 0.534 the climb needs). The kinematics put the rotor
    wheels on the border at T_ENTER (z_wheel = ring_spacing + R tan(alpha) phi_dot t); from there
    the robot falls behind at GRIP (0.534 - 0.3) = 4.3 m/s^2, so the screw slip (0.15 mm/s before)
    reaches 5 mm/s 1.2 ms later. The recorded slip passes 5 mm/s at the first control instant
    after that, within 1.5 ms (1 ms control interval, 0.5 ms physics step at which the coefficient
    switches). The recorded coefficient switches from 1.5 to 0.3 on the rotor wheels within 1.5 ms
    of T_ENTER and stays 1.5 on the stator wheels (still below)."""
    res = _climb(_wet(0.3), wall_update)
    assert res.ok
    c = res.channels
    t_on = _onset(res)
    t_pred = T_ENTER + 0.005 / (GRIP * (MU_NEED - 0.3))
    assert t_on is not None and t_on == pytest.approx(t_pred, abs=1.5e-3)
    assert np.abs(c["screw_slip"][res.t < T_ENTER - 0.01]).max() < 1e-3
    for k in range(3):
        mu = c[f"wall_friction_rotor_{k}"]
        first = res.t[np.nonzero(mu < P.wall_friction)[0][0]]
        assert first == pytest.approx(T_ENTER, abs=1.5e-3)
        assert set(np.round(mu, 12)) <= {P.wall_friction, 0.3}
        np.testing.assert_array_equal(c[f"wall_friction_stator_{k}"], P.wall_friction)
        # the recorded coefficient is the zone's at the wheel's recorded position (1 interval of lag)
        zw = c[f"wheel_z_rotor_{k}"]
        inside = (zw > Z_BORDER + 2e-4) & (zw < Z_BORDER + 0.1 - 2e-4)
        outside = (zw < Z_BORDER - 2e-4)
        assert (mu[inside] == 0.3).all() and (mu[outside] == P.wall_friction).all()
    # the robot slides back below the border, grips, climbs in again: it does not get through
    assert c["z"].max() < Z_BORDER - P.ring_spacing + 0.01


def test_python_and_native_updates_give_the_same_run_through_a_zone():
    """The same coefficients to the last bit and the same trajectory within 5 % of the slip (the
    native callback places the planes for the next step by prediction, the Python update after
    the kinematics: the same difference as without zones)."""
    a, b = _climb(_wet(0.3), "native"), _climb(_wet(0.3), "step")
    np.testing.assert_allclose(a.channels["z"], b.channels["z"], atol=2e-3)
    da, db = _onset(a), _onset(b)
    assert abs(da - db) <= 1e-3 + 1e-9          # one control interval


def test_a_patch_wet_enough_to_hold_leaves_the_climb_alone():
    """mu = 0.6 > 0.534: no slip anywhere (below 0.2 mm/s), although the coefficient recorded
    on the rotor wheels is 0.6 from T_ENTER on."""
    res = _climb(_wet(0.6))
    assert MU_NEED < 0.6
    assert np.abs(res.channels["screw_slip"]).max() < 2e-4
    assert res.channels["wall_friction_rotor_0"][-1] == 0.6


def test_an_edge_ramps_the_coefficient_and_moves_the_slip_to_where_it_falls_below_the_need():
    """edge = 5 mm: mu falls linearly from 1.5 to 0.3 over the first 5 mm inside the border; it
    crosses the climb's Coulomb need 0.534 (1.5 - 0.534) / 1.2 x 5 mm = 4.0 mm in, 17 ms after
    T_ENTER. From there the deficit grows at GRIP x (1.2 / 5 mm) x z_dot, so the slip grows as
    t^2 and reaches 5 mm/s 3.1 ms later; the recorded onset within 1.5 ms of that (as above)."""
    edge = 0.005
    res = _climb(_wet(0.3, edge=edge))
    depth = (P.wall_friction - MU_NEED) / (P.wall_friction - 0.3) * edge
    rate = GRIP * (P.wall_friction - 0.3) / edge * ZDOT           # d(deficit)/dt [m/s^3]
    t_pred = T_ENTER + depth / ZDOT + math.sqrt(2 * 0.005 / rate)
    assert _onset(res) == pytest.approx(t_pred, abs=1.5e-3)
    mu = res.channels["wall_friction_rotor_0"]
    ramp = (mu > 0.3 + 1e-9) & (mu < P.wall_friction - 1e-9)
    assert ramp.sum() >= 10     # intermediate values recorded along the ramp (~21 ms)


def test_a_zone_over_one_angle_touches_only_the_wheel_that_rolls_over_it():
    """A patch of 0.6 rad around rotor wheel 0's azimuth at T_ENTER + 50 ms (the wheels turn at
    5 rad/s: it stays on it for 0.12 s); rotor wheels 1 and 2 (2 pi / 3 away) and the stator
    wheels keep 1.5; the patch's coefficient (0.6, enough to hold) shows on rotor wheel 0 only."""
    ang = W * (T_ENTER + 0.05)
    zone = {"z": Z_BORDER + 0.05, "length": 0.1, "wall_friction": 0.6, "angle": ang, "width": 0.6}
    res = _climb({"inclination": "vertical", "friction_zones": [zone]})
    c = res.channels
    on = c["wall_friction_rotor_0"] == 0.6
    assert on.any()
    assert res.t[on][0] == pytest.approx(T_ENTER, abs=2e-3)      # inside the angle when it enters
    da = np.remainder(c["wheel_angle_rotor_0"][on] - ang + math.pi, 2 * math.pi) - math.pi
    assert np.abs(da).max() < 0.3 + 0.01
    for w in ("rotor_1", "rotor_2", "stator_0", "stator_1", "stator_2"):
        np.testing.assert_array_equal(c[f"wall_friction_{w}"], P.wall_friction)


def test_no_zone_no_friction_channels_and_the_describe_lists_the_zone():
    res = _climb({"inclination": "vertical"}, t_end=0.01)
    assert "wall_friction_rotor_0" not in res.channels
    res = _climb(_wet(0.3), t_end=0.01)
    assert res.manifest["plant"]["pipe"]["friction_zones"][0]["wall_friction"] == 0.3
    assert res.channel_units["wall_friction_rotor_0"] == "1"


@pytest.mark.parametrize("zones, message", [
    ([{"z": 0.3, "length": 0.1, "wall_friction": 0.3}, {"z": 0.35, "length": 0.1, "wall_friction": 0.5}],
     r"friction_zones\[0\] \(z = 0.3 m, length 0.1 m\) and friction_zones\[1\] \(z = 0.35 m, length 0.1 m\) "
     r"overlap: axial gap 0.05 m < 0.1 m$"),
    ([{"z": 0.3, "length": 0.1, "wall_friction": 0.3, "angle": 0.0, "width": 1.0},
      {"z": 0.35, "length": 0.1, "wall_friction": 0.5, "angle": 0.8, "width": 1.0}],
     r"overlap: axial gap 0.05 m < 0.1 m and angular gap 0.8 rad < 1 rad$"),
    ([{"z": 0.3, "length": 0.1, "wall_friction": -0.1}], r"friction_zones\[0\]: key 'wall_friction' must be >= 0"),
    ([{"z": 0.3, "length": 0.1, "wall_friction": float("nan")}],
     r"friction_zones\[0\]: key 'wall_friction' must be a finite number"),
    ([{"z": 0.3, "length": 0.0, "wall_friction": 0.3}], r"key 'length' must be a finite number > 0 m"),
    ([{"z": 0.3, "length": 0.1, "wall_friction": 0.3, "width": 7.0}],
     r"key 'width' must be at most 2 pi = 6.28319 rad \(the whole circumference\), got 7.0"),
    ([{"z": 0.3, "length": 0.1, "wall_friction": 0.3, "edge": 0.06}],
     r"key 'edge' must lie in \[0, length / 2 = 0.05\] m, got 0.06"),
    ([{"z": 0.3, "length": 0.1, "wall_friction": 0.3, "mu": 0.3}], r"key 'mu' is unknown; keys are: z, length"),
])
def test_bad_zones_are_refused_in_one_line(zones, message):
    with pytest.raises(ConfigError, match=message) as err:
        Pipe.parse({"friction_zones": zones}, where="--pipe")
    assert "\n" not in str(err.value)


def test_an_edge_longer_than_half_the_zones_arc_is_refused_with_the_robot():
    pipe = {"friction_zones": [{"z": 0.3, "length": 0.1, "wall_friction": 0.3, "width": 0.1, "edge": 0.01}]}
    with pytest.raises(ConfigError, match=r"friction_zones\[0\] edge 0.01 m is longer than half its arc "
                                          r"\(0.05 rad x 0.11 m = 0.0055 m\)$"):
        MujocoPlant(P, pipe=pipe)


def test_zone_friction_lookup():
    pipe = Pipe.parse({"friction_zones": [{"z": 0.3, "length": 0.1, "wall_friction": 0.3, "edge": 0.01},
                                          {"z": 0.5, "length": 0.1, "wall_friction": 0.1, "angle": 1.0,
                                           "width": 1.0}]})
    z = np.array([0.2, 0.25, 0.255, 0.26, 0.3, 0.5, 0.5, 0.5])
    ang = np.array([0, 0, 0, 0, 0, 1.0, 2.0, 1.0 + 2 * math.pi])
    np.testing.assert_allclose(pipe.wall_friction_at(P, z, ang), [1.5, 1.5, 0.9, 0.3, 0.3, 0.1, 1.5, 0.1])
    assert pipe.wall_friction_at(P, 0.3, 0.0) == 0.3


# ---- the analytic plant: the friction cone at every wheel against the zones ----------------------
def _both(pipe, t_end=0.4, **mujoco_options):
    from pipesim.plants import make_plant

    out = []
    for name, opts in (("analytic", {}), ("mujoco", mujoco_options)):
        smc = make_controller("smc", model=make_model("corrected", P))
        out.append(simulate(make_plant(name, P, pipe=pipe, **opts), smc, PolynomialReference(phi=(W, 0.0), alpha=(A,)),
                            t_end=t_end, x0=np.array([0, W, A, 0])))
    return out


def test_analytic_and_mujoco_agree_through_a_zone_that_holds():
    """mu = 0.6 > 0.534: both plants climb through the zone (no slip check fires). The analytic
    plant's coefficient needed at the rotor wheels is the Coulomb need W / (3 F_N cos(alpha))
    within 1e-3; both record 0.6 under the rotor wheels from T_ENTER on (within 1.5 ms); the motor
    torque agrees within 0.1 % and z within 0.5 mm (MuJoCo's soft contacts: 0.15 mm/s creep)."""
    ana, muj = _both(_wet(0.6))
    assert ana.ok and muj.ok, (ana.failure_message, muj.failure_message)
    np.testing.assert_allclose(ana.channels["friction_need_rotor"], MU_NEED, rtol=1e-3)
    for res in (ana, muj):
        mu = res.channels["wall_friction_rotor_1"]
        assert res.t[np.nonzero(mu == 0.6)[0][0]] == pytest.approx(T_ENTER, abs=1.5e-3)
        np.testing.assert_array_equal(res.channels["wall_friction_stator_2"], P.wall_friction)
    np.testing.assert_allclose(ana.u[10:, 0], muj.u[10:, 0], rtol=1e-3)
    np.testing.assert_allclose(ana.channels["z"], muj.channels["z"], atol=5e-4)


def test_analytic_plant_stops_with_slip_where_mujoco_slips():
    """mu = 0.3: the analytic plant fails with cause slip within 1 ms of T_ENTER (the first row
    whose rotor wheels are inside), naming the wheel, the zone and the numbers; MuJoCo fails
    with slip too, its screw slip passing 5 mm/s within 2.5 ms of the analytic failure."""
    ana, muj = _both(_wet(0.3))
    assert ana.failure_cause == "slip" and muj.failure_cause == "slip"
    assert ana.failure_time == pytest.approx(T_ENTER, abs=1e-3)
    assert "rotor wheel 0 needs a friction coefficient of 0.5337 to roll without slip, friction_zones[0] gives 0.3" \
        in ana.failure_message
    on = muj.t[np.nonzero(np.abs(muj.channels["screw_slip"]) > 0.005)[0][0]]
    assert on == pytest.approx(ana.failure_time, abs=2.5e-3)


def test_a_zone_under_the_stator_wheels_only():
    """A 4 cm zone the stator wheels enter at T_ENTER (the rotor ring is above it by then): they
    hold the motor's reaction, |T_m - K_f phi' - T_f| / (3 R) = 0.208 F_N. mu = 0.25 holds on both
    plants; mu = 0.15 fails the analytic plant (stator wheel, slip) within 1 ms of T_ENTER, and
    the MuJoCo stator turns: its screw slip passes 5 mm/s within 2.5 ms of that."""
    def pipe(mu):
        zs = ZDOT * T_ENTER
        return {"inclination": "vertical", "friction_zones": [{"z": zs + 0.02, "length": 0.04, "wall_friction": mu}]}

    ana, muj = _both(pipe(0.25), check_failures=False)
    assert ana.ok and np.abs(muj.channels["screw_slip"]).max() < 5e-4
    assert ana.channels["friction_need_stator"][0] == pytest.approx(0.208, abs=1e-3)
    ana, muj = _both(pipe(0.15), check_failures=False)
    assert ana.failure_cause == "slip" and "stator wheel 0 needs a friction coefficient of 0.2078" in ana.failure_message
    assert ana.failure_time == pytest.approx(T_ENTER, abs=1e-3)
    on = muj.t[np.nonzero(np.abs(muj.channels["screw_slip"]) > 0.005)[0][0]]
    assert on == pytest.approx(ana.failure_time, abs=2.5e-3)


def test_analytic_refusals_with_zones():
    from pipesim.plants import make_plant

    with pytest.raises(ConfigError, match=r"^friction zones need the corrected model \(its wall forces\), got the "
                                          r"'paper' model$"):
        make_plant("analytic", P, model="paper", pipe=_wet(0.3))
    dep = {"deposits": [{"z": 0.3, "angle": 0.0, "height": 0.002, "length": 0.02, "width": 0.2}]}
    with pytest.raises(ConfigError, match=r"^the analytic plant represents a straight pipe, a radius profile and "
                                          r"friction zones \(no wall geometry\); got 1 deposit$"):
        make_plant("analytic", P, pipe={**_wet(0.3), **dep})
    plant = make_plant("analytic", P, pipe=_wet(0.3))
    with pytest.raises(ConfigError, match=r"friction zones as single runs only"):
        plant.reset(np.zeros((2, 4)))


def test_the_shipped_wet_patch_stops_a_climb_where_its_edge_falls_below_the_need():
    """data/pipes/wet_patch.toml (0.3 from 0.25 to 0.40 m, 5 mm edges), the analytic plant at
    alpha 0.4 and 5 rad/s: the rotor ring reaches 0.25 m at (0.25 - 0.12) / z_dot = 0.559 s and the
    edge has brought the coefficient down to the need 0.534 4.0 mm further, 17 ms later; the run
    stops with slip at the first interval after that (within 1 ms)."""
    from importlib import resources

    from pipesim.plants import make_plant

    path = str(resources.files("pipesim") / "data" / "pipes" / "wet_patch.toml")
    pipe = Pipe.parse(path)
    (zone,) = pipe.friction_zones
    assert (zone.z - zone.length / 2, zone.z + zone.length / 2, zone.wall_friction, zone.edge) == \
        pytest.approx((0.25, 0.40, 0.3, 0.005))
    smc = make_controller("smc", model=make_model("corrected", P))
    res = simulate(make_plant("analytic", P, pipe=path), smc, PolynomialReference(phi=(W, 0.0), alpha=(A,)),
                   t_end=1.0, x0=np.array([0, W, A, 0]))
    depth = (P.wall_friction - MU_NEED) / (P.wall_friction - 0.3) * zone.edge
    t_pred = (0.25 + depth - P.ring_spacing) / ZDOT
    assert res.failure_cause == "slip"
    assert 0 <= res.failure_time - t_pred <= 1e-3 + 1e-9


@pytest.mark.parametrize("wall_update", ["native", "step"])
def test_a_contact_patchs_torsional_friction_follows_the_zone(wall_update):
    """With a contact patch of radius a the wall contact's torsional coefficient is (2/3) mu a:
    inside a zone, (2/3) mu_zone a, on the rotor wheels in it and not on the stator wheels below."""
    import dataclasses

    pa = dataclasses.replace(P, contact_patch_radius=0.003)
    pipe = {"inclination": "vertical", "friction_zones": [{"z": P.ring_spacing, "length": 0.02, "wall_friction": 0.4}]}
    pl = MujocoPlant(pa, pipe=pipe, wall_update=wall_update, gravity=False)
    pl.reset(np.zeros(4))
    pl.step(np.zeros(2))
    fr = pl.model.geom_friction[pl._wall_geoms]
    np.testing.assert_allclose(fr[:3], [[0.4, 2 / 3 * 0.4 * 0.003, 0.0]] * 3, rtol=1e-12)
    np.testing.assert_allclose(fr[3:], [[1.5, 2 / 3 * 1.5 * 0.003, 0.0]] * 3, rtol=1e-12)


def test_zones_are_drawn_on_the_visual_pipe_and_collide_with_nothing():
    """With the visual pipe (trimesh) each zone is a blue shell just outside the wall, on the half
    the cameras see: group 1, no collision; a zone wholly on the cut-away side is not drawn."""
    pytest.importorskip("trimesh")
    from pipesim.multibody.mjcf import ZONE_RGBA, build_model

    pipe = {"friction_zones": [{"z": 0.3, "length": 0.1, "wall_friction": 0.3},
                               {"z": 0.5, "length": 0.05, "wall_friction": 0.8, "angle": 2.4, "width": 0.5},
                               {"z": 0.7, "length": 0.05, "wall_friction": 0.8, "angle": -0.8, "width": 0.5}]}
    m = build_model(P, pipe=pipe, visual_pipe=True)
    for i in (0, 1):
        g = m.geom(f"friction_zone_{i}")
        assert (g.contype[0], g.conaffinity[0], g.group[0]) == (0, 0, 1)
        np.testing.assert_allclose(g.rgba, ZONE_RGBA)
    with pytest.raises(KeyError):
        m.geom("friction_zone_2")          # angle -0.8 rad: the cut-away half, facing the cameras
