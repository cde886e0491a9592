"""Figures: each draws on synthetic results, and what makes it readable is there.

Synthetic results follow each run's reference (plus a small per-run offset, so curves differ);
a drawing function's figure is caught just before it is saved (``figures._save``) and its
artists inspected: the reference in the legend, every axes labelled, failed runs in a panel of
their own, the 3-D helix panel large, runs of a custom scenario that differ in a parameter in
different colours and labels.
"""

from __future__ import annotations

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")

from pipesim.references import make_reference  # noqa: E402
from pipesim.results import Result  # noqa: E402
from pipesim.study import analysis, figures  # noqa: E402
from pipesim.study.scenarios import load_scenario, scenario_from_mapping  # noqa: E402


def _synthetic(spec, R, k, *, fail_at=None, n=201, t_end=0.5):
    t = np.linspace(0.0, t_end, n)
    r = make_reference(spec.reference).sample(t)
    zd, z = analysis.reference_axial(r, t, R)
    x = r[:, [0, 1, 3, 4]] + 1e-3 * (k + 1) * np.sin(t)[:, None]
    m = n if fail_at is None else int(np.searchsorted(t, fail_at)) + 1
    return Result(t=t[:m], x=x[:m], u=np.full((m, 2), 0.1 * (k + 1)), ref=r[:m],
                  channels={"z": z[:m] + 1e-4 * k * t[:m], "z_dot": zd[:m], "drag_force": np.zeros(m)},
                  status="ok" if fail_at is None else "failed",
                  failure_time=None if fail_at is None else float(t[m - 1]),
                  failure_cause="" if fail_at is None else "slip",
                  failure_message="" if fail_at is None else "the wheels slipped")


def _results(sc, failed=()):
    R = figures._pipe_radius(sc)
    return {s.id: _synthetic(s, R, k, fail_at=0.05 if s.id in failed else None) for k, s in enumerate(sc.runs)}


@pytest.fixture
def caught(monkeypatch):
    """Figures drawn in the test, by file stem (kept open for inspection)."""
    got = {}

    def catch(fig, out_dir, stem):      # the PNG only, at a low resolution: the test looks at the artists
        got[stem] = fig
        out_dir.mkdir(parents=True, exist_ok=True)
        png = out_dir / f"{stem}.png"
        fig.savefig(png, dpi=30, bbox_inches="tight")      # lays the figure out as the saved one
        return png

    monkeypatch.setattr(figures, "_save", catch)
    return got


def _legend_texts(fig):
    out = []
    for ax in fig.axes:
        if ax.get_legend() is not None:
            out += [t.get_text() for t in ax.get_legend().get_texts()]
    for leg in fig.legends:
        out += [t.get_text() for t in leg.get_texts()]
    return out


def test_mujoco_vs_analytic_has_reference_ylabels_and_a_difference_panel(tmp_path, caught):
    sc = load_scenario("adams_study", quick=True)
    png = figures.fig_mujoco_vs_analytic(sc, _results(sc, failed=("replay_corrected",)), tmp_path)
    assert png is not None and png.is_file()
    fig = caught["adams_study_mujoco_vs_analytic"]
    axes = [ax for ax in fig.axes]
    assert len(axes) == 9                                   # 3 rows x (replay, closed loop, difference)
    assert all(ax.get_ylabel() for ax in axes), [ax.get_ylabel() for ax in axes]
    legends = [ax.get_legend() for ax in axes if ax.get_legend() is not None]
    assert len(legends) == 3
    for leg in legends[:2]:                                  # the state columns name the reference
        assert "reference" in [t.get_text() for t in leg.get_texts()]
    diff = [t.get_text() for t in legends[2].get_texts()]
    assert diff == ["MuJoCo minus corrected model", "MuJoCo minus paper model"]
    # the difference panel draws MuJoCo minus each model: the synthetic offsets differ by 1e-3 sin t
    line = axes[2].get_lines()[1]
    assert np.nanmax(np.abs(line.get_ydata())) > 0


def test_fl_error_split_draws_failed_runs_apart_with_a_colour_key(tmp_path, caught):
    sc = load_scenario("adams_study", quick=True)
    failed = ("smc_paper", "fl_paper")
    png = figures.fig_fl_error_split(sc, _results(sc, failed=failed), tmp_path)
    assert png is not None and png.is_file()
    fig = caught["adams_study_fl_error_split"]
    rms_axes, fail_axes = fig.axes[:2], fig.axes[2:]
    mujoco = [s for s in sc.runs if s.plant == "mujoco"]
    for ax in rms_axes:                                     # only the finished runs on the RMS axes
        assert len(ax.patches) == len(mujoco) - len(failed)
        assert ax.get_yscale() == "log" and ax.get_ylabel().startswith("RMS")
    assert len(fail_axes) == 1
    ax = fail_axes[0]
    assert "failed" in ax.get_title()
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    assert ticks == ["SMC[paper], drag", "FL[paper], drag"]
    notes = [t.get_text() for t in ax.texts]
    assert len(notes) == 2 and all(n.startswith("failed at t = ") and "slip" in n for n in notes)
    assert {"SMC", "FL", "plant without drag"} <= set(_legend_texts(fig))


def test_fl_error_split_without_failures_has_no_failed_panel(tmp_path, caught):
    sc = load_scenario("adams_study", quick=True)
    figures.fig_fl_error_split(sc, _results(sc), tmp_path)
    assert len(caught["adams_study_fl_error_split"].axes) == 2


def test_helix_3d_panel_takes_half_the_figure(tmp_path, caught):
    sc = load_scenario("matlab_study", quick=True)
    png = figures.fig_helix(sc, _results(sc), tmp_path)
    assert png is not None and png.is_file()
    fig = caught["matlab_study_helix"]
    ax3 = [ax for ax in fig.axes if ax.name == "3d"]
    assert len(ax3) == 1
    pos = ax3[0].get_position()
    w, h = fig.get_size_inches()
    assert pos.width * w > 4.0 and pos.height * h > 4.0, (pos, w, h)    # was 2.9 in x 2.3 in
    assert all(ax.get_ylabel() for ax in fig.axes)


def test_custom_runs_that_differ_in_a_parameter_get_their_own_colour_and_label(tmp_path, caught):
    sc = scenario_from_mapping({
        "name": "mine", "title": "Payload study",
        "defaults": {"params": "table1", "t_end": 0.3},
        "runs": [{"id": "light", "controller": "smc"},
                 {"id": "heavy", "controller": "smc", "set": {"rotor_mass": 3.0}},
                 {"id": "named", "controller": "smc", "label": "my own label"}],
        "outputs": {"figures": ["states"]},
    })
    png = figures.fig_states(sc, _results(sc), tmp_path)
    assert png is not None
    fig = caught["mine_states"]
    runs = [ln for ln in fig.axes[0].get_lines() if ln.get_label() != "reference"]
    labels = [ln.get_label() for ln in runs]
    base = figures._auto_labels(sc)
    assert labels == [base["light"], base["heavy"], "my own label"]
    assert "rotor_mass = 3" in labels[1] and "rotor_mass = 3" not in labels[0] and "rotor_mass" in labels[0]
    looks = {(ln.get_color(), ln.get_linestyle()) for ln in runs}
    assert len(looks) == 3                                  # three runs, three looks
