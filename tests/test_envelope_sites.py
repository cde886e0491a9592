"""Placing runs in the operating envelope from the shipped table (no simulation)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipesim.simulate import Result
from pipesim.study.claims import Study
from pipesim.study.envelope_sites import EnvelopeSlice, place, read_envelope
from pipesim.study.report import envelope_markdown


def _rows():
    """A 2 x 2 envelope of Table 3, vertical: growth 0.5 omega (alpha 0.3) and 1.0 omega (alpha 0.8),
    reversed 0.2 omega; the holds at 10 rad/s left the wall after 2 s (alpha 0.3: 10 e-folds) and
    0.5 s (alpha 0.8: 5 e-folds), those at 2 rad/s stayed."""
    out = []
    for alpha, k, t_fail in ((0.3, 0.5, 2.0), (0.8, 1.0, 0.5)):
        for omega in (2.0, 10.0):
            on = omega == 2.0
            out.append({"params": "table3", "pipe": "vertical", "inclination": math.pi / 2, "omega": omega,
                        "alpha": alpha, "t_end": 5.0, "on_wall": on, "failure_time": math.nan if on else t_fail,
                        "cause": "" if on else "unstable", "growth_creep": k * omega, "growth_rolling": k * omega,
                        "growth_rolling_reverse": 0.2 * omega})
    return out


def test_growth_is_interpolated_in_speed_and_alpha_and_reversed_for_a_backward_rotor():
    sl = EnvelopeSlice.from_rows(_rows(), "table3", 1.5)
    assert sl.pipe == "vertical"
    g = sl.growth_along([6.0, 6.0, 1.0, 20.0, -6.0], [0.3, 0.55, 0.3, 0.8, 0.3])
    assert g == pytest.approx([3.0, 4.5, 0.5, 20.0, 1.2])
    assert sl.budget(0.3, 0.3) == pytest.approx(10.0)       # 5 1/s x 2 s
    assert sl.budget(0.2, 0.9) == pytest.approx(5.0)        # alpha 0.8: 10 1/s x 0.5 s
    assert sl.hold_at(7.0, 0.35) == (10.0, 0.3, False, 2.0)
    assert sl.hold_at(1.5, 0.8) == (2.0, 0.8, True, 5.0)


def test_a_path_collects_int_s_dt_e_folds_against_the_budget():
    t = np.linspace(0.0, 2.0, 201)
    inside = place(_rows(), "table3", math.pi / 2, t, np.full_like(t, 2.0), np.full_like(t, 0.3))
    assert inside["efolds"] == pytest.approx(2.0) and inside["inside"] and inside["margin"] == pytest.approx(8.0)
    out = place(_rows(), "table3", math.pi / 2, t, np.full_like(t, 10.0), np.full_like(t, 0.8))
    assert out["efolds"] == pytest.approx(20.0) and not out["inside"] and out["margin"] == pytest.approx(-15.0)


def _mujoco_run(omega: float, alpha: float, plant: str = "mujoco") -> Result:
    t = np.linspace(0.0, 2.0, 201)
    x = np.column_stack([omega * t, np.full_like(t, omega), np.full_like(t, alpha), np.zeros_like(t)])
    return Result(t=t, x=x, u=np.zeros((t.size, 2)), ref=np.full((t.size, 6), np.nan),
                  channels={"z": np.zeros_like(t), "stator_offset": np.linspace(0, 1e-4, t.size)},
                  manifest={"plant": {"plant": plant}, "run": {"params": "table3",
                                                               "pipe": {"inclination": math.pi / 2}}})


def test_the_report_places_each_mujoco_run_from_the_table_and_simulates_nothing(monkeypatch):
    import pipesim.plants
    import pipesim.simulate

    def forbidden(*a, **k):
        raise AssertionError("the envelope section tried to simulate")

    monkeypatch.setattr(pipesim.simulate, "simulate", forbidden)
    monkeypatch.setattr(pipesim.plants, "make_plant", forbidden)
    import dataclasses

    stopped = dataclasses.replace(_mujoco_run(10.0, 0.8), status="failed", failure_time=2.0, failure_cause="unstable")
    st = Study(results={"adams_study": {"slow": _mujoco_run(2.0, 0.3), "fast": _mujoco_run(10.0, 0.8),
                                        "analytic": _mujoco_run(10.0, 0.8, plant="analytic"), "stopped": stopped}},
               scenarios={})
    md = envelope_markdown(st, _rows())
    lines = [ln for ln in md.splitlines() if ln.startswith("| adams_study")]
    assert len(lines) == 3                                   # the analytic run is not placed
    slow, fast, failed = lines
    assert "| 2 (failed: unstable) |" in failed
    assert "| slow |" in slow and "inside, margin 8.0 e-folds" in slow and "2 rad/s, 0.3: on the wall" in slow
    assert "| fast |" in fast and "outside, by 15.0 e-folds" in fast and "left at 0.50 s" in fast
    assert "| 100 |" in slow                                 # the recorded stator offset, in um
    assert "| 2 |" in slow and "| 0.30 to 0.30 |" in slow     # recorded horizon, alpha range


def test_the_shipped_table_covers_both_tables_three_pipes_and_the_grid():
    rows = read_envelope()
    assert {r["params"] for r in rows} == {"table1", "table3"}
    assert {r["pipe"] for r in rows} == {"horizontal", "30 deg", "vertical"}
    assert len(rows) == 2 * 3 * 10 * 8
    # every hold that left the wall did so through the whirl (cause "unstable"), none as a bare
    # "lost_wall" or a divergence; the exceptions are the screw slips at the friction limit of
    # Table 3 climbing at alpha 1.2 from 30 rad/s (docs/envelope.md)
    others = sorted((r["params"], r["pipe"], r["omega"], r["alpha"], r["cause"]) for r in rows
                    if r["cause"] not in ("", "unstable"))
    assert others == [("table3", "vertical", 30.0, 1.2, "slip"), ("table3", "vertical", 40.0, 1.2, "slip")]


def test_the_packaged_table_is_the_one_in_docs():
    from importlib import resources
    from pathlib import Path

    docs = Path(__file__).resolve().parent.parent / "docs" / "envelope.csv"
    assert (resources.files("pipesim") / "data" / "envelope.csv").read_bytes() == docs.read_bytes()
