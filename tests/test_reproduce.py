"""reproduce --quick: every figure, CSVs, and a report whose claims table has a row per claim."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from pipesim.study.claims import CLAIMS, COLUMNS, Study, evaluate_claims
from pipesim.errors import ConfigError
from pipesim.study.reproduce import STUDY_SCENARIOS, reproduce
from pipesim.study.scenarios import load_scenario
from pipesim.simulate import CSV_COLUMNS


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    return out, reproduce(out, quick=True, progress=False)


def test_every_figure_is_written_as_png_and_pdf(quick):
    out, info = quick
    from PIL import Image

    for name in STUDY_SCENARIOS:
        for kind in load_scenario(name).figures:
            png = out / "figures" / f"{name}_{kind}.png"
            assert png.is_file(), png
            assert (out / "figures" / f"{name}_{kind}.pdf").stat().st_size > 1000
            img = np.asarray(Image.open(png).convert("L"), dtype=float)
            assert img.shape[0] > 200 and img.shape[1] > 300
            assert img.std() > 5.0, f"{png} looks blank"
            assert info["figures"][name][kind] == png


def test_every_run_is_saved_as_csv(quick):
    out, info = quick
    for name in STUDY_SCENARIOS:
        for spec in load_scenario(name, quick=True).runs:
            rec = next(r for r in info["records"] if r.scenario == name and r.run_id == spec.id)
            if rec.status == "error":  # could not even run: listed in the report instead
                assert rec.message
                continue
            csv = out / name / spec.id / "results.csv"
            header = csv.read_text().splitlines()[0].split(",")
            # the standard columns first; the MuJoCo plant's channels after them
            assert tuple(header[:len(CSV_COLUMNS)]) == CSV_COLUMNS
            assert (len(header) > len(CSV_COLUMNS)) == (spec.plant == "mujoco")
            assert (out / name / spec.id / "manifest.json").is_file()


def test_validation_steps_are_recorded_like_runs(quick):
    """The steered comparison and the inverse dynamics are saved runs, and the claims read them."""
    out, info = quick
    for name in STUDY_SCENARIOS:
        for vspec in load_scenario(name, quick=True).validation:
            for rid in vspec.result_ids:
                rec = next(r for r in info["records"] if r.scenario == name and r.run_id == rid)
                assert rec.status == "ok", rec.message
                d = out / name / "validation" / rid
                header = (d / "results.csv").read_text().splitlines()[0].split(",")
                assert tuple(header[:len(CSV_COLUMNS)]) == CSV_COLUMNS   # the MuJoCo part adds its channels
                assert (d / "manifest.json").is_file()
    rows = {r.key: r for r in info["claims"]}
    assert "steered comparison" in rows["model_vs_adams"].values[0]
    assert rows["model_vs_adams"].verdict != "not checkable", rows["model_vs_adams"].why
    assert rows["inverse_dynamics"].verdict == "reproduced", rows["inverse_dynamics"].why


def test_report_has_a_row_per_claim(quick):
    out, info = quick
    md = (out / "report.md").read_text()
    assert "## Claims (smoke check)" in md      # a --quick report says its verdicts are not the study's
    table = md.split("## Claims", 1)[1].split("## The open question", 1)[0]
    rows = [ln for ln in table.splitlines() if re.match(r"^\| \d+ \|", ln)]
    assert len(rows) == len(info["claims"]) >= len(CLAIMS)
    for ln, row in zip(rows, info["claims"]):
        assert f"({row.verdict}, smoke check)" in ln and "**" not in ln
        assert row.verdict in ("reproduced", "not reproduced", "not checkable")
    for phrase in ("one tenth of FL", "about 2 N m", "10 N m (T_m) and 15 N m", "domain of attraction",
                   "0.5 m off after 10 s", "larger T_m", "order 1e-2"):
        assert phrase in table, phrase
    assert "not recoverable from the text" in table
    assert all(len(r.values) == len(COLUMNS) for r in info["claims"])
    assert "## The open question" in md and "share of the drag" in md


def test_report_captions_each_figure_from_the_registry(quick):
    out, info = quick
    md = (out / "report.md").read_text()
    assert "*states*: phi and alpha against the reference (paper Figs. 7-8)." in md
    assert "*states*: phi and alpha against the reference (paper Fig. 19)." in md


def test_html_report_embeds_every_figure(quick):
    out, info = quick
    html = (out / "report.html").read_text()
    n = sum(1 for figs in info["figures"].values() for p in figs.values() if p is not None)
    assert html.count("data:image/png;base64,") == n > 10
    assert "<table>" in html


def test_claim_values_come_from_the_runs(quick):
    """Doubling FL's phi error on MuJoCo changes the SMC/FL ratio the table reports."""
    out, info = quick
    sc = {n: load_scenario(n, quick=True) for n in STUDY_SCENARIOS}
    from pipesim.runs import execute

    res = {}
    for rid in ("smc_corrected", "fl_corrected"):
        res[rid] = execute(sc["adams_study"].run(rid))
    study = Study(results={"adams_study": res}, scenarios=sc, quick=True)
    row = next(r for r in evaluate_claims(study) if r.key == "adams_ratio")
    fl = res["fl_corrected"]
    x = fl.x.copy()
    x[:, 0] = fl.ref[:, 0] + 2.0 * (fl.x[:, 0] - fl.ref[:, 0])
    res2 = dict(res, fl_corrected=dataclasses.replace(fl, x=x))
    row2 = next(r for r in evaluate_claims(Study(results={"adams_study": res2}, scenarios=sc)) if r.key == "adams_ratio")
    r1 = float(re.search(r"phi ([0-9.e+-]+)", row.values[2]).group(1))
    r2 = float(re.search(r"phi ([0-9.e+-]+)", row2.values[2]).group(1))
    assert r2 == pytest.approx(r1 / 2, rel=1e-2)
    # and without runs the claim says so instead of inventing a value
    empty = next(r for r in evaluate_claims(Study(results={}, scenarios=sc)) if r.key == "adams_ratio")
    assert empty.verdict == "not checkable" and "not run" in empty.values[2]


