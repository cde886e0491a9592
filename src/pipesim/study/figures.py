"""The paper's figures from pipesim runs: matplotlib (Agg), PNG and PDF, one style throughout.

Every figure function takes the scenario (:class:`~pipesim.study.scenarios.Scenario`), the results of
its runs (``{run id: Result}``; missing or failed runs are drawn as far as they got, marked
"failed at t = ..."), and an output folder, writes ``<stem>.png`` and ``<stem>.pdf`` and returns
the PNG path. :func:`make_figures` draws the kinds a scenario lists in ``outputs.figures``;
the kinds, their functions and paper figures are registered in :mod:`pipesim.study.figure_registry`. Panels are grouped by plant: the paper's equations, the corrected
model, MuJoCo (a run's first tag among ``paper``, ``corrected``, ``mujoco``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipesim.study import analysis  # noqa: E402

from pipesim.study.figure_registry import FIGURE_KINDS, figure_function, paper_reference  # noqa: E402

__all__ = ["FIGURE_KINDS", "make_figures", "STYLE"]

#: The one style of every figure.
STYLE = {
    "figure.dpi": 110, "savefig.dpi": 130, "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9,
    "legend.fontsize": 7, "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.grid": True,
    "grid.alpha": 0.3, "lines.linewidth": 1.3, "axes.spines.top": False, "axes.spines.right": False,
}
_GROUPS = ("paper", "corrected", "mujoco")
_GROUP_TITLE = {"paper": "paper model (Eqs. 14-16)", "corrected": "corrected model", "mujoco": "MuJoCo plant",
                "runs": "runs"}
_REF_STYLE = {"color": "k", "linestyle": "--", "linewidth": 1.0, "label": "reference"}


def _paper_ref(scenario, kind: str) -> str:
    ref = paper_reference(kind, scenario.paper_figures)
    return f" ({ref})" if ref else ""


def _color(run_id: str) -> str:
    """One colour per controller kind, the same in every figure."""
    table = (("lqr_table2", "tab:red"), ("lqr_noff", "tab:purple"), ("lqr", "tab:green"),
             ("smc_empty", "tab:gray"), ("smc_water", "tab:cyan"), ("smc_flow", "tab:blue"),
             ("smc", "tab:blue"), ("fl", "tab:orange"), ("replay_corrected", "tab:green"),
             ("replay_paper", "tab:red"))
    for prefix, c in table:
        if run_id.startswith(prefix):
            return c
    return "tab:brown"


def _linestyle(spec) -> str:
    if "nodrag" in spec.tags or "empty" in spec.tags:
        return "--"
    if "paper" in spec.id and spec.plant == "mujoco":
        return ":"
    return "-"


def _group(spec) -> str:
    for g in _GROUPS:
        if g in spec.tags:
            return g
    return {"mujoco": "mujoco"}.get(spec.plant, spec.model if spec.plant == "analytic" else "runs")


def _label(spec, res) -> str:
    lab = spec.label
    if res is not None and not res.ok:
        lab += f" (failed at t = {res.failure_time:.3g} s)"
    return lab


def _save(fig, out_dir: Path, stem: str) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    png = out_dir / f"{stem}.png"
    fig.savefig(png, bbox_inches="tight")
    fig.savefig(out_dir / f"{stem}.pdf", bbox_inches="tight")
    plt.close(fig)
    return png


def _runs_by_group(scenario, results, *, exclude_tags=("replay",)):
    groups: dict[str, list] = {}
    for spec in scenario.runs:
        if any(t in spec.tags for t in exclude_tags):
            continue
        res = results.get(spec.id)
        if res is None or len(res.t) == 0:
            continue
        groups.setdefault(_group(spec), []).append((spec, res))
    order = [g for g in (*_GROUPS, "runs") if g in groups]
    return [(g, groups[g]) for g in order]


def _longest(items):
    return max(items, key=lambda sr: len(sr[1].t))[1]


def _pipe_radius(scenario) -> float:
    """Inner radius [m] of the first run's pipe (the wheels' contact radius)."""
    from pipesim.pipe import Pipe
    from pipesim.study.scenarios import build_params

    run = scenario.runs[0]
    return Pipe.parse(run.pipe).radius_for(build_params(run))


def _grid(nrows, ncols, *, w=4.0, h=2.3, sharex=True):
    fig, axes = plt.subplots(nrows, ncols, figsize=(w * ncols, h * nrows + 0.9), squeeze=False, sharex=sharex,
                             layout="constrained")
    return fig, axes


def _finish(fig, title: str):
    fig.suptitle(title, fontsize=10)


# ---- time-series panels -------------------------------------------------------------------------

def _limits(values: list[np.ndarray], *, log: bool):
    """Axis limits spanning the given curves (finite values only), with a 5 % margin; None if empty."""
    v = np.concatenate([np.ravel(x) for x in values]) if values else np.array([])
    v = v[np.isfinite(v)]
    if log:
        v = v[v > 0]
    if v.size == 0:
        return None
    lo, hi = float(v.min()), float(v.max())
    if log:
        return lo / 2.0, hi * 2.0
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi), 1e-12) * 0.05
    return lo - pad, hi + pad


def _legend_below(ax, ncol: int = 1):
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.28), ncol=ncol, frameon=False)


def _series_figure(scenario, results, out_dir, stem, title, rows, *, log=False, filt=None):
    """Rows of ``(ylabel, fn(res) -> y, ref_fn(res) -> y or None)``; columns = plant groups.

    The y range spans the reference and the runs that finished (a run that diverges leaves the
    axes rather than flattening the others); legends sit under each column.
    """
    with plt.rc_context(STYLE):
        groups = _runs_by_group(scenario, results)
        if filt is not None:
            groups = [(g, [sr for sr in items if filt(sr[0])]) for g, items in groups]
            groups = [(g, items) for g, items in groups if items]
        if not groups:
            return None
        fig, axes = _grid(len(rows), len(groups))
        for j, (g, items) in enumerate(groups):
            for i, (ylabel, fn, ref_fn) in enumerate(rows):
                ax = axes[i, j]
                span = []
                if ref_fn is not None:
                    r = _longest(items)
                    yr = ref_fn(r)
                    ax.plot(r.t, yr, **_REF_STYLE, zorder=5)
                    span.append(np.abs(yr) if log else yr)
                for k, (spec, res) in enumerate(items):
                    y = np.asarray(fn(res), dtype=float)
                    if log:
                        y = np.abs(y)
                        y = np.where(y > 0, y, np.nan)
                    ax.plot(res.t, y, color=_color(spec.id), linestyle=_linestyle(spec),
                            linewidth=max(0.9, 2.6 - 0.45 * k), label=_label(spec, res))
                    if res.ok:
                        span.append(y)
                if not span:
                    span = [np.asarray(fn(res), dtype=float) for _, res in items]
                lim = _limits(span, log=log)
                if log:
                    ax.set_yscale("log")
                if lim is not None and lim[0] < lim[1]:
                    ax.set_ylim(*lim)
                ax.set_ylabel(ylabel)
                if i == 0:
                    ax.set_title(_GROUP_TITLE.get(g, g))
                if i == len(rows) - 1:
                    ax.set_xlabel("time t [s]")
            _legend_below(axes[-1, j])
        _finish(fig, title)
        return _save(fig, out_dir, stem)


def fig_states(scenario, results, out_dir):
    """Figs. 7-8 (MATLAB study) and 19 (ADAMS study): phi and alpha against the reference."""
    rows = [("rotor angle phi [rad]", lambda r: r.x[:, 0], lambda r: r.ref[:, 0]),
            ("steering angle alpha [rad]", lambda r: r.x[:, 2], lambda r: r.ref[:, 3])]
    return _series_figure(scenario, results, out_dir, f"{scenario.name}_states",
                          f"{scenario.title}: states{_paper_ref(scenario, 'states')}", rows)


def fig_inputs(scenario, results, out_dir):
    """Figs. 9-10: the inputs T_m and T_s."""
    rows = [("motor torque T_m [N m]", lambda r: r.u[:, 0], None),
            ("steering torque T_s [N m]", lambda r: r.u[:, 1], None)]
    return _series_figure(scenario, results, out_dir, f"{scenario.name}_inputs",
                          f"{scenario.title}: inputs{_paper_ref(scenario, 'inputs')}", rows)


def fig_errors(scenario, results, out_dir):
    """Figs. 11-12 and 20: tracking errors |phi - phi_d|, |alpha - alpha_d| (log scale)."""
    rows = [("|phi - phi_d| [rad]", lambda r: r.errors()[:, 0], None),
            ("|alpha - alpha_d| [rad]", lambda r: r.errors()[:, 1], None)]
    return _series_figure(scenario, results, out_dir, f"{scenario.name}_errors",
                          f"{scenario.title}: tracking errors{_paper_ref(scenario, 'errors')}", rows, log=True)


def fig_joint_space(scenario, results, out_dir):
    """Fig. 5: the four joint-space states of the SMC runs with the reference."""
    rows = [("phi [rad]", lambda r: r.x[:, 0], lambda r: r.ref[:, 0]),
            ("phi' [rad/s]", lambda r: r.x[:, 1], lambda r: r.ref[:, 1]),
            ("alpha [rad]", lambda r: r.x[:, 2], lambda r: r.ref[:, 3]),
            ("alpha' [rad/s]", lambda r: r.x[:, 3], lambda r: r.ref[:, 4])]
    return _series_figure(scenario, results, out_dir, f"{scenario.name}_joint_space",
                          f"{scenario.title}: joint-space responses of SMC (paper Fig. 5)", rows,
                          filt=lambda s: s.controller == "smc")


def fig_axial_velocity(scenario, results, out_dir):
    """Fig. 4: the axial velocity z' of the robot's centre."""
    R = _pipe_radius(scenario)
    rows = [("axial velocity z' [m/s]", lambda r: r.channels["z_dot"],
             lambda r: analysis.reference_axial(r.ref, r.t, R)[0])]
    return _series_figure(scenario, results, out_dir, f"{scenario.name}_axial_velocity",
                          f"{scenario.title}: axial velocity (paper Fig. 4)", rows,
                          filt=lambda s: s.controller == "smc")


def fig_wheel_path_error(scenario, results, out_dir):
    """Fig. 15's claim: distance of the wheel from the reference wheel on the unrolled wall."""
    R = _pipe_radius(scenario)
    rows = [("wheel path error [m]", lambda r: analysis.wheel_path_error(r, R), None)]
    return _series_figure(scenario, results, out_dir, f"{scenario.name}_wheel_path_error",
                          f"{scenario.title}: wheel path error on the wall (paper Fig. 15)", rows, log=True)


