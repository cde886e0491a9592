"""The MuJoCo plant in pipes with a radius profile, deposits and weld beads."""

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
# a 4 mm reducer over 0.1 m starting 0.2 m up (cone slope 0.04)
REDUCER = {"inclination": "vertical", "radius_profile": [[0.0, R], [0.2, R], [0.3, R - 0.004], [3.0, R - 0.004]]}


def _spring_force(rho):
    return P.normal_force + P.spring_stiffness * (R - rho)


@pytest.mark.parametrize("tilt", [True, False])
def test_reducer_normal_force_follows_the_spring_python_and_native_agree(tilt):
    """Robot held still at several places in the reducer: each wheel's F_N within 5 % of
    F_N0 + k (R - rho(z_wheel)) (the contact stiffness, ~3e5 N/m in series with k = 3000 N/m,
    takes ~1 %), and the Python and native wall updates give the same forces (1e-6 relative:
    the same planes, up to rounding)."""
    plants = [MujocoPlant(P, pipe=REDUCER, wall_update=m, gravity=False, wall_tilt=tilt) for m in ("step", "native")]
    for z0 in (0.05, 0.1, 0.15, 0.25):
        forces = []
        for pl in plants:
            pl.reset(np.zeros(4), z0=z0)
            pl.step(np.zeros(2))
            forces.append(pl.normal_forces())
        np.testing.assert_allclose(forces[0], forces[1], rtol=1e-6)
        pred = _spring_force(np.array([Pipe.parse(REDUCER).radius_at(P, z0 + P.ring_spacing)] * 3
                                      + [Pipe.parse(REDUCER).radius_at(P, z0)] * 3))
        np.testing.assert_allclose(forces[0], pred, rtol=0.05)


def test_climbing_through_a_reducer_legs_follow_the_profile():
    """SMC climbing at 5 rad/s, alpha 0.4 through the reducer (planes at the local radius, not
    tilted: the tilted cone steers the sphere wheels, see MujocoPlant(wall_tilt=...)): every
    rotor wheel's F_N within 5 % of the spring's prediction at its recorded axial position."""
    pl = MujocoPlant(P, pipe=REDUCER, wall_tilt=False)
    smc = make_controller("smc", model=make_model("corrected", P))
    res = simulate(pl, smc, PolynomialReference(phi=(5.0, 0.0), alpha=(0.4,)), t_end=1.0,
                   x0=np.array([0.0, 5.0, 0.4, 0.0]))
    assert res.ok, res.failure_message
    pipe = Pipe.parse(REDUCER)
    c = res.channels
    zw = c["wheel_z_rotor_0"]
    assert zw[-1] > 0.32   # through the whole transition
    for k in range(3):
        pred = _spring_force(pipe.radius_at(P, c[f"wheel_z_rotor_{k}"]))
        np.testing.assert_allclose(c[f"normal_force_rotor_{k}"][5:], pred[5:], rtol=0.05)
    assert c["normal_force_rotor_0"][-1] > 1.7 * P.normal_force   # the legs did work: 15 -> 27 N


