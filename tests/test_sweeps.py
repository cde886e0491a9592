"""Sweeps: spec refusals, identical numbers on every executor and worker count, resume after
kill -9, and a batch whose failing member leaves the others intact."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pipesim import load_params
from pipesim.cli.main import main
from pipesim.controllers import make_controller
from pipesim.dynamics import make_model
from pipesim.errors import ConfigError
from pipesim.plants import make_plant
from pipesim.references import make_reference
from pipesim.simulate import simulate, simulate_batch
from pipesim.study.scenarios import scenario_run_keys
from pipesim.sweeps import load_sweep, read_summary, run_sweep, sweep_from_mapping

ROOT = Path(__file__).resolve().parents[1]

# six analytic members, 0.1 s each: 2 controllers x 3 alpha offsets (one member diverges: Table 2
# LQR on the corrected model), vectorised in batches of 2
SMALL = """
name = "small"
seed = 3
batch_size = 2
[base]
t_end = 0.1
[[axes]]
key = "variant"
values = [{ name = "smc", controller = "smc" }, { name = "lqr2", controller = "lqr", controller_options = { gains = "table2" } }]
[[axes]]
key = "offset.alpha"
values = [-0.3, 0.0, 0.3]
"""


def _spec(tmp_path, text=SMALL, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _mapping(**over):
    d = {"name": "s", "base": {"t_end": 0.1}, "axes": [{"key": "offset.phi", "values": [0.0, 1.0]}]}
    d.update(over)
    return d


@pytest.mark.parametrize("over, words", [
    ({"axes": [{"key": "set.no_such_parameter", "values": [1.0]}]}, ["parameter 'no_such_parameter' is unknown"]),
    ({"axes": [{"key": "colour", "values": [1]}]}, ["axis 1: key 'key'", "'colour'"]),
    ({"axes": [{"key": "t_end", "start": 1.0, "stop": 1.0, "num": 3}]}, ["axis 't_end'", "an empty range"]),
    ({"axes": [{"key": "set.mass", "dist": "uniform", "low": 2.0, "high": 1.0}], "samples": 3}, ["an empty range"]),
    ({"axes": [{"key": "flow_speed", "dist": "normal", "mean": 1.0, "std": 1.0}]}, ["need key 'samples'"]),
    ({"base": {"plant": "mujoco", "t_end": 0.1}, "axes": [{"key": "hold", "values": ["zoh", "continuous"]}]},
     ["member 1 (hold = 'continuous')", "needs plant 'analytic'"]),
    ({"axes": [{"key": "offset.alpha", "values": [0.0, 1.6]}]}, ["member 1", "singular"]),
    ({"colour": 1}, ["key 'colour' is unknown"]),
])
def test_refused_specs_name_the_key_before_running(over, words):
    with pytest.raises(ConfigError) as err:
        sweep_from_mapping(_mapping(**over))
    msg = str(err.value)
    assert "\n" not in msg and all(w in msg for w in words), msg


def test_cli_refusal_is_one_line_exit_2(tmp_path, capsys):
    bad = _spec(tmp_path, SMALL.replace("[-0.3, 0.0, 0.3]", "[]"))
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "non-empty list" in err and not (tmp_path / "o").exists()


def test_shipped_specs_validate_with_their_quick_forms():
    for name in ("doa_matlab", "doa_paper", "doa_mujoco", "doa_adams", "montecarlo_adams"):
        full = load_sweep(name, scenario_run=scenario_run_keys)
        quick = load_sweep(name, quick=True, scenario_run=scenario_run_keys)
        assert 0 < len(quick.members) < len(full.members)


def test_same_numbers_on_pool_1_and_2_workers_and_dask_localcluster(tmp_path):
    pytest.importorskip("distributed")
    spec = load_sweep(_spec(tmp_path))
    outs = []
    for k, (workers, sched) in enumerate([(1, None), (2, None), (2, "local")]):
        res = run_sweep(spec, tmp_path / f"o{k}", workers=workers, scheduler=sched)
        assert res.complete and res.done == 6
        outs.append((tmp_path / f"o{k}" / "summary.csv").read_bytes())
    assert outs[0] == outs[1] == outs[2]
    rows = read_summary(tmp_path / "o0" / "summary.csv")
    assert [r["variant"] for r in rows] == ["smc"] * 3 + ["lqr2"] * 3
    # Table 2's LQR diverges on the corrected model (see the claims); SMC reaches its horizon
    assert {r["status"] for r in rows[:3]} == {"ok"} and {r["status"] for r in rows[3:]} == {"failed"}
    assert {r["outcome"] for r in rows[3:]} <= {"diverged", "singular limit"}
    assert "time" not in rows[0] and "wall" not in ",".join(rows[0])


def test_batch_member_matches_its_single_run(tmp_path):
    # a batched member (simulate_batch) against the same RunSpec through execute(): rounding only
    from pipesim.runs import execute

    spec = load_sweep(_spec(tmp_path))
    run_sweep(spec, tmp_path / "o", workers=1, keep_series=True)
    rows = read_summary(tmp_path / "o" / "summary.csv")
    single = execute(spec.members[0].run).summary()
    assert float(rows[0]["phi_err_rms"]) == pytest.approx(single["phi_err_rms"], rel=1e-9)
    assert float(rows[0]["T_m_max"]) == pytest.approx(single["T_m_max"], rel=1e-9)
    assert (tmp_path / "o" / "series" / "m000000" / "results.csv").is_file()


def test_sweep_files_are_created_as_the_umask_says_like_every_other_output(tmp_path):
    """The sweep's files (summary, manifest, member records) are written atomically with the
    permissions ``open`` would give under the umask, not the temporary file's owner-only 0600."""
    old = os.umask(0o022)
    try:
        run_sweep(load_sweep(_spec(tmp_path)), tmp_path / "o", workers=1)
    finally:
        os.umask(old)
    files = [tmp_path / "o" / "summary.csv", tmp_path / "o" / "manifest.json",
             *sorted((tmp_path / "o" / "members").glob("*.json"))]
    assert len(files) == 8
    assert {f.stat().st_mode & 0o777 for f in files} == {0o644}
    assert not list((tmp_path / "o").rglob(".*tmp*"))       # no temporary file left behind


