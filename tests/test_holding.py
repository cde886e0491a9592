"""Creep while holding still, and where a free coast loses its kinetic energy (MuJoCo plant)."""

from __future__ import annotations

import numpy as np
import pytest

from pipesim.params import load_params
from pipesim.study.holding import coast_energy, holding_creep

pytestmark = pytest.mark.mujoco

T3 = load_params("table3")


@pytest.mark.parametrize("alpha", [0.0, 0.6, 1.2])
def test_holding_creeps_less_than_a_tenth_of_a_millimetre_per_second_with_impratio_1e4(alpha):
    """Vertical pipe, exact holding torque: MuJoCo's friction creeps like a viscous law whose
    coefficient is proportional to impratio, so impratio 1e4 divides the default's creep by 100
    (measured 0.0012, 0.0038, 0.037 mm/s at alpha 0, 0.6, 1.2; the bound is the requirement)."""
    r = holding_creep(T3, alpha, impratio=1e4)
    assert abs(r["z_dot"]) < 1e-4, r


def test_holding_with_the_default_impratio_creeps():
    """The same hold at the default impratio 100 slides down 3.1 mm/s at alpha 1.2 (measured), all
    of it lateral wheel slip, not the rotor turning: the measurement sees the creep it bounds."""
    r = holding_creep(T3, 1.2)
    assert r["z_dot"] < -1e-3 and abs(r["lateral"]) > 0.95 * abs(r["z_dot"]), r


def test_coast_keeps_its_energy_until_the_whirl_unloads_a_wheel():
    """Table 3, 20 rad/s, alpha 0.6, no axle friction, K_f or damping, zero gravity. While the
    whirl of steady screw motion is below 0.1 mm the kinetic energy stays within 1e-5 (measured
    3e-6, the start's settling) and the contact friction has done less than 1e-6 of it in work
    (measured 3e-8: the soft friction's creep dissipates nothing that matters); once the whirl
    has grown past 1 mm a wheel unloads (normal force 0), the wheels slide, and the energy falls
    (measured 8.9 % by 1.0 s, friction work -19 % of the start energy)."""
    r = coast_energy(T3, 20.0, 0.6, t_end=1.0, every=10)
    small = r["amplitude"] < 1e-4
    assert small.sum() >= 20
    assert np.all(1.0 - r["energy"][small] < 1e-5)
    assert np.all(r["friction_work"][small] > -1e-6)
    assert r["amplitude"].max() > 1e-3 and r["min_normal_force"].min() < 0.05 * T3.normal_force
    assert r["energy"][-1] < 0.95 and r["friction_work"][-1] < -0.1