def fig_fluid_input(scenario, results, out_dir):
    """Fig. 16: (a) phi and (b) T_m with and without flow, SMC."""
    rows = [("(a) rotor angle phi [rad]", lambda r: r.x[:, 0], lambda r: r.ref[:, 0]),
            ("(b) motor torque T_m [N m]", lambda r: r.u[:, 0], None)]
    return _series_figure(scenario, results, out_dir, f"{scenario.name}_fluid_input",
                          f"{scenario.title}: rotor angle and motor torque with and without flow (paper Fig. 16)", rows)


# ---- helix, inverse dynamics, comparisons --------------------------------------------------------

def fig_helix(scenario, results, out_dir):
    """Figs. 3 and 15: the wheel's helix on the pipe wall (3-D) and the unrolled wall (arc R phi against z)."""
    R = _pipe_radius(scenario)
    with plt.rc_context(STYLE):
        groups = _runs_by_group(scenario, results)
        if not groups:
            return None
        fig = plt.figure(figsize=(4.0 * (1 + len(groups)), 4.6), layout="constrained")
        ax3 = fig.add_subplot(1, 1 + len(groups), 1, projection="3d")
        ref_res = _longest([sr for _, items in groups for sr in items])
        _, zr = analysis.reference_axial(ref_res.ref, ref_res.t, R)
        x, y, z, _ = analysis.wheel_wall_path(ref_res.ref[:, 0], zr, R)
        ax3.plot(x, y, z, color="k", linewidth=1.0, label="reference wheel")
        th = np.linspace(0, 2 * np.pi, 60)
        for zz in (0.0, float(np.nanmax(z))):
            ax3.plot(R * np.cos(th), R * np.sin(th), np.full_like(th, zz), color="0.7", linewidth=0.6)
        for g, items in groups:
            for spec, res in items:
                if spec.controller == "smc" and res.ok:
                    xs, ys, zs, _ = analysis.wheel_wall_path(res.x[:, 0], res.channels["z"], R)
                    ax3.plot(xs, ys, zs, color=_color(spec.id), linewidth=0.8, alpha=0.8, label=spec.label)
                    break
        ax3.set_xlabel("x [m]")
        ax3.set_ylabel("y [m]")
        ax3.set_zlabel("z [m]")
        ax3.set_title("wheel on the pipe wall (Fig. 3)")
        _legend_below(ax3)
        for j, (g, items) in enumerate(groups):
            ax = fig.add_subplot(1, 1 + len(groups), 2 + j)
            r = _longest(items)
            _, zr = analysis.reference_axial(r.ref, r.t, R)
            ax.plot(R * r.ref[:, 0], zr, **_REF_STYLE)
            for spec, res in items:
                ax.plot(R * res.x[:, 0], res.channels["z"], color=_color(spec.id), linestyle=_linestyle(spec),
                        label=_label(spec, res))
            ax.set_xlabel("arc on the wall R phi [m]")
            ax.set_ylabel("axial position z [m]")
            ax.set_title(f"unrolled wall, {_GROUP_TITLE.get(g, g)} (Fig. 15)")
            _legend_below(ax)
        _finish(fig, f"{scenario.title}: path of a wheel on the wall")
        return _save(fig, out_dir, f"{scenario.name}_helix")


