"""Claims on synthetic results: every claim's verdict for passing, failing, missing and failed runs.

The results are built here (no simulation): a run follows the Eqs. 50-51 reference over 2 s with
chosen errors and inputs, and its axial motion obeys the screw relation z' = R tan(alpha) phi'
of the Table 1 robot unless a test breaks it. Each claim gets a study that meets its criterion
and one that misses it by a clear margin (a factor 2 or more from the threshold), so the tests
check the direction of each criterion, not its rounding.
"""

from __future__ import annotations

import dataclasses
import math
import numpy as np
import pytest

from pipesim.params import load_params
from pipesim.references import make_reference
from pipesim.simulate import Result
from pipesim.study.claims import (
    CLAIMS, COLUMNS, NOT_CHECKABLE, NOT_REPRODUCED, REPRODUCED, Claim, Show, Study, Sweep, evaluate_claim,
    evaluate_claims,
)
from pipesim.study.scenarios import load_scenario

P1 = load_params("table1")
R = P1.pipe_radius
T_END, N = 2.0, 401
SCEN = {n: load_scenario(n) for n in ("matlab_study", "adams_study", "fluid_vs_empty", "obstacle_bypass")}
KEYS = [c.key for c in CLAIMS]


def run(*, e_phi=0.0, e_alpha=0.0, u=(2.0, 0.5), t_end=T_END, n=N, z_dot_scale=1.0, x=None, fail_at=None):
    """A synthetic Result on the Eq. 50 reference: ``x = reference + e``; ``e_*`` numbers or functions of t."""
    t = np.linspace(0.0, t_end, n)
    ref = make_reference("eq50").sample(t)
    xs = ref[:, [0, 1, 3, 4]].copy()
    for k, e in ((0, e_phi), (2, e_alpha)):
        xs[:, k] += e(t) if callable(e) else e
    if x is not None:
        xs = x(t, xs)
    uu = np.column_stack([np.broadcast_to(np.asarray(c(t) if callable(c) else c, dtype=float), t.shape)
                          for c in u])
    zd = z_dot_scale * R * np.tan(xs[:, 2]) * xs[:, 1]
    z = np.concatenate([[0.0], np.cumsum(0.5 * (zd[1:] + zd[:-1]) * np.diff(t))])
    res = Result(t=t, x=xs, u=uu, ref=ref, channels={"z": z, "z_dot": zd, "drag_force": np.zeros(n)},
                 manifest={"parameters": P1.as_dict()})
    return failed(res, fail_at) if fail_at is not None else res


def failed(res, at=1.0, cause="test cause"):
    """``res`` cut at ``at`` [s] and marked failed with ``cause``."""
    k = int(np.searchsorted(res.t, at + 1e-12))
    cut = {f: getattr(res, f)[:k] for f in ("t", "x", "u", "ref")}
    ch = {nm: v[:k] for nm, v in res.channels.items()}
    return dataclasses.replace(res, **cut, channels=ch, status="failed", failure_time=float(res.t[k - 1]),
                               failure_cause=cause, failure_message=f"stopped: {cause}")


def study(results=None, sweeps=None) -> Study:
    res: dict[str, dict] = {}
    for ref, r in (results or {}).items():
        scen, _, rid = ref.partition("/")
        res.setdefault(scen, {})[rid] = r
    return Study(results=res, scenarios=SCEN, sweeps=sweeps or {})


def row(key, st):
    return evaluate_claim(next(c for c in CLAIMS if c.key == key), st)


def decaying(off, rate=5.0):
    return lambda t: off * np.exp(-rate * t)


def ringing(off):
    """Under-damped return: overshoots the reference by about 0.3 of the offset."""
    return lambda t: off * np.exp(-2.0 * t) * np.cos(6.0 * t)


def growing(off):
    return lambda t: off * np.exp(2.0 * t)


