"""Python API misuse: every call below is wrong in one argument and must raise a ConfigError or
ParameterError (both PipesimError) whose one-line message names the argument, what was expected
and what was found. Numpy scalars and float32 arrays are accepted wherever Python numbers are.

The table is the audit: each row is (call, exception type, words the message must contain).
"""

from __future__ import annotations

import numpy as np
import pytest

from pipesim.controllers import FeedbackLinearization, OpenLoopReplay, SlidingModeController, make_controller
from pipesim.dynamics import make_model
from pipesim.dynamics.corrected import CorrectedModel
from pipesim.errors import ConfigError, ParameterError, PipesimError
from pipesim.params import load_params, with_overrides
from pipesim.plants import AnalyticPlant, make_plant
from pipesim.references import PolynomialReference, SplineReference, make_reference
from pipesim.simulate import simulate, simulate_batch

P = load_params("table1")
M = make_model("corrected", P)
REF = make_reference("eq50")


def plant():
    return make_plant("analytic", P, control_dt=1e-3)


def smc():
    return make_controller("smc", model=M)


class NoDescribe:
    """Has what the loop calls, not what the manifest needs: refused before the run, not after it."""

    def reset(self):
        pass

    def call_scalar(self, t, x, r):
        return 0.0, 0.0


def sim(**kw):
    kw.setdefault("t_end", 0.01)
    return simulate(plant(), smc(), kw.pop("reference", REF), **kw)


def mujoco_plant_class():
    from pipesim.plants.mujoco_plant import MujocoPlant

    return MujocoPlant


def mujoco_plant(**kw):
    return mujoco_plant_class()(P, **kw)