def fig_inverse_dynamics(scenario, results, out_dir):
    """Fig. 6: inputs from the inverse dynamics along the reference, no disturbance, both models.

    Draws the results of the scenario's ``inverse_dynamics`` validation step
    (:mod:`pipesim.study.steps`): ``<id>_paper`` and ``<id>_corrected``; None if it did not run.
    """
    steps = [v for v in scenario.validation if v.step == "inverse_dynamics"]
    if not steps:
        return None
    vspec = steps[0]
    curves = [(name, color, results.get(f"{vspec.id}_{name}")) for name, color in
              (("paper", "tab:red"), ("corrected", "tab:blue"))]
    curves = [(n, c, r) for n, c, r in curves if r is not None and len(r.t)]
    if not curves:
        return None
    with plt.rc_context(STYLE):
        fig, axes = _grid(2, 1, w=5.0)
        for name, color, res in curves:
            axes[0, 0].plot(res.t, res.u[:, 0], color=color, label=f"{name} model")
            axes[1, 0].plot(res.t, res.u[:, 1], color=color, label=f"{name} model")
        axes[0, 0].set_ylabel("motor torque T_m [N m]")
        axes[1, 0].set_ylabel("steering torque T_s [N m]")
        axes[1, 0].set_yscale("symlog", linthresh=1e-6)
        axes[1, 0].set_xlabel("time t [s]")
        axes[0, 0].legend()
        base = scenario.run(vspec.base)
        _finish(fig, f"{scenario.title}: inverse-dynamics inputs along {base.reference} "
                     f"({paper_reference('inverse_dynamics', scenario.paper_figures) or 'paper Fig. 6'})")
        return _save(fig, out_dir, f"{scenario.name}_inverse_dynamics")