class _Spec:
    """The parts of a sweep spec the claims read: the outcome tolerances, the member count."""

    phi_tolerance = alpha_tolerance = 0.05

    def __init__(self, n):
        self.members = range(n)


def grid(cells, t_end=3.5):
    """A DoA sweep of synthetic summary rows: ``cells(variant, phi0, alpha0) -> (outcome, e_phi(T),
    e_alpha(T), overshoot)`` on a 5 x 5 grid of offsets (phi +-20 rad, alpha +-1.4 rad), at ``t_end``
    and at half of it (the same outcome)."""
    rows = []
    variants = {"doa": ("smc_corrected", "lqr_table2_corrected", "lqr_computed_corrected"),
                "doa_paper": ("smc_paper",), "doa_mujoco": ("smc_mujoco", "lqr_table2_mujoco", "lqr_computed_mujoco")}
    out = {}
    for sid, vs in variants.items():
        rows = []
        for v in vs:
            for t in (t_end / 2, t_end):
                for p in (-20.0, -10.0, 0.0, 10.0, 20.0):
                    for a in (-1.4, -0.7, 0.0, 0.7, 1.4):
                        oc, ep, ea, ov = cells(v, p, a)
                        ok = oc in ("attracted", "not attracted")
                        rows.append({"variant": v, "t_end": repr(t), "offset.phi": repr(p), "offset.alpha": repr(a),
                                     "status": "ok" if ok else "failed", "outcome": oc,
                                     "failure_cause": "" if ok else oc,
                                     "phi_err_final": repr(ep), "alpha_err_final": repr(ea),
                                     "phi_err_max": repr(abs(p)), "alpha_err_max": repr(abs(a)),
                                     "phi_overshoot": repr(ov), "alpha_overshoot": repr(ov)})
        out[sid] = Sweep(_Spec(len(rows)), rows)
    return {"matlab_study": out}


def doa_sweeps(lqr_alpha_ok=True, smc_ringing=False):
    """LQR (computed gains) attracted up to 0.7 rad (alpha) and 10 rad (phi), diverging beyond; SMC
    converging everywhere, within tolerance near the origin; Table 2 LQR diverging everywhere."""
    def cells(v, p, a):
        if v.startswith("lqr_table2"):
            return "diverged", p, a, 0.0
        if v.startswith("lqr"):
            inside = abs(p) <= 10 and abs(a) <= (0.7 if lqr_alpha_ok else 1.4)
            return ("attracted", 0.0, 0.0, 0.3) if inside else ("diverged", 2 * p, 2 * a, 0.0)
        near = abs(p) <= 10 and abs(a) <= 0.7
        return ("attracted" if near else "not attracted", 0.0 if near else 0.5 * p, 0.0, 0.2 if smc_ringing else 0.0)
    return grid(cells)


SMC3 = ("matlab_study/smc_paper", "matlab_study/smc_corrected", "matlab_study/smc_mujoco")
STEERED = ("adams_study/steered_mujoco", "adams_study/steered_paper", "adams_study/steered_corrected")
FLUID = [(f"fluid_vs_empty/smc_flow_{c}", f"fluid_vs_empty/smc_empty_{c}") for c in ("paper", "corrected", "mujoco")]
ENERGY = [(f"matlab_study/smc_{c}", f"matlab_study/lqr_computed_{c}") for c in ("paper", "corrected", "mujoco")]


def _steered(z_scale):
    mj = run()
    model = dataclasses.replace(mj, channels=dict(mj.channels, z=mj.channels["z"] * z_scale))
    return {STEERED[0]: mj, STEERED[1]: model, STEERED[2]: mj}


def _slowing(t, x):
    """Steering held at 0.3 rad while the rotor slows: z' falls all along."""
    x = x.copy()
    x[:, 1], x[:, 2], x[:, 3] = 3.0 - t, 0.3, 0.0
    return x