def test_kill_9_then_resume_recomputes_nothing_and_loses_nothing(tmp_path):
    # one member per task (batch_size 1); the three LQR members fail within milliseconds, the three
    # SMC ones take ~1 s each: killed once four are on disk, two SMC members are left to run
    text = (SMALL.replace("batch_size = 2", "batch_size = 1").replace("t_end = 0.1", "t_end = 1.5")
            .replace('values = [{ name = "smc", controller = "smc" }, { name = "lqr2", controller = "lqr", '
                     'controller_options = { gains = "table2" } }]',
                     'values = [{ name = "lqr2", controller = "lqr", controller_options = { gains = "table2" } }, '
                     '{ name = "smc", controller = "smc" }]'))
    assert "batch_size = 1" in text and text.index('"lqr2"') < text.index('"smc"')
    spec_file = _spec(tmp_path, text)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "pipesim", "sweep", str(spec_file), "--out", str(out),
                             "--workers", "1", "--no-progress"], env=env, start_new_session=True)
    deadline = time.time() + 60
    while time.time() < deadline and len(list((out / "members").glob("*.json"))) < 4:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {p.name: p.read_bytes() for p in (out / "members").glob("*.json")}
    assert 4 <= len(before) < 6, f"the kill must land mid-sweep, found {len(before)} members on disk"
    spec = load_sweep(spec_file)
    res = run_sweep(spec, out, workers=1, resume=True)
    assert res.complete and res.computed == 6 - len(before)
    assert all((out / "members" / n).read_bytes() == b for n, b in before.items())  # not recomputed
    ref = run_sweep(spec, tmp_path / "whole", workers=1)
    assert ref.complete
    assert (out / "summary.csv").read_bytes() == (tmp_path / "whole" / "summary.csv").read_bytes()
    with pytest.raises(ConfigError, match="not empty; --resume"):
        run_sweep(spec, out)
    with pytest.raises(ConfigError, match="holds another sweep"):
        run_sweep(load_sweep(spec_file, quick=True), out, resume=True)



def test_resume_runs_again_the_members_whose_gains_file_changed(tmp_path):
    # the member key covers the contents of the LQR's gains_from file, not only its name
    from pipesim.controllers.lqr import design_lqr

    K = design_lqr(make_model("corrected", load_params("table1"))).K
    g = tmp_path / "gains.npz"
    np.savez(g, K=K)
    spec_file = _spec(tmp_path, f'name = "g"\n[base]\nt_end = 0.05\ncontroller = "lqr"\n'
                                f'controller_options = {{ gains_from = "{g}" }}\n'
                                '[[axes]]\nkey = "offset.phi"\nvalues = [0.0, 0.1]\n')
    out = tmp_path / "o"
    assert run_sweep(load_sweep(spec_file), out, workers=1).computed == 2
    assert run_sweep(load_sweep(spec_file), out, workers=1, resume=True).computed == 0
    np.savez(g, K=1.2 * K)
    res = run_sweep(load_sweep(spec_file), out, workers=1, resume=True)
    assert res.complete and res.computed == 2