def test_deposit_contact_where_and_when_the_kinematics_say():
    """A spherical cap (footprint 40 mm, 1 mm high: part of a sphere of radius Rs sunk into the
    wall) centred on rotor wheel 0's planned screw path at t = 0.3 s. The kinematics: the wheel
    (a sphere of radius r whose centre lies r inside the wall, on the recorded wheel path) first
    touches the cap when the distance of the two centres falls to r + Rs. MuJoCo's first contact
    force must come within 2 ms of that instant (1 ms of sensor lag and interval, 1 ms for the
    wheel's 0.05 mm sink into the soft wall plane: about 1 mm of path at this grazing angle).
    Wheel 0 is the first to touch, and only deposit 1."""
    w, a, h, length = 5.0, 0.4, 0.001, 0.04
    t_c = 0.3
    zd, ad = P.ring_spacing + R * math.tan(a) * w * t_c, w * t_c
    pipe = {"inclination": "vertical",
            "deposits": [{"z": 0.8, "angle": 0.0, "height": 0.001, "length": 0.01, "width": 0.1},   # off every path
                         {"z": zd, "angle": ad, "height": h, "length": length, "width": length / R}]}
    pl = MujocoPlant(P, pipe=pipe, check_failures=False)
    smc = make_controller("smc", model=make_model("corrected", P))
    res = simulate(pl, smc, PolynomialReference(phi=(w, 0.0), alpha=(a,)), t_end=0.29, x0=np.array([0, w, a, 0]))
    c = res.channels
    f = c["obstacle_force_rotor_0"]
    hit = np.nonzero(f > 0)[0]
    assert hit.size
    rs = ((0.5 * length) ** 2 + h * h) / (2 * h)
    r = P.wheel_radius
    cap = np.array([(R - h + rs) * math.cos(ad), (R - h + rs) * math.sin(ad), zd])
    ang, zw = c["wheel_angle_rotor_0"], c["wheel_z_rotor_0"]
    wheel = np.stack([(R - r) * np.cos(ang), (R - r) * np.sin(ang), zw], axis=1)
    reach = np.nonzero(np.linalg.norm(wheel - cap, axis=1) <= r + rs)[0]
    assert reach.size
    assert res.t[hit[0]] == pytest.approx(res.t[reach[0]], abs=2e-3)
    assert set(c["deposit_rotor_0"][hit]) == {1.0}
    assert (c["deposit_rotor_0"][f == 0] == -1).all()
    # (after 5 ms on the cap the bump has steered the wheels off: SMC's T_s cannot hold Table 3's
    # 2e-6 kg m^2 steering against the contact's lever on the steering axis; later contacts differ)
    first = slice(0, hit[0] + 5)
    for wn in ("rotor_1", "rotor_2", "stator_0", "stator_1", "stator_2"):
        assert not (c[f"obstacle_force_{wn}"][first] > 0).any()
    # the leg gives way: compression rises above its rest value while on the cap
    assert c["leg_compression_rotor_0"][hit].max() > c["leg_compression_rotor_0"][0] + 3e-4
    # the events: this contact (wheel, deposit, peak force) and the climb onto the cap, whose
    # footprint the flat cap's first contact already has the wheel centre over
    ev = res.manifest["events"]
    dc = [e for e in ev if e["kind"] == "deposit_contact" and e["wheel"] == "rotor_0"]
    assert dc[0]["deposit"] == 1 and dc[0]["t"] == res.t[hit[0]] and dc[0]["peak_force"] == pytest.approx(f[hit].max())
    assert any(e["kind"] == "climb" and e["wheel"] == "rotor_0" and e["deposit"] == 1 for e in ev)


def test_weld_bead_is_hit_by_every_wheel_ring():
    """A weld bead ring at z = 0.2: the rotor wheels (at z = 0.12 + z) reach it first."""
    pipe = {"inclination": "vertical", "weld_beads": [{"z": 0.2, "height": 0.0005, "width": 0.01}]}
    pl = MujocoPlant(P, pipe=pipe, check_failures=False)
    pl.reset(np.zeros(4), z0=0.2 - P.ring_spacing - 0.001)   # rotor wheels 1 mm before the bead centre
    pl.step(np.zeros(2))
    assert (pl.channels()["obstacle_force_rotor_0"] > 0)
    assert pl.channels()["bead_rotor_0"] == 0.0 and pl.channels()["deposit_rotor_0"] == -1.0


def test_bad_pipes_are_refused_with_the_numbers():
    tall = {"deposits": [{"z": 0.3, "angle": 0.0, "height": 0.02, "length": 0.02, "width": 0.2}]}
    with pytest.raises(ConfigError, match=r"deposits\[0\] at z = 0.3 m is 20 mm high.*10 mm of travel"):
        MujocoPlant(P, pipe=tall)
    overlap = {"deposits": [{"z": 0.3, "angle": 0.0, "height": 0.002, "length": 0.02, "width": 0.2},
                            {"z": 0.31, "angle": 0.1, "height": 0.002, "length": 0.02, "width": 0.2}]}
    with pytest.raises(ConfigError, match=r"deposits\[0\].*deposits\[1\].*overlap"):
        MujocoPlant(P, pipe=overlap)
    narrow = {"radius_profile": [[0.0, R], [0.1, R - 0.02]]}
    with pytest.raises(ConfigError, match=r"radius_profile point 1 .*beyond the leg travel"):
        MujocoPlant(P, pipe=narrow)


