"""Operating envelope of the MuJoCo plant (Table 3, 5 s holds, gravity on)."""

from __future__ import annotations

import pytest

from pipesim.params import load_params
from pipesim.study.envelope import envelope_point

pytestmark = pytest.mark.mujoco

T3 = load_params("table3")


def test_a_steady_hold_inside_the_envelope_stays_on_the_wall_for_5_s():
    """Vertical pipe, 2 rad/s, alpha 0.3: on the axis gravity does not seed the whirl, which grows
    at 0.78 1/s from ~1e-12 m and needs far more than 5 s to unload a wheel; the plant runs the
    whole hold and its z follows the corrected model to 1 % RMS (the agreement tests' standard;
    measured 0.22 %, phi_dot 0.009 %)."""
    r = envelope_point(T3, 2.0, 0.3, "vertical", creep_prediction=False)
    assert r["on_wall"], r["message"]
    assert r["z_rrms"] < 0.01 and r["phi_dot_rrms"] < 0.01


def test_a_hold_outside_the_envelope_ends_unstable_at_the_whirls_growth():
    """Vertical pipe, 10 rad/s, alpha 0.8: the whirl (rolling model 10.4 1/s) unloads a wheel at
    1.07 s (measured 1.069 s; an independent check of the plant had found 1.07 s). Cause
    "unstable", growth fitted in the run within 5 % of the rolling model's (measured 10.13)."""
    r = envelope_point(T3, 10.0, 0.8, "vertical", creep_prediction=False)
    assert r["cause"] == "unstable", r["message"]
    assert 0.9 < r["failure_time"] < 1.3
    assert r["growth_measured"] == pytest.approx(r["growth_rolling"], rel=0.05)


def _shipped(params: str, pipe: str, omega: float, alpha: float) -> dict:
    from pipesim.study.envelope_sites import read_envelope

    return next(r for r in read_envelope() if r["params"] == params and r["pipe"] == pipe and r["omega"] == omega
                and r["alpha"] == alpha)


@pytest.mark.parametrize("params, pipe, omega, alpha", [
    ("table1", "30 deg", 1.0, 0.3),        # inside: on the wall for 5 s
    ("table3", "horizontal", 10.0, 0.3),   # outside: the whirl unloads a wheel at 0.6 s
    ("table3", "horizontal", 40.0, 1.2),   # outside at 33 ms, still through the whirl (not a slip, not lost_wall)
    ("table3", "vertical", 40.0, 1.2),     # outside by another cause: a screw slip at 13 ms (friction limit)
])
def test_shipped_envelope_points_are_what_the_plant_does(params, pipe, omega, alpha):
    """Three rows of the shipped table re-simulated: the same outcome, failure time to one control
    interval (1 ms), measured growth and agreement to 0.1 % (the table prints 6 digits)."""
    import math

    want = _shipped(params, pipe, omega, alpha)
    got = envelope_point(load_params(params), omega, alpha, {"30 deg": math.pi / 6}.get(pipe, pipe),
                         prediction={k: want[k] for k in ("growth_rolling", "growth_creep", "growth_rolling_reverse")})
    assert got["pipe"] == pipe
    assert (got["on_wall"], got["cause"]) == (want["on_wall"], want["cause"]), got["message"]
    if want["on_wall"]:
        assert got["z_rrms"] == pytest.approx(want["z_rrms"], rel=1e-3)
        assert got["phi_dot_rrms"] == pytest.approx(want["phi_dot_rrms"], rel=1e-3)
    else:
        assert got["failure_time"] == pytest.approx(want["failure_time"], abs=1e-3)
        if want["cause"] == "unstable":
            assert got["growth_measured"] == pytest.approx(want["growth_measured"], rel=1e-3)