def _bypass(clearance_rotor, planned=0.0077, overlaps=(), t_goal=2.8):
    """A synthetic obstacle-bypass run: ``bypass`` outcomes in its manifest."""
    r = run()
    b = {"deposits_in_plant": True, "recorded_clearance_rotor": clearance_rotor, "planned_clearance_rotor": planned,
         "overlaps": [{"wheel": w, "deposit": d, "clearance": -0.01} for w, d in overlaps], "contacts": 0,
         "peak_contact_force": float("nan"), "time_to_goal": t_goal, "energy": 12.0}
    return dataclasses.replace(r, manifest={**r.manifest, "bypass": b})


BYPASS = ("obstacle_bypass/bypass_fixed_smc", "obstacle_bypass/bypass_planned_smc", "obstacle_bypass/bypass_planned_fl")


#: key -> (study meeting the criterion, study missing it)
CASES = {
    "smc_accuracy": (
        lambda: study({r: run(e_phi=0.01) for r in SMC3[1:] + ("adams_study/smc_corrected",)}),
        lambda: study({r: run(e_phi=0.2) for r in SMC3[1:] + ("adams_study/smc_corrected",)})),
    "smc_inputs": (lambda: study({r: run(u=(2.0, 0.5)) for r in SMC3}),
                   lambda: study({r: run(u=(10.0, 0.5)) for r in SMC3})),
    "lqr_inputs": (lambda: study({"matlab_study/lqr_table2_paper": run(u=(10.0, 15.0))}),
                   lambda: study({"matlab_study/lqr_table2_paper": run(u=(1.0, 1.0))})),
    # alpha_d peaks at 0.4 rad over 2 s: an error of amplitude 0.04 rad changing sign is 10 % with overshoot
    "lqr_alpha_error": (
        lambda: study({"matlab_study/lqr_table2_paper": run(e_alpha=lambda t: 0.04 * np.sin(np.pi * t))}),
        lambda: study({"matlab_study/lqr_table2_paper": run(e_alpha=lambda t: 0.002 * np.sin(np.pi * t))})),
    "table2_lqr": (lambda: study({"matlab_study/lqr_table2_paper": run()}),
                   lambda: study({"matlab_study/lqr_table2_paper": run(fail_at=0.5)})),
    "doa": (lambda: study(sweeps=doa_sweeps()), lambda: study(sweeps=doa_sweeps(lqr_alpha_ok=False))),
    "overdamped": (lambda: study(sweeps=doa_sweeps()), lambda: study(sweeps=doa_sweeps(smc_ringing=True))),
    "fluid_tracking": (lambda: study({r: run(e_phi=e) for a, b in FLUID for r, e in ((a, 0.012), (b, 0.010))}),
                       lambda: study({r: run(e_phi=e) for a, b in FLUID for r, e in ((a, 0.05), (b, 0.010))})),
    "fluid_input": (lambda: study({r: run(u=(tm, 0.0)) for a, b in FLUID for r, tm in ((a, 2.1), (b, 2.0))}),
                    lambda: study({r: run(u=(tm, 0.0)) for a, b in FLUID for r, tm in ((a, 1.9), (b, 2.0))})),
    "adams_ratio": (
        lambda: study({"adams_study/smc_corrected": run(e_phi=0.001), "adams_study/fl_corrected": run(e_phi=0.01)}),
        lambda: study({"adams_study/smc_corrected": run(e_phi=0.01), "adams_study/fl_corrected": run(e_phi=0.01)})),
    "fl_fails": (lambda: study({"adams_study/fl_corrected": run(e_phi=0.3)}),
                 lambda: study({"adams_study/fl_corrected": run(e_phi=0.01)})),
    # the paper model's z off MuJoCo's by 10 % against the criterion's 3 %
    "model_vs_adams": (lambda: study(_steered(1.0)), lambda: study(_steered(1.1))),
    "kinematics": (lambda: study({"adams_study/smc_corrected": run()}),
                   lambda: study({"adams_study/smc_corrected": run(z_dot_scale=0.9)})),
    "axial_velocity": (lambda: study({r: run() for r in SMC3}),
                       lambda: study({r: run(x=_slowing) for r in SMC3})),
    "linear_rates": (lambda: study({r: run() for r in SMC3}),
                     lambda: study({r: run(x=lambda t, x: x + np.stack([0 * t, np.sin(6 * t), 0 * t, 0 * t], -1))
                                    for r in SMC3})),
    # 401 samples: a ramp moves 0.25 % of its range per sample; a unit step moves 100 % at once
    "inverse_dynamics": (
        lambda: study({f"matlab_study/inverse_dynamics_{m}": run(u=(lambda t: t, lambda t: -t))
                       for m in ("paper", "corrected")}),
        lambda: study({f"matlab_study/inverse_dynamics_{m}": run(u=(lambda t: t, lambda t: (t > 1.0) * 1.0))
                       for m in ("paper", "corrected")})),
    "energy": (lambda: study({r: run(u=(tm, 0.0)) for a, b in ENERGY for r, tm in ((a, 3.0), (b, 1.0))}),
               lambda: study({r: run(u=(tm, 0.0)) for a, b in ENERGY for r, tm in ((a, 1.0), (b, 3.0))})),
    # planned 7.7 mm; the recorded FL path keeps 3 mm, under half of it, in the failing case
    "obstacle_bypass": (
        lambda: study(dict(zip(BYPASS, (_bypass(-0.014, planned=-0.014, overlaps=[("rotor_0", 0)]), _bypass(0.008),
                                        _bypass(0.0075))))),
        lambda: study(dict(zip(BYPASS, (_bypass(-0.014, planned=-0.014, overlaps=[("rotor_0", 0)]), _bypass(0.008),
                                        _bypass(0.003)))))),
}
#: claims whose verdict does not depend on runs
FIXED = {"wheel_path": NOT_CHECKABLE, "horizon": NOT_REPRODUCED}