def test_leg_travel_is_the_slide_joint_range():
    pl = MujocoPlant(P, pipe="vertical")
    m = pl.model
    for kind in ("rotor", "stator"):
        for k in range(3):
            j = m.joint(f"{kind}_leg_{k}_slide")
            assert j.limited[0] == 1
            np.testing.assert_allclose(j.range, [-P.leg_travel, P.leg_travel])


def test_events_and_stop_on_deposit_contact():
    """The run stops (status ok) at the end of the first interval with a deposit contact; the
    manifest lists it as an event with the wheel, the deposit's index in the file and a peak
    force; an unknown kind or a kind the pipe cannot produce is refused."""
    w, a = 5.0, 0.4
    t_c = 0.3
    zd, ad = P.ring_spacing + R * math.tan(a) * w * t_c, w * t_c
    pipe = {"inclination": "vertical",
            "deposits": [{"z": 0.8, "angle": 0.0, "height": 0.001, "length": 0.01, "width": 0.1},
                         {"z": zd, "angle": ad, "height": 0.002, "length": 0.02, "width": 0.02 / R}]}
    pl = MujocoPlant(P, pipe=pipe, stop_on=["deposit_contact"])
    smc = make_controller("smc", model=make_model("corrected", P))
    res = simulate(pl, smc, PolynomialReference(phi=(w, 0.0), alpha=(a,)), t_end=0.5, x0=np.array([0, w, a, 0]))
    assert res.ok and res.t[-1] < t_c
    assert res.manifest["stopped_on"]["kind"] == "deposit_contact"
    ev = [e for e in res.manifest["events"] if e["kind"] == "deposit_contact"]
    assert len(ev) == 1 and ev[0]["wheel"] == "rotor_0" and ev[0]["deposit"] == 1 and ev[0]["peak_force"] > 0
    assert ev[0]["t"] == pytest.approx(res.t[-1])
    with pytest.raises(ConfigError, match=r"stop_on=.*among deposit_contact, bead_contact, leg_travel, stuck, "
                                          r"got 'slip'"):
        MujocoPlant(P, pipe=pipe, stop_on=["slip"])
    with pytest.raises(ConfigError, match=r"the pipe has no weld beads"):
        MujocoPlant(P, pipe=pipe, stop_on="bead_contact")


def test_leg_travel_reached_and_reported():
    """Legs compressed 9 mm by a narrow pipe (travel 10 mm) and a 0.95 mm cap on rotor wheel 0's
    path (below the 1 mm left, so the pipe is accepted): climbing it drives that leg's slide to
    within 0.1 mm of its limit (the limit is reached: the wheel also sinks ~0.05 mm into the soft
    wall). The run reports leg_travel for rotor_0 while it is on the cap, and
    stop_on="leg_travel" ends it there with status ok."""
    w, a, t_c = 5.0, 0.4, 0.3
    rho = R - 0.009
    zd, ad = P.ring_spacing + rho * math.tan(a) * w * t_c, w * t_c
    pipe = {"inclination": "vertical", "radius": rho,
            "deposits": [{"z": zd, "angle": ad, "height": 0.00095, "length": 0.02, "width": 0.02 / rho}]}
    pl = MujocoPlant(P, pipe=pipe, stop_on="leg_travel", check_failures=False)
    smc = make_controller("smc", model=make_model("corrected", pl.seated))
    res = simulate(pl, smc, PolynomialReference(phi=(w, 0.0), alpha=(a,)), t_end=0.5, x0=np.array([0.0, w, a, 0.0]))
    assert res.ok, res.failure_message
    assert res.manifest["stopped_on"]["kind"] == "leg_travel"
    ev = [e for e in res.manifest["events"] if e["kind"] == "leg_travel"]
    assert ev and ev[0]["wheel"] == "rotor_0", res.manifest["events"]
    assert ev[0]["t"] == pytest.approx(res.t[-1])
    assert res.channels["obstacle_force_rotor_0"][-1] > 0


