"""Runs stop on a budget of simulated work, so where they stop and the verdicts do not depend on the machine."""

from __future__ import annotations

import time

import numpy as np
import pytest

from pipesim.runs import execute
from pipesim.study.claims import Study, evaluate_claims
from pipesim.study.scenarios import load_scenario

#: the paper-model LQR runs of the MATLAB study: LSODA on the stiff paper model, the runs whose
#: stop used to depend on the machine's speed under a wall-clock limit
RUNS = ("lqr_table2_paper", "lqr_computed_paper", "lqr_noff_paper")
#: right-hand-side evaluations: the Table 2 gains on the paper model need about 8e5 per simulated
#: second from the start, so 6e4 stops that run near 0.075 s, inside the quick horizon of 0.2 s;
#: the other two need about 2e4 for the whole 0.2 s and finish
BUDGET = 60_000
#: busy loop at every control instant [s]: doubles the cost of a paper-model interval or more
BUSY = 5e-3


class _Busy:
    """An observer that burns ``seconds`` of CPU at every control instant and counts its calls."""

    def __init__(self, seconds: float):
        self.seconds, self.calls = seconds, 0

    def __call__(self, t, plant):
        self.calls += 1
        end = time.perf_counter() + self.seconds
        while time.perf_counter() < end:
            pass


def _study(sc, observers):
    results = {rid: execute(sc.run(rid), step_budget=BUDGET, observers=observers) for rid in RUNS}
    return results, Study(results={sc.name: results}, scenarios={sc.name: sc}, quick=True)


def test_verdicts_are_the_same_on_a_fast_and_a_slowed_process():
    sc = load_scenario("matlab_study", quick=True)
    fast, fast_study = _study(sc, ())
    busy = _Busy(BUSY)
    slow, slow_study = _study(sc, (busy,))
    # the slowed process ran the busy loop at every control instant, so each of its intervals took
    # at least BUSY longer (5 ms against ~0.1-1 ms of work: several times slower); compared with the
    # slowed set's own wall time, not the fast set's, which grows with the machine's load
    assert busy.calls == sum(len(r.t) for r in slow.values())
    assert sum(r.wall_time for r in slow.values()) >= busy.calls * BUSY
    stopped = [rid for rid in RUNS if fast[rid].failure_cause == "step budget"]
    assert stopped, "the budget must stop at least one run for the test to mean anything"
    for rid in RUNS:
        a, b = fast[rid], slow[rid]
        assert (a.status, a.failure_time, a.failure_cause) == (b.status, b.failure_time, b.failure_cause)
        np.testing.assert_array_equal(a.x, b.x)     # the same run, bit for bit
        assert a.manifest["plant_work"] == b.manifest["plant_work"]
    rows_fast = [(r.key, r.values, r.verdict, r.why) for r in evaluate_claims(fast_study)]
    rows_slow = [(r.key, r.values, r.verdict, r.why) for r in evaluate_claims(slow_study)]
    assert rows_fast == rows_slow


def test_a_run_stopped_by_the_wall_time_safety_net_is_not_judged():
    from pipesim.simulate import WALL_LIMIT_CAUSE

    sc = load_scenario("matlab_study", quick=True)
    res = {rid: execute(sc.run(rid), step_budget=BUDGET) for rid in RUNS}
    stopped = execute(sc.run("lqr_table2_paper"), wall_limit=0.0)
    assert stopped.failure_cause == WALL_LIMIT_CAUSE
    study = Study(results={sc.name: dict(res, lqr_table2_paper=stopped)}, scenarios={sc.name: sc}, quick=True)
    row = next(r for r in evaluate_claims(study) if r.key == "lqr_inputs")    # judged on what was recorded
    assert row.verdict == "not checkable" and "never depends on the machine" in row.why


def test_step_budget_is_checked():
    from pipesim.errors import ConfigError

    sc = load_scenario("matlab_study", quick=True)
    with pytest.raises(ConfigError, match="step_budget must be an integer >= 1"):
        execute(sc.run("smc_corrected"), step_budget=0.5)