def test_every_claim_has_cases():
    assert set(CASES) | set(FIXED) == set(KEYS)
    assert len(set(KEYS)) == len(KEYS)


@pytest.mark.parametrize("key", sorted(CASES))
def test_claim_passes_and_fails_on_its_criterion(key):
    good, bad = CASES[key]
    r_good, r_bad = row(key, good()), row(key, bad())
    assert r_good.verdict == REPRODUCED, r_good.why
    assert r_bad.verdict == NOT_REPRODUCED, r_bad.why
    assert len(r_good.values) == len(COLUMNS)
    assert "criterion" in r_good.why


@pytest.mark.parametrize("key", sorted(CASES))
def test_claim_without_runs_is_not_checkable(key):
    r = row(key, study())
    assert r.verdict == NOT_CHECKABLE
    assert "not run" in r.why or "did not run" in r.why or "missing" in r.why, r.why
    assert any("not run" in v for v in r.values), r.values


#: claims whose criterion judges a failed run itself (the run stopping is part of the physics)
JUDGES_FAILURES = {"lqr_inputs": NOT_REPRODUCED, "lqr_alpha_error": NOT_REPRODUCED, "table2_lqr": NOT_REPRODUCED,
                   "fl_fails": REPRODUCED, "kinematics": REPRODUCED, "doa": NOT_REPRODUCED,
                   "overdamped": NOT_CHECKABLE, "obstacle_bypass": NOT_REPRODUCED}


def _all_failed(st: Study) -> Study:
    res = {s: {k: failed(r, 1.0) for k, r in d.items()} for s, d in st.results.items()}
    sw = {s: {k: Sweep(g.spec, [{**r, "status": "failed", "outcome": "diverged", "failure_cause": "test cause"}
                               for r in g.rows])
              for k, g in d.items()} for s, d in st.sweeps.items()}
    return Study(results=res, scenarios=st.scenarios, sweeps=sw)