def test_members_stop_on_the_step_budget_where_their_runs_alone_would(tmp_path):
    # batched (rk4) and single (RK45) members, short (within the budget) and long (beyond it): a
    # member beyond the budget fails alone with cause 'step budget' at the instant execute() stops
    # it; the others reach their horizon. Budget 150 right-hand-side evaluations: Table 1's rk4 at
    # 7 substeps uses 140 over 0.005 s and 308 over 0.02 s; RK45 52 and 172
    from pipesim.runs import execute
    from pipesim.sweeps.engine import _finished
    from pipesim.sweeps.tasks import make_tasks, run_task

    spec_file = _spec(tmp_path, 'name = "b"\n[base]\nt_end = 0.02\n'
                                '[[axes]]\nkey = "variant"\nvalues = [{ name = "rk4" }, '
                                '{ name = "rk45", plant_options = { integrator = "RK45" } }]\n'
                                '[[axes]]\nkey = "t_end"\nvalues = [0.005, 0.02]\n'
                                '[[axes]]\nkey = "offset.phi"\nvalues = [0.0, 0.1]\n')
    spec = load_sweep(spec_file)
    tasks = make_tasks(spec.members, spec.batch_size, (0.05, 0.05), step_budget=150)
    assert sorted(len(t["members"]) for t in tasks if t["batch"]) == [2, 2]      # the rk4 members: batched
    got = {r["index"]: r["metrics"] for t in tasks for r in run_task(t)}
    for m in spec.members:
        alone = execute(m.run, step_budget=150)
        assert (got[m.index]["status"], got[m.index]["failure_cause"]) == (alone.status, alone.failure_cause)
        assert got[m.index]["t_reached"] == pytest.approx(float(alone.t[-1]), abs=1e-12)
    causes = {(m.inputs["variant"], m.inputs["t_end"]): got[m.index]["failure_cause"] for m in spec.members}
    assert causes == {("rk4", 0.005): "", ("rk4", 0.02): "step budget", ("rk45", 0.005): "",
                      ("rk45", 0.02): "step budget"}
    # the engine passes the budget on, records it, and keeps a member only under the same budget
    out = tmp_path / "o"
    res = run_sweep(spec, out, workers=1, step_budget=150)
    rows = read_summary(out / "summary.csv")
    assert res.complete and [r["failure_cause"] for r in rows] == [got[m.index]["failure_cause"] for m in spec.members]
    assert run_sweep(spec, out, workers=1, resume=True, step_budget=150).computed == 0
    assert len(_finished(out, spec, 150)) == 8 and _finished(out, spec, None) == {} == _finished(out, spec, 200)
    with pytest.raises(ConfigError, match=r"run_sweep\(step_budget=...\) must be an integer >= 1 or None, got 0"):
        run_sweep(spec, tmp_path / "p", step_budget=0)
    # the command line: the same budget from pipesim sweep --step-budget, a bad one refused in one line
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "c"), "--workers", "1", "--step-budget", "150",
                 "--no-progress"]) == 0
    assert [r["failure_cause"] for r in read_summary(tmp_path / "c" / "summary.csv")] == \
        [r["failure_cause"] for r in rows]
    for flag, value in (("--step-budget", "1.5"), ("--wall-limit", "-1")):
        assert main(["sweep", str(spec_file), "--out", str(tmp_path / "d"), flag, value]) == 2
        assert not (tmp_path / "d").exists()


def test_members_stopped_by_the_wall_time_limit_are_listed_and_run_again_on_resume(tmp_path):
    from pipesim.sweeps.engine import _finished

    spec = load_sweep(_spec(tmp_path, 'name = "w"\nbatch_size = 2\n[base]\nt_end = 0.02\n'
                                      '[[axes]]\nkey = "offset.phi"\nvalues = [0.0, 0.1, 0.2]\n'))
    res = run_sweep(spec, tmp_path / "o", workers=1, wall_limit=0.0)
    rows = read_summary(tmp_path / "o" / "summary.csv")
    assert res.complete and {r["failure_cause"] for r in rows} == {"wall-time limit"}   # a batch and a single run
    assert _finished(tmp_path / "o", spec) == {}        # machine-dependent: computed again by resume

