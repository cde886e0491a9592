"""Bad input and faults, second round: parameter sets and pipes MuJoCo cannot build, pipe features
made in Python, and the commands and entry points of stability, linearize, plan, sweep and
robustness. One line naming the argument, exit 2, no traceback; nothing silently ignored."""

from __future__ import annotations

import math

import pytest

from pipesim.cli.main import main
from pipesim.errors import ConfigError, PipesimError


def one_line_error(capsys, *needles):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, f"{n!r} not in {err!r}"
    return err


# ---- parameter sets and pipes the MuJoCo compiler refuses ----------------------------------------

def test_a_parameter_set_mujoco_cannot_compile_is_one_line(tmp_path, capsys):
    from importlib import resources

    text = (resources.files("pipesim") / "data/params/table3.toml").read_text()
    f = tmp_path / "tiny.toml"
    f.write_text(text.replace("wheel_mass = 0.012", "wheel_mass = 1e-300"))
    assert main(["run", "--params", str(f), "--plant", "mujoco", "--t-end", "0.05",
                 "--out", str(tmp_path / "r")]) == 2
    one_line_error(capsys, "MuJoCo cannot build", str(f), "mjMINVAL", "rotor_wheel_0")
    assert not (tmp_path / "r").exists()


def test_no_leg_travel_on_mujoco_is_one_line(tmp_path, capsys):
    assert main(["run", "--set", "leg_travel=0", "--plant", "mujoco", "--t-end", "0.05",
                 "--out", str(tmp_path / "r")]) == 2
    one_line_error(capsys, "leg_travel must be > 0 on the MuJoCo plant", "got 0.0")


@pytest.mark.parametrize("table, key", [
    ("[[pipe.friction_zones]]\nz = 0.2\nlength = 1e300\nwall_friction = 0.3", "length"),
    ("[[pipe.deposits]]\nz = 1e11\nangle = 0.0\nheight = 0.003\nlength = 0.02\nwidth = 0.3", "z"),
    ("[[pipe.weld_beads]]\nz = -1e20\nheight = 0.001\nwidth = 0.004", "z"),
])
def test_a_pipe_feature_beyond_mujocos_largest_coordinate_is_one_line(tmp_path, capsys, table, key):
    f = tmp_path / "far.toml"
    f.write_text("[pipe]\n" + table + "\n")
    rc = main(["run", "--plant", "mujoco", "--pipe", str(f), "--t-end", "0.05", "--out", str(tmp_path / "r")])
    assert rc == 2
    one_line_error(capsys, "far.toml", f"key {key!r} must be at most 1e+10 m")


def test_pipe_features_made_in_python_are_checked_by_name():
    from pipesim.pipe import Deposit, FrictionZone, Pipe, WeldBead

    with pytest.raises(ConfigError, match=r"Deposit: key 'z' must be a finite number"):
        Deposit(z=math.nan, angle=0.0, height=0.003, length=0.01, width=0.3)
    with pytest.raises(ConfigError, match=r"Deposit: key 'shape' must be one of"):
        Deposit(z=0.2, angle=0.0, height=0.003, length=0.01, width=0.3, shape="blob")
    with pytest.raises(ConfigError, match=r"WeldBead: key 'height' must be a finite number > 0"):
        WeldBead(z=0.2, height=-1.0, width=0.01)
    with pytest.raises(ConfigError, match=r"FrictionZone: key 'wall_friction' must be >= 0"):
        FrictionZone(z=0.2, length=0.1, wall_friction=-3.0)
    with pytest.raises(ConfigError, match=r"FrictionZone: key 'length' must be a finite number > 0"):
        FrictionZone(z=0.2, length="0.1", wall_friction=0.3)
    with pytest.raises(ConfigError, match=r"radius_profile point 1 must be \[z, radius\], got 5"):
        Pipe(radius_profile=[[0.0, 0.11], 5])
    with pytest.raises(ConfigError, match=r"radius_profile must be a list of \[z, radius\] pairs"):
        Pipe(radius_profile="ab")
    # made whole, they are the ones a file gives
    d = Deposit(z=0.2, angle=1, height=0.003, length=0.02, width=0.3)
    assert isinstance(d.angle, float) and Pipe(deposits=(d,)).deposits == (d,)