def test_a_failing_run_keeps_what_it_computed(tmp_path):
    out = tmp_path / "fail"
    info = reproduce(out, quick=True, progress=False, scenarios=["fluid_vs_empty"], step_budget=40)
    rec = info["records"][0]
    assert rec.status == "failed: step budget"
    assert (out / "fluid_vs_empty" / rec.run_id / "results.csv").is_file()
    md = (out / "report.md").read_text()
    assert "did not finish" in md and "step budget" in md


def test_the_wall_time_safety_net_is_reported_apart(tmp_path):
    out = tmp_path / "wall"
    info = reproduce(out, quick=True, progress=False, scenarios=["fluid_vs_empty"], wall_limit=1e-9)
    assert info["records"][0].status == "failed: wall-time limit"
    md = (out / "report.md").read_text()
    assert "stopped by the wall-time safety net" in md and "no claim is judged on them" in md


def test_existing_folder_is_not_overwritten(tmp_path):
    (tmp_path / "x").write_text("keep")
    with pytest.raises(ConfigError, match="exists and is not empty; use --resume to keep its finished runs, or --force"):
        reproduce(tmp_path, quick=True, progress=False)
    from pipesim.cli.study import main

    assert main(["reproduce", "--out", str(tmp_path), "--quick", "--no-progress"]) == 2
    assert (tmp_path / "x").read_text() == "keep"


def test_cli_lists_scenarios(capsys):
    from pipesim.cli.study import main

    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in STUDY_SCENARIOS:
        assert name in out
    assert main(["reproduce"]) == 2
    assert "required: --out" in capsys.readouterr().err


def test_two_workers_give_the_one_worker_study(tmp_path):
    # the same runs on the process pool: every saved series and every claim row identical
    one = reproduce(tmp_path / "one", quick=True, progress=False, scenarios=["fluid_vs_empty"], workers=1)
    two = reproduce(tmp_path / "two", quick=True, progress=False, scenarios=["fluid_vs_empty"], workers=2)
    assert one["claims"] == two["claims"]
    same = lambda rs: [(r.run_id, r.status, r.summary.split(" simulated in")[0]) for r in rs]  # noqa: E731 - no wall time
    assert same(one["records"]) == same(two["records"])
    csvs = sorted(p.relative_to(tmp_path / "one") for p in (tmp_path / "one").rglob("results.csv"))
    assert csvs and all((tmp_path / "one" / p).read_bytes() == (tmp_path / "two" / p).read_bytes() for p in csvs)