MISUSE = [
    # simulate
    ("simulate reference as a name", lambda: sim(reference="eq61"), ConfigError,
     ["simulate(reference=...)", "a Reference or None", "make_reference('eq61')", "'eq61' (str)"]),
    ("simulate reference as a number", lambda: sim(reference=5), ConfigError,
     ["simulate(reference=...)", "5 (int)"]),
    ("simulate plant as a name", lambda: simulate("analytic", smc(), REF, t_end=0.01), ConfigError,
     ["simulate(plant=...)", "must be a plant", "'analytic' (str)"]),
    ("simulate controller as a name", lambda: simulate(plant(), "smc", REF, t_end=0.01), ConfigError,
     ["simulate(controller=...)", "must be a controller", "'smc' (str)"]),
    ("simulate controller without describe", lambda: simulate(plant(), NoDescribe(), REF, t_end=0.01), ConfigError,
     ["simulate(controller=...)", "must be a controller", "(NoDescribe)"]),
    ("simulate controller None", lambda: simulate(plant(), None, REF, t_end=0.01), ConfigError,
     ["simulate(controller=...)", "None (NoneType)"]),
    ("alpha_margin as text", lambda: sim(alpha_margin="1.4"), ConfigError,
     ["simulate(alpha_margin=...)", "finite number", "'1.4' (str)"]),
    ("alpha_margin beyond pi/2", lambda: sim(alpha_margin=2.0), ConfigError,
     ["simulate(alpha_margin=...)", "<= 1.5708", "2.0"]),
    ("alpha_margin negative", lambda: sim(alpha_margin=-1), ConfigError, ["simulate(alpha_margin=...)", "> 0"]),
    ("t_end as text", lambda: sim(t_end="3"), ConfigError, ["simulate(t_end=...)", "finite number", "'3' (str)"]),
    ("t_end zero", lambda: sim(t_end=0), ConfigError, ["simulate(t_end=...)", "> 0"]),
    ("t_end NaN", lambda: sim(t_end=float("nan")), ConfigError, ["simulate(t_end=...)", "finite number"]),
    ("t0 as text", lambda: sim(t0="0"), ConfigError, ["simulate(t0=...)", "'0' (str)"]),
    ("z0 as text", lambda: sim(z0="0"), ConfigError, ["simulate(z0=...)", "'0' (str)"]),
    ("x0 as text", lambda: sim(x0="0,0,0,0"), ConfigError, ["simulate(x0=...)", "4 finite numbers", "(str)"]),
    ("x0 of 3", lambda: sim(x0=[0, 0, 0]), ConfigError, ["simulate(x0=...)", "4 finite numbers", "[0, 0, 0]"]),
    ("x0 with NaN", lambda: sim(x0=[0, np.nan, 0, 0]), ConfigError, ["simulate(x0=...)", "finite"]),
    ("torque limits of 3", lambda: sim(torque_limits=(1, 2, 3)), ConfigError,
     ["simulate(torque_limits=...)", "two numbers > 0", "(T_m_max, T_s_max)", "(1, 2, 3) (tuple)"]),
    ("torque limit scalar", lambda: sim(torque_limits=5), ConfigError, ["simulate(torque_limits=...)", "5 (int)"]),
    ("torque limits 2x2", lambda: sim(torque_limits=[[1, 2], [3, 4]]), ConfigError,
     ["simulate(torque_limits=...)", "[[1, 2], [3, 4]]"]),
    ("torque limits as text", lambda: sim(torque_limits="5,5"), ConfigError,
     ["simulate(torque_limits=...)", "'5,5' (str)"]),
    ("torque limit NaN", lambda: sim(torque_limits=(np.nan, 1)), ConfigError, ["simulate(torque_limits=...)"]),
    ("torque limit negative", lambda: sim(torque_limits=(1, -1)), ConfigError, ["simulate(torque_limits=...)"]),
    ("hold unknown", lambda: sim(hold=5), ConfigError, ["hold must be one of zoh, continuous", "5"]),
    ("metadata a list", lambda: sim(metadata=[1]), ConfigError, ["simulate(metadata=...)", "mapping", "(list)"]),
    ("batch reference as a name", lambda: simulate_batch(plant(), smc(), "eq50", t_end=0.01, x0=np.zeros((2, 4))),
     ConfigError, ["simulate_batch(reference=...)", "'eq50' (str)"]),
    ("batch torque limits of 1",
     lambda: simulate_batch(plant(), smc(), REF, t_end=0.01, x0=np.zeros((2, 4)), torque_limits=(1,)),
     ConfigError, ["simulate_batch(torque_limits=...)", "(1,) (tuple)"]),
    ("save to a number", lambda: sim().save(5), ConfigError, ["Result.save(directory=...)", "a path", "5 (int)"]),
    ("save overwrite 'no'", lambda: sim().save("unused-folder", overwrite="no"), ConfigError,
     ["Result.save(overwrite=...)", "true or false", "'no' (str)"]),
    # parameters
    ("load_params a number", lambda: load_params(5), ParameterError,
     ["load_params(name_or_path=...)", "table1, table1_tyre, table3, table3_actuated, table3_tyre", "TOML file", "5 (int)"]),
    ("load_params None", lambda: load_params(None), ParameterError, ["load_params(name_or_path=...)", "None"]),
    ("with_overrides unknown key", lambda: with_overrides(P, {"nope": 1}), ParameterError,
     ["unknown parameter 'nope'", "known:", "normal_force"]),
    ("with_overrides wrong type", lambda: with_overrides(P, {"normal_force": [1]}), ParameterError,
     ["parameter normal_force must be a number", "[1] (list)"]),
    ("with_overrides bool", lambda: with_overrides(P, {"normal_force": True}), ParameterError,
     ["parameter normal_force must be a number", "True (bool)"]),
    ("with_overrides name not text", lambda: with_overrides(P, {"name": 5}), ParameterError,
     ["parameter name must be a string", "5 (int)"]),
    ("with_overrides integer field float", lambda: with_overrides(P, {"n_wheels": 3.5}), ParameterError,
     ["parameter n_wheels must be an integer", "3.5 (float)"]),
    ("with_overrides not a mapping", lambda: with_overrides(P, [("normal_force", 1)]), ParameterError,
     ["with_overrides(overrides=...)", "mapping", "(list)"]),
    ("with_overrides on a name", lambda: with_overrides("table1", {"normal_force": 1}), ParameterError,
     ["with_overrides(params=...)", "RobotParams", "'table1' (str)"]),
    # classes used without the factories
    ("SMC on a parameter set", lambda: SlidingModeController(P), ConfigError,
     ["SlidingModeController(model=...)", "analytic model", "RobotParams("]),
    ("SMC gain as text", lambda: SlidingModeController(M, c="1"), ConfigError,
     ["SlidingModeController(c=...)", "a number or a pair", "'1' (str)"]),
    ("SMC loads a name", lambda: SlidingModeController(M, loads="eq60"), ConfigError,
     ["SlidingModeController(loads=...)", "list of Load objects", "'eq60' (str)"]),
    ("SMC compensate text", lambda: SlidingModeController(M, compensate="yes"), ConfigError,
     ["SlidingModeController(compensate=...)", "true or false", "'yes' (str)"]),
    ("FL model None", lambda: FeedbackLinearization(None), ConfigError,
     ["FeedbackLinearization(model=...)", "None (NoneType)"]),
    ("FL gain of 3", lambda: FeedbackLinearization(M, kp=(1, 2, 3)), ConfigError,
     ["FeedbackLinearization(kp=...)", "a number or a pair", "(1, 2, 3)"]),
    ("open loop times as text", lambda: OpenLoopReplay("abc", [1], [2]), ConfigError,
     ["OpenLoopReplay(t=...)", "array of numbers", "'abc' (str)"]),
    ("open loop unequal lengths", lambda: OpenLoopReplay([0, 1], [1], [2, 3]), ConfigError,
     ["t, T_m, T_s must be 1-D of equal length", "(2,), (1,), (2,)"]),
    ("analytic plant on a parameter set", lambda: AnalyticPlant(P), ConfigError,
     ["AnalyticPlant(model=...)", "analytic model"]),
    ("analytic plant control_dt text", lambda: AnalyticPlant(M, control_dt="1e-3"), ConfigError,
     ["AnalyticPlant(control_dt=...)", "'1e-3' (str)"]),
    ("analytic plant loads a name", lambda: AnalyticPlant(M, loads="eq60"), ConfigError,
     ["AnalyticPlant(loads=...)", "'eq60' (str)"]),
    ("MuJoCo plant on a name", lambda: mujoco_plant_class()("table1"), ConfigError,
     ["MujocoPlant(params=...)", "RobotParams", "'table1' (str)"]),
    ("MuJoCo plant gravity 'no'", lambda: mujoco_plant(gravity="no"), ConfigError,
     ["MujocoPlant(gravity=...)", "true or false", "'no' (str)"]),
    ("MuJoCo plant control_dt text", lambda: mujoco_plant(control_dt="1e-3"), ConfigError,
     ["MujocoPlant(control_dt=...)", "'1e-3' (str)"]),
    ("MuJoCo plant actuator limits of 3", lambda: mujoco_plant(actuator_limits=(1, 2, 3)), ConfigError,
     ["MujocoPlant(actuator_limits=...)", "2 finite numbers", "(1, 2, 3)"]),
    ("model on a name", lambda: CorrectedModel("table1"), ConfigError,
     ["CorrectedModel(params=...)", "RobotParams", "'table1' (str)"]),
    ("model gravity 'no'", lambda: CorrectedModel(P, gravity="no"), ConfigError,
     ["CorrectedModel(gravity=...)", "true or false", "'no' (str)"]),
    ("polynomial reference text", lambda: PolynomialReference("x", [1]), ConfigError,
     ["PolynomialReference(phi=...)", "array of numbers", "'x' (str)"]),
    ("spline reference text", lambda: SplineReference("abc", [1], [2]), ConfigError,
     ["SplineReference(t=...)", "array of numbers"]),
    ("spline reference name a number", lambda: SplineReference([0, 1, 2, 3], [0] * 4, [0] * 4, name=5),
     ConfigError, ["SplineReference(name=...)", "string", "5 (int)"]),
    # the factories (checked by them; kept here so the audit is in one place)
    ("make_plant params as a name", lambda: make_plant("analytic", "table3"), ConfigError,
     ["make_plant(params=...)", "RobotParams", "'table3' (str)"]),
    ("make_controller model=params", lambda: make_controller("smc", model=P), ConfigError,
     ["make_controller(model=...)", "analytic model"]),
    ("make_plant gravity 'no'", lambda: make_plant("analytic", P, gravity="no"), ConfigError,
     ["make_plant(gravity=...)", "true or false"]),
    ("make_plant loads a name", lambda: make_plant("analytic", P, loads="eq60"), ConfigError,
     ["make_plant(loads=...)", "'eq60' (str)"]),
]