@pytest.mark.parametrize("key", sorted(CASES))
def test_claim_on_failed_runs(key):
    """Runs that stopped at t = 1 s: claims on finished runs are not checkable and say when and why."""
    r = row(key, _all_failed(CASES[key][0]()))
    assert r.verdict == JUDGES_FAILURES.get(key, NOT_CHECKABLE), r.why
    if key not in JUDGES_FAILURES:
        assert "failed at t = 1 s: test cause" in r.why, r.why
    assert any("test cause" in v or "stops" in v for v in r.values), r.values


def test_any_claim_judges_the_finished_runs_and_lists_the_others():
    st = CASES["smc_inputs"][0]()
    st.results["matlab_study"]["smc_paper"] = run(u=(50.0, 0.5), fail_at=0.4)  # would fail the criterion
    r = row("smc_inputs", st)
    assert r.verdict == REPRODUCED
    assert "Left out: smc_paper failed at t = 0.4 s: test cause." in r.why
    assert r.values[0].endswith("(failed at t = 0.4 s: test cause)")


def test_all_claim_with_one_failed_run_is_not_checkable():
    st = CASES["adams_ratio"][0]()
    st.results["adams_study"]["fl_corrected"] = failed(st.results["adams_study"]["fl_corrected"], 0.3)
    r = row("adams_ratio", st)
    assert r.verdict == NOT_CHECKABLE
    assert "fl_corrected failed at t = 0.3 s: test cause" in r.why
    assert "not comparable: fl_corrected failed at t = 0.3 s" in r.values[2]


def test_partial_horizon_is_flagged():
    """The LQR start window is 0.5 s; a run of 0.2 s is judged but flagged."""
    r = row("lqr_inputs", study({"matlab_study/lqr_table2_paper": run(u=(10.0, 15.0), t_end=0.2, n=201)}))
    assert r.verdict == REPRODUCED
    assert "Partial horizon (the criterion reads 0.5 s): lqr_table2_paper reached t = 0.2 s." in r.why


def test_fixed_claims():
    st = study()
    for key, verdict in FIXED.items():
        assert row(key, st).verdict == verdict
    assert "alpha_d = pi/2 at t = 3.963 s" in row("horizon", st).values[0]
    w = row("wheel_path", study({"matlab_study/smc_paper": run(e_phi=0.1)}))
    # 0.1 rad of phi at R = 0.12 m is 0.012 m on the wall
    assert w.values[0].startswith("LQR Table 2: not run; LQR computed: not run; SMC: 0.012 m at t = 2 s")


def test_screw_relation_uses_the_recorded_contact_radius():
    """A run in a pipe of radius 0.11 m (legs pushed in by 1 cm) obeys z' = rho tan(alpha) phi', not R."""
    rho = R - 0.01
    res = run(z_dot_scale=rho / R)
    seated = dataclasses.replace(res, manifest=dict(res.manifest, plant={"seated": {"pipe_radius": rho}}))
    assert row("kinematics", study({"adams_study/smc_corrected": seated})).verdict == REPRODUCED
    # the same samples read with the robot's own R = 0.12 m leave an 8 % slip, beyond the 3 % criterion
    assert row("kinematics", study({"adams_study/smc_corrected": res})).verdict == NOT_REPRODUCED


def test_values_come_from_the_runs():
    """Doubling FL's error halves the SMC/FL ratio printed in the MuJoCo column."""
    import re

    good = CASES["adams_ratio"][0]()
    r1 = row("adams_ratio", good)
    good.results["adams_study"]["fl_corrected"] = run(e_phi=0.02)
    r2 = row("adams_ratio", good)
    v1 = float(re.search(r"phi ([0-9.e+-]+)", r1.values[2]).group(1))
    v2 = float(re.search(r"phi ([0-9.e+-]+)", r2.values[2]).group(1))
    assert v1 == pytest.approx(0.1) and v2 == pytest.approx(0.05)


