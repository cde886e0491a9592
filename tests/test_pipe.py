"""The pipe description: parsing every spelling, refusals that name the key, and every plant and
model taking a :class:`Pipe` and the old spellings alike (same numbers)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from pipesim.dynamics import make_model
from pipesim.errors import ConfigError
from pipesim.params import load_params
from pipesim.pipe import Deposit, FrictionZone, Pipe, WeldBead
from pipesim.plants import make_plant

T1, T3 = load_params("table1"), load_params("table3")

DEPOSIT = {"z": 0.05, "angle": 1.2, "height": 0.003, "length": 0.01, "width": 0.3, "shape": "cap"}


# ---- spellings ----------------------------------------------------------------------------
@pytest.mark.parametrize("value, inclination", [
    ("vertical", math.pi / 2), ("horizontal", 0.0), (0.5, 0.5), (1, 1.0), ("0.25", 0.25), ("-1.0", -1.0),
    ({"inclination": "vertical"}, math.pi / 2), ({"inclination": 0.3}, 0.3), ({}, math.pi / 2),
    (np.float32(0.5), 0.5), (np.float64(-0.25), -0.25), ({"inclination": np.int64(0)}, 0.0),
])
def test_spellings_give_the_inclination(value, inclination):
    p = Pipe.parse(value)
    assert p.inclination == inclination and p.radius is None and not p.features()


def test_numpy_radius_is_a_float():
    p = Pipe.parse({"radius": np.float32(0.125)})
    assert p.radius == 0.125 and type(p.radius) is float


def test_pipe_passes_through_and_as_dict_round_trips():
    p = Pipe(inclination=0.2, radius=0.109)
    assert Pipe.parse(p) is p
    assert Pipe.parse(p.as_dict()) == p
    full = Pipe.parse({"radius_profile": [[0.0, 0.11], [0.05, 0.109]], "deposits": [DEPOSIT],
                       "weld_beads": [{"z": 0.2, "height": 0.001, "width": 0.004}],
                       "friction_zones": [{"z": 0.3, "length": 0.1, "wall_friction": 0.4}]})
    assert Pipe.parse(full.as_dict()) == full
    assert full.deposits == (Deposit(**DEPOSIT),)
    assert full.weld_beads == (WeldBead(z=0.2, height=0.001, width=0.004),)
    assert full.friction_zones == (FrictionZone(z=0.3, length=0.1, wall_friction=0.4),)
    assert full.radius_profile == ((0.0, 0.11), (0.05, 0.109))


def test_toml_file_with_the_pipe_table(tmp_path):
    f = tmp_path / "pipe.toml"
    f.write_text('[pipe]\ninclination = "horizontal"\nradius = 0.109\n'
                 '[[pipe.deposits]]\nz = 0.05\nangle = 1.2\nheight = 0.003\nlength = 0.01\nwidth = 0.3\n'
                 'shape = "box"\n')
    p = Pipe.parse(str(f))
    assert (p.inclination, p.radius) == (0.0, 0.109)
    assert p.deposits[0].shape == "box" and p.deposits[0].z == 0.05


@pytest.mark.parametrize("value, message", [
    ("sideways", r"pipe must be 'vertical', 'horizontal', an inclination in rad"),
    (True, r"pipe must be 'vertical'.*got True"),
    (2.0, r"pipe inclination must lie in \[-pi/2, pi/2\] rad, got 2.0"),
    ("nan", r"pipe inclination must be a finite number"),
    ({"inclination": "up"}, r"key 'inclination' must be 'vertical', 'horizontal' or a number of rad, got 'up'"),
    ({"inclination": [1]}, r"key 'inclination' must be .* got \[1\]"),
    ({"radius": 0.0}, r"key 'radius' must be a finite number > 0 m, got 0.0"),
    ({"radius": "wide"}, r"key 'radius' must be a finite number > 0 m, got 'wide'"),
    ({"bends": []}, r"key 'bends' is unknown; \[pipe\] keys are: inclination, radius, radius_profile"),
    ({"radius": 0.1, "radius_profile": [[0, 0.1], [1, 0.1]]}, r"give 'radius' or 'radius_profile', not both"),
    ({"radius_profile": [[0, 0.1]]}, r"radius_profile needs at least 2 points"),
    ({"radius_profile": [[0, 0.1], [0, 0.1]]}, r"radius_profile: z must increase strictly"),
    ({"radius_profile": [[0, 0.1], [1, -0.1]]}, r"radius_profile point 1: key 'radius' must be a finite number > 0"),
    ({"radius_profile": [0.1, 0.2]}, r"key 'radius_profile' must be a list of \[z, radius\] pairs"),
    ({"deposits": {"z": 1}}, r"key 'deposits' must be a list of tables"),
    ({"deposits": [dict(DEPOSIT, shape="cone")]}, r"deposits\[0\]: key 'shape' must be one of cap, box, ellipsoid"),
    ({"deposits": [dict(DEPOSIT, height=-0.001)]}, r"deposits\[0\]: key 'height' must be a finite number > 0 m"),
    ({"deposits": [{"z": 0.1}]}, r"deposits\[0\]: missing key\(s\) angle, height, length, width"),
    ({"deposits": [dict(DEPOSIT, colour="red")]}, r"deposits\[0\]: key 'colour' is unknown"),
    ({"weld_beads": [{"z": 0.1, "height": 0.001}]}, r"weld_beads\[0\]: missing key\(s\) width"),
    ({"friction_zones": [{"z": 0, "length": 1, "wall_friction": -1}]},
     r"friction_zones\[0\]: key 'wall_friction' must be >= 0"),
])
def test_refusals_name_the_key(value, message):
    with pytest.raises(ConfigError, match=message):
        Pipe.parse(value, where="--pipe")


def test_toml_file_refusals_name_the_file(tmp_path):
    with pytest.raises(ConfigError, match=r"--pipe file .*none.toml': no such file"):
        Pipe.parse(str(tmp_path / "none.toml"), where="--pipe")
    bad = tmp_path / "bad.toml"
    bad.write_text("[pipe\n")
    with pytest.raises(ConfigError, match=r"--pipe: cannot read .*bad.toml.* as TOML"):
        Pipe.parse(str(bad), where="--pipe")
    empty = tmp_path / "empty.toml"
    empty.write_text("x = 1\n")
    with pytest.raises(ConfigError, match=r"has no \[pipe\] table"):
        Pipe.parse(str(empty), where="--pipe")
    wrong = tmp_path / "wrong.toml"
    wrong.write_text("[pipe]\nradius = -1\n")
    with pytest.raises(ConfigError, match=r"--pipe \(.*wrong.toml\): key 'radius' must be a finite number > 0 m"):
        Pipe.parse(str(wrong), where="--pipe")
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00[")
    with pytest.raises(ConfigError, match=r"--pipe file .*bin.toml' is UTF-16 text; expected a UTF-8 TOML"):
        Pipe.parse(str(binary), where="--pipe")


# ---- the old spellings and a Pipe give the same numbers ---------------------------------------
X = np.array([[0.1, 3.0, 0.6, 0.2], [0.0, -1.0, -0.3, 0.5]])


@pytest.mark.parametrize("name", ["corrected", "paper"])
@pytest.mark.parametrize("old, new", [("vertical", Pipe()), (0.4, Pipe(inclination=0.4)),
                                      ("horizontal", {"inclination": "horizontal"})])
def test_models_take_a_pipe_like_its_old_spelling(name, old, new):
    a, b = make_model(name, T3, pipe=old), make_model(name, T3, pipe=new)
    np.testing.assert_array_equal(a.mass(X), b.mass(X))
    np.testing.assert_array_equal(a.bias(X), b.bias(X))
    assert a.describe() == b.describe()
    assert a.describe()["pipe"] == Pipe.parse(old).as_dict()


@pytest.mark.parametrize("plant_name", ["analytic", "mujoco"])
def test_plants_take_a_pipe_like_its_old_spelling(plant_name):
    """Same trajectory to the last bit over 20 control intervals, and the pipe in describe()."""
    runs = []
    for pipe in ("horizontal", Pipe(inclination=0.0)):
        plant = make_plant(plant_name, T1, pipe=pipe)
        plant.reset(np.array([0.0, 2.0, 0.4, 0.0]))
        for _ in range(20):
            plant.step((0.05, 0.0))
        runs.append((plant.state, plant.channels()["z"], plant.describe()))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]
    assert runs[0][2]["pipe"] == runs[1][2]["pipe"] == Pipe(inclination=0.0).as_dict()


# ---- features a plant or model may not represent -----------------------------------------------------
FEATURES = [
    ({"radius_profile": [[0.0, 0.11], [0.05, 0.11], [0.07, 0.109]]}, "a radius profile of 3 points"),
    ({"deposits": [DEPOSIT, dict(DEPOSIT, z=0.2)]}, "2 deposits"),
    ({"weld_beads": [{"z": 0.2, "height": 0.001, "width": 0.004}]}, "1 weld bead"),
    ({"friction_zones": [{"z": 0.3, "length": 0.1, "wall_friction": 0.4}]}, "1 friction zone"),
]


@pytest.mark.parametrize("table, got", FEATURES)
@pytest.mark.parametrize("model", ["corrected", "paper"])
def test_analytic_models_refuse_what_they_cannot_represent(table, got, model):
    with pytest.raises(ConfigError, match=rf"^the analytic models represent a straight pipe of one radius; got {got}$"):
        make_model(model, T3, pipe=table)
    if "radius_profile" in table or "friction_zones" in table:   # the analytic plant re-seats its model
        return                                                  # along a profile, checks zones' friction
    with pytest.raises(ConfigError, match=rf"the analytic models .* got {got}$"):
        make_plant("analytic", T3, model=model, pipe=table)


@pytest.mark.parametrize("table, got", FEATURES)
def test_mujoco_scene_represents_every_feature(table, got):
    from pipesim.multibody.mjcf import build_spec

    assert Pipe.parse(table).features() == [got]
    build_spec(T3, pipe=table).compile()


def test_every_feature_is_listed_in_the_refusal():
    pipe = Pipe.parse({"deposits": [DEPOSIT], "weld_beads": [{"z": 0.2, "height": 0.001, "width": 0.004}]})
    with pytest.raises(ConfigError, match=r"got 1 deposit and 1 weld bead$"):
        make_model("corrected", T3, pipe=pipe)


def test_refusals_of_a_pipe_file_name_the_file(tmp_path):
    f = tmp_path / "narrow.toml"
    f.write_text("[pipe]\nradius = 0.09\n")
    pipe = Pipe.parse(str(f))
    assert pipe.source == str(f) and pipe == Pipe(radius=0.09)   # the source is not part of the description
    with pytest.raises(ConfigError, match=rf"^pipe \({re.escape(str(f))}\): radius 0.09 m needs every leg compressed by 20 mm"):
        make_model("corrected", T3, pipe=pipe)
    g = tmp_path / "deposit.toml"
    g.write_text("[pipe]\n[[pipe.deposits]]\nz = 0.05\nangle = 1.2\nheight = 0.003\nlength = 0.01\nwidth = 0.3\n")
    with pytest.raises(ConfigError, match=rf"got 1 deposit in {re.escape(str(g))}$"):
        make_plant("analytic", T3, pipe=str(g))