def test_analytic_plant_follows_the_radius_profile_and_refuses_deposits():
    """The corrected analytic plant seated at the rotor ring's local radius, through the same
    reducer and loop as the MuJoCo climb: its motor torque follows MuJoCo's within 2 % along the
    way (the quasi-static seating leaves out the cone's axial push and the legs' motion; the
    torque rises 15 % from its start, so a model that ignored the profile would fail); z
    within 1 %. Deposits are refused, naming them."""
    from pipesim.plants import make_plant

    smc = make_controller("smc", model=make_model("corrected", P))
    ref = PolynomialReference(phi=(5.0, 0.0), alpha=(0.4,))
    x0 = np.array([0.0, 5.0, 0.4, 0.0])
    res_a = simulate(make_plant("analytic", P, pipe=REDUCER), smc, ref, t_end=1.0, x0=x0)
    res_m = simulate(MujocoPlant(P, pipe=REDUCER, wall_tilt=False), smc, ref, t_end=1.0, x0=x0)
    assert res_a.ok and res_m.ok
    tm_a, tm_m = res_a.u[10:, 0], res_m.u[10:, 0]
    assert tm_a[-1] > 1.1 * tm_a[0]
    np.testing.assert_allclose(tm_a, tm_m, rtol=0.02)
    np.testing.assert_allclose(res_a.channels["z"][-1], res_m.channels["z"][-1], rtol=0.01)
    dep = {"deposits": [{"z": 0.3, "angle": 0.0, "height": 0.002, "length": 0.02, "width": 0.2}]}
    with pytest.raises(ConfigError, match=r"^the analytic models represent a straight pipe of one radius; got 1 deposit$"):
        make_plant("analytic", P, pipe=dep)
    with pytest.raises(ConfigError, match=r"^the analytic plant represents a straight pipe, a radius profile and "
                                          r"friction zones \(no wall geometry\); got 1 deposit$"):
        make_plant("analytic", P, pipe={**REDUCER, **dep})


def test_a_deposit_on_a_stator_line_blocks_the_robot_stuck_is_reported():
    """An 8 mm box across stator wheel 0's line (angle 0) 3 cm ahead: steering cannot avoid it,
    the straight stator wheel runs into its face and stops there; with T_m limited to 2 N m
    (the actuator's limit) the robot is stuck: |z_dot| < 1 mm/s for 0.5 s with T_m at its limit."""
    pipe = {"inclination": "vertical",
            "deposits": [{"z": 0.04, "angle": 0.0, "height": 0.008, "length": 0.02, "width": 0.4, "shape": "box"}]}
    pl = MujocoPlant(P, pipe=pipe, actuator_limits=(2.0, 0.05), check_failures=False)
    smc = make_controller("smc", model=make_model("corrected", P))
    res = simulate(pl, smc, PolynomialReference(phi=(5.0, 0.0), alpha=(0.4,)), t_end=1.0, x0=np.array([0, 5.0, 0.4, 0]))
    ev = res.manifest["events"]
    dc = [e for e in ev if e["kind"] == "deposit_contact"]
    assert [(e["wheel"], e["deposit"]) for e in dc] == [("stator_0", 0)]
    stuck = [e for e in ev if e["kind"] == "stuck"]
    assert len(stuck) == 1 and stuck[0]["wheel"] is None and stuck[0]["t_end"] - stuck[0]["t"] >= 0.5
    assert stuck[0]["t"] >= dc[0]["t"]
    assert not any(e["kind"] == "climb" for e in ev)
    assert res.channels["z"][-1] < 0.04 - 0.01   # held at the box's near face


def test_transition_rounds_the_profile_corners():
    """transition = 0.04 m: each corner becomes a parabola tangent to both segments (8 chords):
    at the corner the radius is r_i + (s1 - s0) h / 4 (h = half the transition), the slope changes
    by at most |s1 - s0| / 8 from chord to chord, and the ends of the rounding meet the straight
    segments. A transition longer than a neighbouring segment is refused."""
    pipe = Pipe.parse({**REDUCER, "transition": 0.04})
    zs, rs = pipe.radius_profile_table(P)
    h, s1 = 0.02, -0.04
    assert pipe.radius_at(P, 0.2) == pytest.approx(R + s1 * h / 4, abs=1e-12)
    assert pipe.radius_at(P, 0.2 - h) == pytest.approx(R) and pipe.radius_at(P, 0.2 + h) == pytest.approx(R + s1 * h)
    slopes = np.diff(rs) / np.diff(zs)
    assert np.abs(np.diff(slopes)).max() <= abs(s1) / 8 + 1e-12
    assert Pipe.parse(pipe.as_dict()) == pipe
    with pytest.raises(ConfigError, match=r"transition 0.5 m is longer than a segment next to radius_profile point 1"):
        Pipe.parse({**REDUCER, "transition": 0.5})