def test_a_claim_that_raises_is_reported_not_fatal():
    def boom(groups, s):
        raise RuntimeError("broken criterion")

    bad = Claim("boom", "a claim", "nowhere", "none", ("", "", ""), judged=(), criterion=boom)
    rows = evaluate_claims(study(), claims=[bad, CLAIMS[0]])
    assert rows[0].verdict == NOT_CHECKABLE and "RuntimeError: broken criterion" in rows[0].why
    assert rows[1].key == CLAIMS[0].key


def test_a_value_that_cannot_be_computed_is_na():
    show = Show("x", ("matlab_study/smc_paper",), lambda r: f"{r.channels['no such channel']}")
    c = Claim("na", "c", "s", "v", ((show,), "", ""), judged=(), criterion=lambda g, s: (None, "none"))
    assert evaluate_claim(c, study({"matlab_study/smc_paper": run()})).values[0] == "x: n/a"


def test_every_run_a_claim_reads_exists_in_the_shipped_scenarios():
    """A misspelt run id would leave a claim 'not run' for ever."""
    known = set()
    for name, sc in SCEN.items():
        known |= {f"{name}/{r.id}" for r in sc.runs}
        known |= {f"{name}/sweep:{sw.id}" for sw in sc.sweeps}
        known |= {f"{name}/{rid}" for v in sc.validation for rid in v.result_ids}
    read = set()
    for c in CLAIMS:
        read |= {r for g in c.judged for r in g}
        read |= {r for col in c.columns if not isinstance(col, str) for s in col for r in s.runs}
    assert read - known == set()


def test_claims_do_not_simulate(monkeypatch):
    """Every way to run a plant raises here; every claim still evaluates on the recorded results."""
    import importlib

    import pipesim.plants
    import pipesim.simulate
    import pipesim.study.steps
    import pipesim.study.validation

    runs_execute = importlib.import_module("pipesim.runs.execute")  # the module, not the function it exports

    def forbidden(*a, **k):
        raise AssertionError("a claim tried to simulate")

    for mod, name in ((pipesim.simulate, "simulate"), (runs_execute, "execute"),
                      (runs_execute, "build_run"), (pipesim.plants, "make_plant"),
                      (pipesim.study.steps, "run_step"), (pipesim.study.validation, "dynamics_comparison")):
        monkeypatch.setattr(mod, name, forbidden)
    for key, (good, _) in CASES.items():
        rows = {r.key: r for r in evaluate_claims(good())}
        assert "raised" not in rows[key].why and rows[key].verdict == REPRODUCED, rows[key].why


def test_doa_figure_from_synthetic_grids(tmp_path):
    """The registry's doa figure: one heat map per variant at the longest horizon of each DoA sweep."""
    from PIL import Image

    from pipesim.study.figure_registry import figure_function

    sweeps = doa_sweeps()["matlab_study"]
    for g in sweeps.values():        # the figure reads the spec's grid axes
        g.spec.axes = SCEN["matlab_study"].sweeps[0].load().axes[:2] + _offset_axes()
    results = {f"sweep:{k}": v for k, v in sweeps.items()}
    path = figure_function("doa")(SCEN["matlab_study"], results, tmp_path)
    assert path == tmp_path / "matlab_study_doa.png" and (tmp_path / "matlab_study_doa.pdf").is_file()
    img = np.asarray(Image.open(path).convert("L"), dtype=float)
    assert img.shape[0] > 600 and img.std() > 5.0
    assert figure_function("doa")(SCEN["matlab_study"], {}, tmp_path / "none") is None


def _offset_axes():
    from pipesim.sweeps.spec import Axis

    return (Axis("offset.phi", (-20.0, -10.0, 0.0, 10.0, 20.0)), Axis("offset.alpha", (-1.4, -0.7, 0.0, 0.7, 1.4)))