def fig_mujoco_vs_analytic(scenario, results, out_dir):
    """MuJoCo against the analytic models on the same axes.

    Left: the inputs SMC applied on MuJoCo, replayed open loop on the analytic models (runs with
    ``inputs_from``). Right: SMC closed loop on each plant (MuJoCo and the analytic plants, with the drag).
    """
    replays = [s for s in scenario.runs if s.inputs_from and s.id in results]
    closed = [s for s in scenario.runs if s.controller == "smc" and not s.inputs_from and "drag" in s.tags
              and s.id in results and (s.plant == "analytic" or s.controller_model == "corrected")]
    if not replays and not closed:
        return None
    rows = [("phi [rad]", lambda r: r.x[:, 0]), ("alpha [rad]", lambda r: r.x[:, 2]),
            ("axial position z [m]", lambda r: r.channels["z"])]
    plant_color = {"mujoco": "k", "corrected": "tab:green", "paper": "tab:red"}
    with plt.rc_context(STYLE):
        fig, axes = _grid(len(rows), 2, w=4.6)
        src_id = replays[0].inputs_from if replays else None
        for i, (ylabel, fn) in enumerate(rows):
            ax = axes[i, 0]
            if src_id in results:
                src = results[src_id]
                ax.plot(src.t, fn(src), color="k", linewidth=2.2, alpha=0.6, label=_label(scenario.run(src_id), src))
            for s in replays:
                res = results[s.id]
                ax.plot(res.t, fn(res), color=_color(s.id), linestyle="--", label=_label(s, res))
            ax.set_ylabel(ylabel)
            ax = axes[i, 1]
            ref_done = False
            for s in closed:
                res = results[s.id]
                if not ref_done and i < 2:
                    ax.plot(res.t, res.ref[:, 0 if i == 0 else 3], **_REF_STYLE)
                    ref_done = True
                key = "mujoco" if s.plant == "mujoco" else s.model
                ax.plot(res.t, fn(res), color=plant_color.get(key, "tab:brown"),
                        linestyle="-" if key == "mujoco" else "--", label=_label(s, res))
        axes[0, 0].set_title("same inputs, open loop (MuJoCo SMC's)")
        axes[0, 1].set_title("SMC closed loop on each plant")
        for j in range(2):
            axes[-1, j].set_xlabel("time t [s]")
            _legend_below(axes[-1, j])
        _finish(fig, f"{scenario.title}: MuJoCo against the analytic models")
        return _save(fig, out_dir, f"{scenario.name}_mujoco_vs_analytic")


