"""Robustness and sensitivity analysis: intervals, rank sensitivity on synthetic tables with a known
dependence, verdict flips, the claims' sensitivity cells, the report's sections, and tiny real
sweeps through ``pipesim sweep`` and ``pipesim robustness``."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from pipesim.cli.main import main
from pipesim.errors import ConfigError
from pipesim.study import sensitivity as sens_mod
from pipesim.study.claims import CLAIMS, Study, evaluate_claims
from pipesim.sweeps.robustness import (Table, clopper_pearson_interval, draw_montecarlo, rank_sensitivity,
                                       read_table, success_stats, verdict_flips, wilson_interval)


# ---- intervals ------------------------------------------------------------------------------------

def test_wilson_interval_textbook_values():
    # Wilson 95 % (z = 1.96): 5/10 -> 0.2366-0.7634; 0/10 -> 0-0.2775; 500/500 -> 0.99237-1
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    lo, hi = wilson_interval(500, 500)
    assert lo == pytest.approx(0.99237, abs=1e-5) and hi == 1.0


def test_clopper_pearson_textbook_values():
    assert clopper_pearson_interval(5, 10) == pytest.approx((0.1871, 0.8129), abs=1e-4)
    assert clopper_pearson_interval(0, 10) == pytest.approx((0.0, 0.3085), abs=1e-4)


@pytest.mark.parametrize("k, n", [(3, 2), (-1, 5), (0, 0)])
def test_interval_refuses_impossible_counts(k, n):
    with pytest.raises(ConfigError) as err:
        wilson_interval(k, n)
    assert "\n" not in str(err.value)


# ---- synthetic summaries --------------------------------------------------------------------------

def _s(v) -> str:
    return repr(float(v))


def _synthetic(n=400, seed=1) -> Table:
    """Two controllers on the same draws of a, b, c: RMS phi error rises steeply with a (and a little
    with b), c does nothing; controller 'weak' fails where a > 0.8."""
    rng = np.random.default_rng(seed)
    a, b, c = rng.uniform(0, 1, n), rng.uniform(0, 1, n), rng.uniform(0, 1, n)
    rows = []
    for v in ("strong", "weak"):
        for i in range(n):
            err = 1e-4 * math.exp(6 * a[i] + 1.5 * b[i]) * (1 + 0.05 * rng.standard_normal())
            fail = v == "weak" and a[i] > 0.8
            rows.append({"member": str(len(rows)), "variant": v, "a": _s(a[i]), "b": _s(b[i]), "c": _s(c[i]),
                         "status": "failed" if fail else "ok", "outcome": "diverged" if fail else "attracted",
                         "phi_err_rms": _s(err), "alpha_err_rms": _s(1e-3 * (1 + c[i] * 0) + 1e-6 * b[i]),
                         "T_m_max": _s(2 + b[i]), "T_s_max": _s(0.5 + 0 * a[i] + 1e-3 * rng.random()),
                         "work": _s(5 + a[i])})
    return Table(rows=tuple(rows), inputs=("variant", "a", "b", "c"), source="synthetic")


def test_success_rates_and_intervals_per_controller():
    t = _synthetic()
    st = {s["variant"]: s for s in success_stats(t)}
    assert st["strong"]["successes"] == 400 and st["strong"]["rate"] == 1.0
    k = st["weak"]["successes"]
    assert 0.75 < k / 400 < 0.85 and st["weak"]["outcomes"]["diverged"] == 400 - k
    assert (st["weak"]["wilson_lo"], st["weak"]["wilson_hi"]) == pytest.approx(wilson_interval(k, 400))
    # quantiles over the finished members: the weak controller's failures (large a) are left out
    assert st["weak"]["phi_err_rms_max"] < st["strong"]["phi_err_rms_max"]


def test_rank_sensitivity_finds_the_driver_and_ignores_the_dummy():
    t = _synthetic()
    idx = {(r["variant"], r["output"], r["parameter"]): r for r in rank_sensitivity(t)}
    for v in ("strong", "weak"):
        a, b, c = (idx[(v, "phi_err_rms", p)] for p in "abc")
        assert a["srrc"] > 0.9 and a["spearman"] > 0.9 and a["p_prcc"] < 1e-10
        assert 0.1 < b["srrc"] < 0.5
        assert abs(c["srrc"]) < 0.1 and abs(c["spearman"]) < 0.15
        assert a["rank_r2"] > 0.9
    # failure: driven by a alone on 'weak'; no failure at all on 'strong' (nothing to rank)
    assert idx[("weak", "failure", "a")]["spearman"] > 0.6
    assert abs(idx[("weak", "failure", "c")]["spearman"]) < 0.15
    assert math.isnan(idx[("strong", "failure", "a")]["srrc"])


def test_montecarlo_figures_and_tables_are_written(tmp_path):
    paths = draw_montecarlo(_synthetic(n=60), tmp_path, title="synthetic")
    for k in ("distributions", "sensitivity_png", "scatter"):
        assert paths[k].suffix == ".png" and paths[k].stat().st_size > 10_000, k
    with open(paths["sensitivity"], newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 2 * 6 * 3     # controllers x outputs (5 + failure) x inputs
    with open(paths["stats"], newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["variant"] for r in rows] == ["strong", "weak"] and rows[0]["successes"] == "60"


def test_verdict_flips_between_adjacent_values():
    f = verdict_flips([0.05, 0.1, 0.2, 0.3], [True, True, False, None])
    assert [(x.low, x.high, x.below, x.above) for x in f] == [(0.1, 0.2, True, False), (0.2, 0.3, False, None)]
    assert verdict_flips([1, 2], [False, False]) == []


def test_read_table_refuses_a_file_that_is_not_a_summary(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("a,b\n1,2\n")
    with pytest.raises(ConfigError, match="not a sweep summary"):
        read_table(p)
    with pytest.raises(ConfigError, match="no such file"):
        read_table(tmp_path / "missing")


# ---- one-at-a-time sweeps and the claims ----------------------------------------------------------

def _oat(values, smc, fl, status_fl=None) -> Table:
    rows = []
    for i, v in enumerate(values):
        for var, e in (("smc", smc[i]), ("fl", fl[i]), ("lqr_computed", smc[i] / 10)):
            st = (status_fl or {}).get(i, "ok") if var == "fl" else "ok"
            rows.append({"member": str(len(rows)), "variant": var, "set.axle_friction": _s(v), "status": st,
                         "outcome": "attracted", "phi_err_rms": _s(e), "alpha_err_rms": "1e-05",
                         "phi_err_max": _s(3 * e), "alpha_err_max": "2e-05"})
    return Table(rows=tuple(rows), inputs=("variant", "set.axle_friction"), source="oat")


def test_a_claims_verdict_flips_where_its_own_criterion_does():
    ratio = next(c for c in CLAIMS if c.key == "adams_ratio").sensitivity
    t = _oat([0.05, 0.1, 0.2], smc=[0.001, 0.01, 0.05], fl=[0.02, 0.05, 0.1])   # ratios 0.05, 0.2, 0.5
    (d,) = sens_mod.dependence(ratio, {"axle_friction": t})
    assert d.chosen == 0.2 and d.verdicts == (True, True, False)
    assert [(f.low, f.high) for f in d.flips] == [(0.1, 0.2)]
    text = sens_mod.dependence_text([d])
    assert text == "axle_friction (chosen 0.2): reproduced at 0.05-0.1, not reproduced at 0.2; flips between 0.1 and 0.2"
    # FL stops at the largest value: 'FL fails' holds there (metric inf), undecidable ratio
    fl = next(c for c in CLAIMS if c.key == "fl_fails").sensitivity
    t2 = _oat([0.05, 0.1, 0.2], smc=[0.001, 0.01, 0.05], fl=[0.01, 0.02, 0.05], status_fl={2: "failed"})
    (d2,) = sens_mod.dependence(fl, {"axle_friction": t2})
    assert d2.verdicts == (False, False, True) and d2.metrics[2] == math.inf
    (d3,) = sens_mod.dependence(ratio, {"axle_friction": t2})
    assert d3.verdicts[2] is None


def test_claims_table_says_what_each_sensitive_claim_depends_on():
    rows = {r.key: r for r in evaluate_claims(Study(results={}, scenarios={}))}
    for key in ("adams_ratio", "fl_fails", "smc_accuracy"):
        assert rows[key].depends.startswith("adams_study, "), rows[key].depends
        assert "axle_friction" in rows[key].depends and "no sensitivity sweep" not in rows[key].depends
    assert rows["horizon"].depends == ""


def test_committed_sensitivity_sweeps_cover_every_chosen_value():
    tables = sens_mod.sensitivity_tables()
    assert set(tables) == set(sens_mod.PARAMETER_LABELS)
    chosen = sens_mod._chosen("table3")
    for p, t in tables.items():
        assert t.variants == ("smc", "fl", "lqr_computed")
        vals = {float(r[f"set.{p}"]) for r in t.rows}
        assert chosen[p] in vals, p      # each sweep passes through the chosen value


def test_shipped_sensitivity_specs_sweep_one_chosen_value_for_three_controllers():
    from pipesim.study.scenarios import scenario_run_keys
    from pipesim.sweeps import load_sweep

    chosen = sens_mod._chosen("table3")
    for name in sens_mod.SENSITIVITY_SWEEPS:
        spec = load_sweep(name, scenario_run=scenario_run_keys)
        p = name.removeprefix("sensitivity_")
        assert [a.key for a in spec.axes] == ["variant", f"set.{p}"]
        assert spec.axes[0].values == ("smc", "fl", "lqr_computed") and chosen[p] in spec.axes[1].values
        assert spec.base.t_end == 4.0 and spec.base.plant == "mujoco"


@pytest.mark.mujoco
def test_a_committed_member_is_what_the_plant_computes_today():
    """The chosen-value SMC member of the committed axle-friction sweep, run again (4 s on MuJoCo)."""
    from pipesim.study.scenarios import scenario_run_keys
    from pipesim.sweeps import load_sweep
    from pipesim.sweeps.tasks import make_tasks, run_task

    spec = load_sweep("sensitivity_axle_friction", scenario_run=scenario_run_keys)
    m = next(m for m in spec.members if m.inputs["variant"] == "smc" and m.inputs["set.axle_friction"] == 0.2)
    rec = run_task(make_tasks([m], 1, (spec.phi_tolerance, spec.alpha_tolerance))[0])[0]
    row = next(r for r in sens_mod.sensitivity_tables()["axle_friction"].rows if r["run_key"] == m.key)
    assert rec["metrics"]["phi_err_rms"] == pytest.approx(float(row["phi_err_rms"]), rel=1e-9)


def test_committed_montecarlo_summary_is_the_shipped_spec():
    from pipesim.study.scenarios import scenario_run_keys
    from pipesim.sweeps import load_sweep

    t = sens_mod.montecarlo_table()
    spec = load_sweep("montecarlo_adams", scenario_run=scenario_run_keys)
    assert len(t.rows) == len(spec.members) >= 1500
    assert [r["run_key"] for r in t.rows[::97]] == [m.key for m in spec.members[::97]]
    assert {len(t.of(v)) for v in t.variants} == {spec.samples}


# ---- the report ----------------------------------------------------------------------------------

def test_sections_read_the_committed_results():
    from pipesim.study.robustness_report import robustness_markdown

    md = robustness_markdown({"distributions": Path("d.png")}, lambda p, alt: f"![{alt}]({p})")
    assert "| smc | 500 | 497 | 99.4 % | 98.3-99.8 % |" in md and "![success rates and distributions](d.png)" in md
    assert "every draw with Gamma b mu F_N above" in md and "traction mu_wall F_N up to 10.9 N slips" in md
    assert "adams_ratio: " in md and "flips between 0.125 and 0.15" in md
    assert "the computed LQR has the smaller RMS phi error at 37" in md
    assert robustness_markdown(None, lambda p, alt: "") == ""


def test_report_has_robustness_and_sensitivity_sections_when_results_exist(tmp_path, monkeypatch):
    """write_report draws the sections' figures (here from a 30-draw part of the committed sample and
    one of the sweeps, to keep the test short) and embeds them; without results there is no section."""
    from pipesim.study import robustness_report
    from pipesim.study.report import write_report

    full = sens_mod.montecarlo_table()
    part = Table(rows=tuple(r for v in full.variants for r in full.of(v)[:30]), inputs=full.inputs, source=full.source)
    monkeypatch.setattr(robustness_report, "montecarlo_table", lambda: part)
    monkeypatch.setattr(robustness_report, "sensitivity_tables",
                        lambda: {"axle_friction": sens_mod.sensitivity_tables()["axle_friction"]})
    study = Study(results={}, scenarios={"adams_study": object()})
    (tmp_path / "with").mkdir()
    md, html, _ = write_report(tmp_path / "with", study, {}, [])
    text = md.read_text()
    assert "## Robustness: Monte Carlo on the MuJoCo plant" in text and "## Sensitivity: what the verdicts" in text
    assert "| smc | 30 |" in text and "Wilson" in text and "depends on (values the paper does not give)" in text
    assert "robustness/sensitivity_adams_ratio.png" in text and (tmp_path / "with/robustness/robustness_scatter.png").is_file()
    assert html.read_text().count("data:image/png;base64,") >= 8
    # without committed results: no section
    monkeypatch.setattr(robustness_report, "montecarlo_table", lambda: None)
    monkeypatch.setattr(robustness_report, "sensitivity_tables", lambda: {})
    (tmp_path / "without").mkdir()
    md2, _, _ = write_report(tmp_path / "without", study, {}, [])
    assert "## Robustness" not in md2.read_text() and "## Sensitivity" not in md2.read_text()


# ---- tiny real sweeps through the command line -----------------------------------------------------

_TINY_MC = """
name = "tiny_mc"
seed = 4
samples = 2
[base]
scenario = "adams_study"
run = "smc_corrected"
t_end = 0.05
[[axes]]
key = "set.axle_friction"
dist = "lognormal"
mean = -1.6094379124341003
sigma = 0.4
[[axes]]
key = "flow_speed"
dist = "uniform"
low = 3.0
high = 5.0
"""

_TINY_OAT = """
name = "sensitivity_axle_friction"
[base]
scenario = "adams_study"
run = "smc_corrected"
t_end = 0.05
[[axes]]
key = "variant"
values = [{ name = "smc", controller = "smc" }, { name = "fl", controller = "fl" }]
[[axes]]
key = "set.axle_friction"
values = [0.1, 0.2]
"""


@pytest.mark.mujoco
def test_tiny_sweeps_through_the_cli(tmp_path, capsys):
    (tmp_path / "mc.toml").write_text(_TINY_MC)
    (tmp_path / "oat.toml").write_text(_TINY_OAT)
    assert main(["sweep", str(tmp_path / "mc.toml"), "--out", str(tmp_path / "mc"), "--workers", "1"]) == 0
    assert main(["robustness", str(tmp_path / "mc")]) == 0
    out = capsys.readouterr().out
    assert "tiny_mc all: 2/2 succeed" in out and "Wilson [34.2, 100.0] %" in out
    assert (tmp_path / "mc" / "robustness" / "robustness_distributions.png").is_file()
    sweeps = tmp_path / "s"
    assert main(["sweep", str(tmp_path / "oat.toml"), "--out", str(sweeps / "sensitivity_axle_friction"),
                 "--workers", "1"]) == 0
    assert main(["robustness", str(sweeps / "sensitivity_axle_friction"), "--out", str(tmp_path / "fig")]) == 0
    out = capsys.readouterr().out
    assert "adams_ratio: " in out and "axle_friction" in out
    for k in ("adams_ratio", "fl_fails", "smc_accuracy", "controllers"):
        assert (tmp_path / "fig" / f"sensitivity_{k}.png").is_file()


def test_cli_refuses_a_folder_without_a_summary(tmp_path, capsys):
    assert main(["robustness", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "DIR must be" in err