def test_html_report_has_contents_and_coloured_verdicts(quick):
    out, info = quick
    html = (out / "report.html").read_text()
    assert "<nav><b>Contents</b>" in html and "href='#figures'" in html and "id='figures'" in html
    verdicts = {r.verdict for r in info["claims"]}
    for v in verdicts:
        assert f"class='v-{v.replace(' ', '-')} v-smoke'" in html      # a quick report: smoke-check cells


def test_a_custom_study_is_titled_for_itself_without_the_papers_claims(tmp_path):
    sc = tmp_path / "mine.toml"
    sc.write_text('name = "mine"\ntitle = "My PD study"\n[defaults]\nparams = "table1"\nt_end = 0.05\n'
                  '[[runs]]\nid = "a"\ncontroller = "smc"\n')
    info = reproduce(tmp_path / "o", quick=False, progress=False, scenarios=[str(sc)])
    md = (tmp_path / "o" / "report.md").read_text()
    assert md.startswith("# pipesim: My PD study") and "## Claims" not in md and info["claims"] == []
    assert "not checkable" not in md


def test_resume_keeps_a_run_only_under_the_same_step_budget(tmp_path):
    # a run computed under one step budget is not the run of another: --resume runs it again
    sc = tmp_path / "mine.toml"
    sc.write_text('name = "mine"\ntitle = "Budget study"\n[defaults]\nparams = "table1"\nt_end = 0.05\n'
                  '[[runs]]\nid = "a"\ncontroller = "smc"\n'
                  '[[validation]]\nid = "inv"\nstep = "inverse_dynamics"\nbase = "a"\nt_end = 0.05\n')
    out = tmp_path / "o"
    kept = lambda info: {r.run_id for r in info["records"] if "kept from the previous run" in r.message}  # noqa: E731
    first = reproduce(out, progress=False, scenarios=[str(sc)], step_budget=10**6)
    assert kept(first) == set()
    again = reproduce(out, progress=False, scenarios=[str(sc)], step_budget=10**6, resume=True)
    assert kept(again) == {"a", "inv_paper", "inv_corrected"}
    other = reproduce(out, progress=False, scenarios=[str(sc)], step_budget=2 * 10**6, resume=True)
    assert kept(other) == set()
    from pipesim.results import read_manifest

    assert read_manifest(out / "mine" / "a")["step_budget"] == 2 * 10**6



def test_resume_runs_again_a_run_whose_gains_file_changed(tmp_path):
    """An LQR run reading its gain from a file: --resume keeps it while the file is the same and
    runs it again once the file's contents change under the same name; the manifest records them."""
    import hashlib

    from pipesim.controllers.lqr import design_lqr
    from pipesim.dynamics import make_model
    from pipesim.params import load_params
    from pipesim.results import read_manifest

    K = design_lqr(make_model("corrected", load_params("table1"))).K
    g = tmp_path / "gains.npz"
    np.savez(g, K=K)
    sc = tmp_path / "mine.toml"
    sc.write_text('name = "mine"\ntitle = "Gains study"\n[defaults]\nparams = "table1"\nt_end = 0.05\n'
                  f'[[runs]]\nid = "a"\ncontroller = "lqr"\ncontroller_options = {{ gains_from = "{g}" }}\n')
    out = tmp_path / "o"
    kept = lambda info: {r.run_id for r in info["records"] if "kept from the previous run" in r.message}  # noqa: E731
    reproduce(out, progress=False, scenarios=[str(sc)], workers=1)
    assert kept(reproduce(out, progress=False, scenarios=[str(sc)], workers=1, resume=True)) == {"a"}
    np.savez(g, K=1.2 * K)
    assert kept(reproduce(out, progress=False, scenarios=[str(sc)], workers=1, resume=True)) == set()
    man = read_manifest(out / "mine" / "a")
    assert man["files"]["controller_options.gains_from"]["sha256"] == hashlib.sha256(g.read_bytes()).hexdigest()