def test_failing_batch_member_leaves_the_others_intact():
    p = load_params("table1")
    ref = make_reference("eq50")
    mk = lambda: make_controller("smc", model=make_model("corrected", p))  # noqa: E731
    # member 1 starts with alpha 1.56 rad racing towards the singular limit (pi/2 - 1e-3)
    x0 = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.56, 20.0], [0.5, 0.0, 0.2, 0.0]])
    b = simulate_batch(make_plant("analytic", p), mk(), ref, t_end=0.3, x0=x0)
    assert b.member_status == ("ok", "failed", "ok")
    assert b.member_failure_cause[1] == "alpha reached the singular limit"
    for i in range(3):
        r = simulate(make_plant("analytic", p), mk(), ref, t_end=0.3, x0=x0[i])
        assert r.status == b.member_status[i] and len(r.t) == b.member_rows[i]
        m = b.member(i)
        # same arithmetic on numpy arrays and on floats: rounding only (1e-9 after 0.3 s)
        np.testing.assert_allclose(m.x, r.x, rtol=0, atol=1e-9)
        if r.status != "ok":
            assert m.failure_time == pytest.approx(r.failure_time, abs=1e-12)
            assert np.isnan(b.x[b.member_rows[i]:, i]).all()


def test_doa_extent_is_contiguous_from_the_origin():
    from pipesim.sweeps.doa import _extent

    v = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    assert _extent(v, np.array([True, True, True, True, True])) == np.inf
    assert _extent(v, np.array([False, True, True, True, False])) == 1.0
    # attracted again at -2 beyond a failure at -1: the domain ends at the failure, and its
    # smaller side decides
    assert _extent(v, np.array([True, False, True, True, True])) == 0.0
    assert _extent(v, np.array([True, True, False, True, True])) == 0.0


def test_overshoot_metric_and_max_num_cap():
    import numpy as np

    from pipesim.study.scenarios import scenario_run_keys
    from pipesim.sweeps.metrics import overshoot_of
    from pipesim.sweeps.spec import load_sweep

    assert overshoot_of(np.array([1.0, 0.5, -0.2, 0.0])) == 0.2
    assert overshoot_of(np.array([-2.0, -1.0, 0.0])) == 0.0
    assert overshoot_of(np.array([0.0, 0.0])) == 0.0
    full = load_sweep("doa_matlab", scenario_run=scenario_run_keys)
    cap = load_sweep("doa_matlab", scenario_run=scenario_run_keys, max_num=5)
    assert len(full.members) == 3 * 2 * 33 * 33 and len(cap.members) == 3 * 2 * 5 * 5
    assert cap.digest() != full.digest()
    phis = sorted({m.inputs["offset.phi"] for m in cap.members})
    assert phis == [-20.0, -10.0, 0.0, 10.0, 20.0]
    # the quick form's t_end fixes the t_end axis
    quick = load_sweep("doa_mujoco", quick=True, scenario_run=scenario_run_keys)
    assert {m.inputs["t_end"] for m in quick.members} == {0.2} and len(quick.members) == 27


def test_committed_doa_tables_agree_with_their_cells():
    """docs/doa: the extents and the horizon check recomputed from the committed cells (a sample)."""
    import csv
    from pathlib import Path

    from pipesim.study.claims import Sweep, _doa

    docs = Path(__file__).resolve().parents[1] / "docs" / "doa"
    with open(docs / "doa_extent.csv", encoding="utf-8") as fh:
        ext = {(r["sweep"], r["variant"]): r for r in csv.DictReader(fh)}
    with open(docs / "doa_matlab_cells.csv", encoding="utf-8") as fh:
        cells = list(csv.DictReader(fh))
    assert len(cells) == 3 * 2 * 33 * 33
    for r in cells:     # the cells file keeps what the extents read; status follows from the outcome
        r["status"] = "ok" if r["outcome"] in ("attracted", "not attracted") else "failed"
    spec = load_sweep("doa_matlab", scenario_run=scenario_run_keys)
    for v in ("smc_corrected", "lqr_computed_corrected"):
        d = _doa(Sweep(spec, cells), v)
        e = ext["doa_matlab", v]
        assert (d["attracted"], d["converging"], d["failed"]) == (int(e["attracted"]), int(e["converging"]),
                                                                  int(e["failed"]))
        assert d["phi_att"] == float(e["phi_attracted"]) and d["alpha_att"] == float(e["alpha_attracted"])