def _held_climb(stop_on=(), torque_limits=(1.2, 1.0), t_end=1.0, plant="mujoco", **kw):
    """Table 3 climbing at 5 rad/s, alpha 0.4 (T_m 1.43 N m needed) with T_m limited to 1.2 N m."""
    from pipesim.plants import make_plant

    pl = (MujocoPlant(P, check_failures=False, stop_on=list(stop_on), **kw) if plant == "mujoco"
          else make_plant("analytic", P))
    smc = make_controller("smc", model=make_model("corrected", P))
    return simulate(pl, smc, PolynomialReference(phi=(5.0, 0.0), alpha=(0.4,)), t_end=t_end,
                    x0=np.array([0.0, 5.0, 0.4, 0.0]), torque_limits=torque_limits)


def test_stuck_when_the_motor_limit_is_below_what_the_climb_needs():
    """T_m limited (the run's torque_limits) to 1.2 N m, below the 1.43 N m the climb needs
    (gravity's 1.03 N m through the screw, Eq. 13's axle friction 0.35 N m, damping) and above
    the 0.68 N m below which gravity would turn the rotor back against that friction: the robot
    slows down and the rotor's dry friction holds it. The corrected model under the same limit
    puts |z_dot| below 1 mm/s at t_a (0.136 s); the stuck event starts within 2 ms of it (the
    two plants' z_dot differ by 0.2 mm/s while decelerating at 1.9 m/s^2, and rows are 1 ms
    apart) and lasts to the end, with the limit recorded; the summary has the time stuck."""
    ana = _held_climb(plant="analytic")
    t_a = ana.t[np.nonzero(np.abs(ana.channels["z_dot"]) < 1e-3)[0][0]]
    res = _held_climb()
    assert res.ok
    stuck = [e for e in res.manifest["events"] if e["kind"] == "stuck"]
    assert len(stuck) == 1 and stuck[0]["torque_limit"] == 1.2 and stuck[0]["t_end"] == res.t[-1]
    assert stuck[0]["t"] == pytest.approx(t_a, abs=2e-3)
    assert res.summary()["stuck_time"] == pytest.approx(res.t[-1] - stuck[0]["t"])
    assert res.summary()["events_stuck"] == 1
    assert res.manifest["plant"]["stuck"] == {"speed": 1e-3, "time": 0.5, "torque_limit": 1.2}
    # the actuator's own limit instead of the run's: the same event
    act = _held_climb(torque_limits=None, actuator_limits=(1.2, 0.05))
    st = [e for e in act.manifest["events"] if e["kind"] == "stuck"]
    assert len(st) == 1 and st[0]["t"] == pytest.approx(stuck[0]["t"], abs=1e-3)
    # no limit, no stuck: the same controller climbs
    free = _held_climb(torque_limits=None, t_end=0.3)
    assert not [e for e in free.manifest["events"] if e["kind"] == "stuck"]


def test_stop_on_stuck_and_its_thresholds():
    """stop_on stuck ends the run (status ok) at the end of the interval whose row completes
    stuck_time, and the event is in the manifest; stuck_time = 0.2 s stops 0.3 s earlier; a
    stuck_speed below the held robot's creep (MuJoCo's soft friction lets it sink at 0.09 mm/s)
    never fires; stop_on stuck without any T_m limit is refused when the run starts."""
    res = _held_climb(stop_on=["stuck"])
    assert res.ok and res.manifest["stopped_on"]["kind"] == "stuck"
    ev = [e for e in res.manifest["events"] if e["kind"] == "stuck"]
    assert len(ev) == 1
    assert res.t[-1] == pytest.approx(ev[0]["t"] + 0.5 + 1e-3, abs=1e-9)
    short = _held_climb(stop_on=["stuck"], stuck_time=0.2)
    assert short.t[-1] == pytest.approx(ev[0]["t"] + 0.2 + 1e-3, abs=1e-9)
    creep = _held_climb(stuck_speed=1e-5)
    assert 1e-5 < np.abs(creep.channels["z_dot"][-100:]).min()
    assert not [e for e in creep.manifest["events"] if e["kind"] == "stuck"]
    with pytest.raises(ConfigError, match=r"stop_on=\['stuck'\]\) needs a T_m limit .*got neither"):
        _held_climb(stop_on=["stuck"], torque_limits=None)