def test_a_studys_sweep_members_run_under_its_step_budget(tmp_path):
    """The members of a scenario's [[sweeps]] get half a run's step budget: a member beyond it fails
    alone with cause 'step budget' where its run alone would stop; the member within it finishes."""
    import json

    from pipesim.runs import RunSpec, execute
    from pipesim.sweeps import read_summary

    (tmp_path / "grid.toml").write_text('name = "grid"\n[base]\nparams = "table1"\ncontroller = "smc"\n'
                                        '[[axes]]\nkey = "t_end"\nvalues = [0.005, 0.05]\n')
    sc = tmp_path / "mine.toml"
    sc.write_text('name = "mine"\n[defaults]\nparams = "table1"\nt_end = 0.05\n[[runs]]\nid = "a"\n'
                  'controller = "smc"\n[[sweeps]]\nid = "g"\nspec = "grid.toml"\n')
    info = reproduce(tmp_path / "o", progress=False, scenarios=[str(sc)], workers=1, step_budget=400)
    run = next(r for r in info["records"] if r.run_id == "a")
    assert run.status == "failed: step budget"                      # the single run: 28 evaluations per ms (7 RK4 substeps)
    rows = read_summary(tmp_path / "o" / "mine" / "sweeps" / "g" / "summary.csv")
    alone = execute(RunSpec(params="table1", controller="smc", t_end=0.05), step_budget=200)
    assert [(r["status"], r["failure_cause"]) for r in rows] == [("ok", ""), ("failed", "step budget")]
    assert float(rows[1]["t_reached"]) == pytest.approx(float(alone.t[-1])) and alone.failure_cause == "step budget"
    man = json.loads((tmp_path / "o" / "mine" / "sweeps" / "g" / "manifest.json").read_text())
    assert man["step_budget"] == 200

def test_a_study_without_the_papers_scenarios_reports_the_claims_its_runs_judge():
    """obstacle_bypass alone: its claims row (judged on its own runs) and no other; a study whose
    runs no claim reads: none."""
    from pipesim.study.report import own_claims

    assert [c.key for c in own_claims({"obstacle_bypass"})] == ["obstacle_bypass"]
    assert own_claims({"mine"}) == []


def test_a_study_runs_its_sweeps_the_same_on_one_and_two_workers(tmp_path):
    """A scenario's [[sweeps]] (a spec file beside it) run by the sweep engine: the summary is
    byte-identical on 1 and 2 workers, the run log lists the sweep, --resume keeps its members."""
    (tmp_path / "grid.toml").write_text(
        'name = "grid"\nbatch_size = 4\n[base]\nparams = "table1"\nreference = "eq50"\ncontroller = "smc"\n'
        'hold = "zoh"\nt_end = 0.05\n[[axes]]\nkey = "offset.phi"\nstart = -1.0\nstop = 1.0\nnum = 5\n'
        '[[axes]]\nkey = "offset.alpha"\nstart = -0.2\nstop = 0.2\nnum = 5\n')
    sc = tmp_path / "mine.toml"
    sc.write_text('name = "mine"\n[defaults]\nparams = "table1"\nt_end = 0.05\n[[runs]]\nid = "a"\ncontroller = "smc"\n'
                  '[[sweeps]]\nid = "g"\nspec = "grid.toml"\nnum = 3\n')
    one = reproduce(tmp_path / "one", progress=False, scenarios=[str(sc)], workers=1)
    two = reproduce(tmp_path / "two", progress=False, scenarios=[str(sc)], workers=2)
    s1 = (tmp_path / "one" / "mine" / "sweeps" / "g" / "summary.csv").read_bytes()
    assert s1 == (tmp_path / "two" / "mine" / "sweeps" / "g" / "summary.csv").read_bytes()
    assert len(s1.decode().splitlines()) == 1 + 9
    rec = next(r for r in one["records"] if r.run_id == "sweep:g")
    assert rec.status == "ok" and "9/9 members finished" in rec.message
    again = reproduce(tmp_path / "one", progress=False, scenarios=[str(sc)], workers=1, resume=True)
    rec = next(r for r in again["records"] if r.run_id == "sweep:g")
    assert rec.status == "ok"
    import json

    man = json.loads((tmp_path / "one" / "mine" / "sweeps" / "g" / "manifest.json").read_text())
    assert man["computed_this_session"] == 0 and man["finished_before"] == 9