def test_a_sweep_with_members_stopped_by_the_wall_time_limit_is_not_judged():
    """A member the wall-time safety net stopped depends on the machine: the claim on its sweep is
    not checkable and says why; a member stopped by the step budget is a result and is judged."""
    def with_cause(cause):
        st = CASES["doa"][0]()
        g = st.sweeps["matlab_study"]["doa"]
        rows = [dict(r) for r in g.rows]
        rows[0].update(status="failed", outcome="failed", failure_cause=cause)
        st.sweeps["matlab_study"]["doa"] = Sweep(g.spec, rows)
        return row("doa", st)

    r = with_cause("wall-time limit")
    assert r.verdict == NOT_CHECKABLE and "1 member(s) stopped by the wall-time limit" in r.why, r.why
    assert with_cause("step budget").verdict != NOT_CHECKABLE


@pytest.mark.parametrize("v, digits, text", [
    (1163.2, 3, "1160 %"), (320.4, 2, "320 %"), (100.0, 2, "100 %"), (49.23, 3, "49.2 %"), (0.0726, 3, "0.0726 %"),
    (1e4, 3, "10000 %"), (8.3e10, 2, "> 10000 %"), (-2e5, 3, "< -10000 %"), (-5.04, 2, "-5 %"),
    (1.2e-5, 2, "1.2e-05 %"), (float("nan"), 3, "n/a"), (None, 3, "n/a"),
])
def test_percentages_are_written_without_powers_of_ten(v, digits, text):
    from pipesim.study.formatting import percent

    assert percent(v, digits) == text


def test_no_claim_cell_writes_a_percentage_in_powers_of_ten():
    """Every percentage of the claims table reads as a number (the steered comparison of MuJoCo
    against the models included, whose relative RMS differences are percentages like its criterion)."""
    import re

    for key in sorted(CASES):
        for make in CASES[key]:
            r = row(key, make())
            text = " | ".join(r.values) + " | " + r.why
            assert not re.search(r"e\+\d+ %", text), (key, text)
    r = row("model_vs_adams", CASES["model_vs_adams"][0]())
    assert re.search(r"relative RMS from MuJoCo: phi [\d.]+ %, alpha [\d.]+ %, z [\d.]+ %", " ".join(r.values)), r.values
    assert re.search(r"deviate from MuJoCo by [\d.]+ % and [\d.]+ %", r.why), r.why


def test_obstacle_bypass_why_names_deposits_and_goal_times_in_words():
    """The bypass verdict's text lists the deposits hit and the goal times as words ("hit deposit
    0", "not reached"), never a Python list or "nan s"."""
    hit = row("obstacle_bypass", study(dict(zip(BYPASS, (
        _bypass(-0.014, planned=-0.014, overlaps=[("rotor_0", 0), ("rotor_1", 2)]), _bypass(0.008),
        _bypass(0.0075, t_goal=math.nan))))))
    assert "hit deposits 0, 2" in hit.why and "2.8 s (SMC), not reached (FL)" in hit.why
    assert "[" not in hit.why and "nan" not in hit.why
    cells = " ".join(hit.values)
    assert "rotor overlaps deposits 0, 2" in cells and "rotor overlaps no deposit" in cells, cells
    assert "[" not in cells, cells
    miss = row("obstacle_bypass", study(dict(zip(BYPASS, (_bypass(0.01), _bypass(0.008), _bypass(0.0075))))))
    assert "hit no deposit" in miss.why


def test_a_failed_cell_names_its_cause_once():
    """A DoA cell that failed (outcome 'slip', cause 'slip') reads 'not settled (slip)', not
    'not settled (slip: slip)'."""
    def cells(v, p, a):
        if v.endswith("mujoco"):
            return "slip", p, a, 0.0
        return "attracted", 0.0, 0.0, 0.0
    r = row("overdamped", study(sweeps=grid(cells)))
    text = " ".join(r.values)
    assert "not settled (slip)" in text and "slip: slip" not in text, text