def fig_fl_error_split(scenario, results, out_dir):
    """The open question: FL's RMS errors with and without drag, paper and corrected internal models, against SMC."""
    ids = [s.id for s in scenario.runs if s.plant == "mujoco" and s.id in results]
    if not ids:
        return None
    with plt.rc_context(STYLE):
        fig, axes = _grid(1, 2, w=max(3.5, 0.55 * len(ids) + 1.5), h=3.2, sharex=False)
        xs = np.arange(len(ids))
        for k, (nm, ax) in enumerate(zip(("phi", "alpha"), axes[0])):
            vals = []
            for rid in ids:
                v = analysis.error_stats(results[rid])[f"{nm}_rms"]
                vals.append(v if np.isfinite(v) and v > 0 else np.nan)
            bars = ax.bar(xs, vals, color=[_color(r) for r in ids])
            for b, rid in zip(bars, ids):
                if not results[rid].ok:
                    b.set_hatch("//")
            ax.set_xticks(xs)
            ax.set_xticklabels(ids, rotation=60, ha="right", fontsize=7)
            ax.set_yscale("log")
            ax.set_ylabel(f"RMS |{nm} - {nm}_d| [rad]")
        axes[0, 0].set_title("hatched: run failed (RMS up to the failure)")
        _finish(fig, f"{scenario.title}: how much of FL's error is drag, how much model")
        return _save(fig, out_dir, f"{scenario.name}_fl_error_split")


def make_figures(scenario, results: Mapping[str, object], out_dir: str | Path) -> dict[str, Path | None]:
    """Draw every figure listed in ``scenario.figures``; returns ``{kind: PNG path or None if nothing to draw}``."""
    out = Path(out_dir)
    return {kind: figure_function(kind)(scenario, results, out) for kind in scenario.figures}