@pytest.mark.parametrize("call, exc, words", [pytest.param(c, e, w, id=i) for i, c, e, w in MISUSE])
def test_misuse_is_a_clear_error(call, exc, words):
    with pytest.raises(exc) as err:
        call()
    msg = str(err.value)
    assert isinstance(err.value, PipesimError)
    assert "\n" not in msg
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


ACCEPTED = [
    ("t_end float32", lambda: sim(t_end=np.float32(0.01))),
    ("t_end float64", lambda: sim(t_end=np.float64(0.01))),
    ("t_end int64 of a run of 1 s", lambda: sim(t_end=np.int64(1))),
    ("alpha_margin float32", lambda: sim(alpha_margin=np.float32(1.4))),
    ("x0 float32 array", lambda: sim(x0=np.zeros(4, np.float32))),
    ("torque limits float32", lambda: sim(torque_limits=np.array([5, 5], np.float32))),
    ("torque limits of numpy scalars", lambda: sim(torque_limits=(np.float32(5), np.int64(5)))),
    ("override float32", lambda: with_overrides(P, {"normal_force": np.float32(20)})),
    ("override int64 wheels", lambda: with_overrides(P, {"n_wheels": np.int64(3)})),
    ("SMC gains float32", lambda: SlidingModeController(M, c=np.float32(5), eta=np.array([60, 60], np.float32))),
    ("analytic control_dt float32", lambda: AnalyticPlant(M, control_dt=np.float32(1e-3))),
    # 1e-3 as float32 is 0.0010000000475: taken as the 1e-3 that was written, two 0.5 ms steps
    ("MuJoCo control_dt float32", lambda: mujoco_plant(control_dt=np.float32(1e-3))),
    ("open loop float32 arrays",
     lambda: OpenLoopReplay(np.array([0, 1], np.float32), np.ones(2, np.float32), np.zeros(2, np.float32))),
    ("spline reference float32",
     lambda: SplineReference(np.arange(5, dtype=np.float32), np.zeros(5, np.float32), np.zeros(5, np.float32))),
]


@pytest.mark.parametrize("call", [pytest.param(c, id=i) for i, c in ACCEPTED])
def test_numpy_scalars_and_float32_are_accepted(call):
    call()


def test_float32_values_are_stored_as_the_decimal_written():
    assert with_overrides(P, {"normal_force": np.float32(20.1)}).normal_force == 20.1
    assert type(with_overrides(P, {"n_wheels": np.int64(3)}).n_wheels) is int
    assert AnalyticPlant(M, control_dt=np.float32(1e-3)).control_dt == 1e-3
    r = sim(t_end=np.float32(0.01))
    assert len(r.t) == 11 and r.t[-1] == pytest.approx(0.01, abs=1e-15)
