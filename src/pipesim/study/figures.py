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
#: Line style of a plant group where one figure panel draws runs of several groups (the 3-D helix).
_GROUP_LINESTYLE = {"paper": ":", "corrected": "--", "mujoco": "-"}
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


#: Colours for runs that the controller table would draw alike (a study of one's own).
_CYCLE = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive",
          "tab:cyan", "tab:gray")
#: Run keys that say which controller runs on which plant (shown as the run's short description).
_WHO = ("controller", "controller_model", "plant", "model")


def _colors(scenario) -> dict[str, str]:
    """Colour of each run: one per controller kind (:func:`_color`), except where two runs of one
    plant group would be drawn alike (same colour and line style): those get colours of their own."""
    out = {s.id: _color(s.id) for s in scenario.runs}
    groups: dict[str, list] = {}
    for s in scenario.runs:
        groups.setdefault(_group(s), []).append(s)
    for items in groups.values():
        seen: dict[tuple, str] = {}
        clash = []
        for s in items:
            look = (out[s.id], _linestyle(s))
            if look in seen:
                clash.append(s)
            else:
                seen[look] = s.id
        used = {out[s.id] for s in items if s not in clash}
        free = [c for c in _CYCLE if c not in used] or list(_CYCLE)
        for k, s in enumerate(clash):
            out[s.id] = free[k % len(free)]
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    text = str(v)
    return text if len(text) <= 30 else text[:27] + "..."


def _auto_labels(scenario) -> dict[str, str]:
    """Legend label of each run: its own ``label``; where it has none (the id), the id and what
    differs between the scenario's runs: controller and plant, the parameters ``set`` changes (their
    resolved values in every run), any other run key."""
    from pipesim.study.scenarios import build_params

    runs = [s for s in scenario.runs if not s.inputs_from]
    dicts = {s.id: s.as_dict() for s in runs}
    keys = [k for k in (dicts[runs[0].id] if runs else {}) if k not in ("id", "label", "tags")]
    differ = [k for k in keys if len({repr(d[k]) for d in dicts.values()}) > 1]
    set_keys = sorted({k for s in runs for k in (s.set or {})}) if "set" in differ else []
    params = {}
    out = {}
    for s in scenario.runs:
        if s.label and s.label != s.id:
            out[s.id] = s.label
            continue
        parts = []
        if s in runs:
            if any(k in differ for k in _WHO):
                parts.append(s.short())
            for k in set_keys:
                if s.id not in params:
                    params[s.id] = build_params(s)
                parts.append(f"{k} = {_fmt(getattr(params[s.id], k, None))}")
            parts += [f"{k} = {_fmt(dicts[s.id][k])}" for k in differ if k not in _WHO and k != "set"]
        out[s.id] = f"{s.id}: {', '.join(parts)}" if parts else s.id
    return out


def _label(spec, res, labels: dict | None = None) -> str:
    lab = (labels or {}).get(spec.id) or spec.label or spec.id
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
        colors, labels = _colors(scenario), _auto_labels(scenario)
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
                    ax.plot(res.t, y, color=colors[spec.id], linestyle=_linestyle(spec),
                            linewidth=max(0.9, 2.6 - 0.45 * k), label=_label(spec, res, labels))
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
    """Figs. 3 and 15: the wheel's helix on the pipe wall (3-D) and the unrolled wall (arc R phi against z).

    The 3-D panel takes the left half of the figure (the pipe drawn to scale in x, y, its axis
    stretched to fill the box when the climb is short or long); one unrolled wall per plant group
    sits on the right.
    """
    R = _pipe_radius(scenario)
    with plt.rc_context(STYLE):
        groups = _runs_by_group(scenario, results)
        if not groups:
            return None
        n = len(groups)
        colors, labels = _colors(scenario), _auto_labels(scenario)
        fig = plt.figure(figsize=(13.0, max(6.5, 2.4 * n + 1.0)), layout="constrained")
        fig.get_layout_engine().set(wspace=0.1)     # room for the 3-D z axis, which the layout does not see
        gs = fig.add_gridspec(n, 2, width_ratios=[1.0, 1.0])
        ax3 = fig.add_subplot(gs[:, 0], projection="3d")
        ref_res = _longest([sr for _, items in groups for sr in items])
        _, zr = analysis.reference_axial(ref_res.ref, ref_res.t, R)
        x, y, z, _ = analysis.wheel_wall_path(ref_res.ref[:, 0], zr, R)
        ax3.plot(x, y, z, color="k", linewidth=1.0, linestyle="--", label="reference wheel")
        z_all = [np.asarray(z, dtype=float)]
        for g, items in groups:
            for spec, res in items:
                if spec.controller == "smc":           # failed or not: drawn as far as it got, the label says
                    xs, ys, zs, _ = analysis.wheel_wall_path(res.x[:, 0], res.channels["z"], R)
                    ax3.plot(xs, ys, zs, color=colors[spec.id], linestyle=_GROUP_LINESTYLE.get(g, "-"),
                             linewidth=1.4, alpha=0.9, label=_label(spec, res, labels))
                    z_all.append(np.asarray(zs, dtype=float))
                    break
        zc = np.concatenate(z_all)
        zc = zc[np.isfinite(zc)]
        z_lo, z_hi = (float(zc.min()), float(zc.max())) if zc.size else (0.0, 0.0)
        th = np.linspace(0, 2 * np.pi, 90)
        for zz in {z_lo, z_hi}:
            ax3.plot(R * np.cos(th), R * np.sin(th), np.full_like(th, zz), color="0.6", linewidth=0.8)
        for a in np.linspace(0, 2 * np.pi, 8, endpoint=False):       # pipe wall generators
            ax3.plot([R * np.cos(a)] * 2, [R * np.sin(a)] * 2, [z_lo, z_hi], color="0.85", linewidth=0.6)
        span = z_hi - z_lo
        ax3.set_box_aspect((1.0, 1.0, 1.3), zoom=1.05)       # a tall box whatever the climb (said in the title)
        ax3.set_xlabel("x [m]")
        ax3.set_ylabel("y [m]")
        ax3.set_zlabel("z [m]", labelpad=2)
        ax3.set_title(f"wheel on the pipe wall (Fig. 3)\npipe radius {R * 1e3:.3g} mm, climb {span * 1e3:.3g} mm"
                      + ("" if abs(span - 2.6 * R) < 0.5 * R else " (z axis not to scale)"))
        ax3.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, frameon=False)
        for j, (g, items) in enumerate(groups):
            ax = fig.add_subplot(gs[j, 1])
            r = _longest(items)
            _, zr = analysis.reference_axial(r.ref, r.t, R)
            ax.plot(R * r.ref[:, 0], zr, **_REF_STYLE)
            for spec, res in items:
                ax.plot(R * res.x[:, 0], res.channels["z"], color=colors[spec.id], linestyle=_linestyle(spec),
                        label=_label(spec, res, labels))
            ax.set_xlabel("arc on the wall R phi [m]")
            ax.set_ylabel("axial position z [m]")
            ax.set_title(f"unrolled wall, {_GROUP_TITLE.get(g, g)} (Fig. 15)")
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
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


def _on(t_src, y_src, t):
    """``y_src(t_src)`` interpolated at ``t`` (NaN outside ``t_src``'s span)."""
    t_src = np.asarray(t_src, dtype=float)
    y = np.interp(t, t_src, np.asarray(y_src, dtype=float))
    return np.where((t >= t_src[0]) & (t <= t_src[-1]), y, np.nan)


#: Line styles of the plants in the MuJoCo-against-models figure: MuJoCo a wide grey band, each
#: model a narrower line of its own dash pattern and marker, so coincident curves stay visible.
_PLANT_STYLE = {
    "mujoco": {"color": "0.45", "linestyle": "-", "linewidth": 3.2, "alpha": 0.55},
    "corrected": {"color": "tab:green", "linestyle": "--", "linewidth": 1.5, "marker": "o", "markersize": 3.5,
                  "fillstyle": "none"},
    "paper": {"color": "tab:red", "linestyle": ":", "linewidth": 1.5, "marker": "x", "markersize": 3.5},
}


def fig_mujoco_vs_analytic(scenario, results, out_dir):
    """MuJoCo against the analytic models: the states and MuJoCo minus each model.

    Column 1: the inputs SMC applied on MuJoCo, replayed open loop on the analytic models (runs
    with ``inputs_from``), with the MuJoCo run they come from. Column 2: SMC closed loop on each
    plant (MuJoCo and the analytic plants, with the drag) and the reference. Column 3: the closed
    loop's difference MuJoCo minus each analytic plant, interpolated on MuJoCo's instants (the
    curves of column 2 lie on one another where the plants agree; the difference shows by how much).
    """
    replays = [s for s in scenario.runs if s.inputs_from and s.id in results]
    closed = [s for s in scenario.runs if s.controller == "smc" and not s.inputs_from and "drag" in s.tags
              and s.id in results and (s.plant == "analytic" or s.controller_model == "corrected")]
    if not replays and not closed:
        return None
    R = _pipe_radius(scenario)
    rows = [("rotor angle phi [rad]", "phi", lambda r: r.x[:, 0], lambda r: r.ref[:, 0]),
            ("steering angle alpha [rad]", "alpha", lambda r: r.x[:, 2], lambda r: r.ref[:, 3]),
            ("axial position z [m]", "z", lambda r: r.channels["z"],
             lambda r: analysis.reference_axial(r.ref, r.t, R)[1])]

    def key(s):
        return "mujoco" if s.plant == "mujoco" else s.model

    mj = next((s for s in closed if key(s) == "mujoco"), None)
    models = [s for s in closed if key(s) != "mujoco"]
    src_id = replays[0].inputs_from if replays else None
    with plt.rc_context(STYLE):
        fig, axes = _grid(len(rows), 3, w=4.0, h=2.2)
        for i, (ylabel, short, fn, ref_fn) in enumerate(rows):
            # column 1: open-loop replay of MuJoCo SMC's inputs
            ax = axes[i, 0]
            if src_id in results:
                src = results[src_id]
                ax.plot(src.t, ref_fn(src), **_REF_STYLE, zorder=5)
                ax.plot(src.t, fn(src), **_PLANT_STYLE["mujoco"], label=_label(scenario.run(src_id), src))
            for s in replays:
                res = results[s.id]
                st = dict(_PLANT_STYLE.get(s.model, {"color": _color(s.id), "linestyle": "--"}))
                st["markevery"] = max(1, len(res.t) // 25)
                ax.plot(res.t, fn(res), **st, label=_label(s, res))
            ax.set_ylabel(ylabel)
            # column 2: closed loop on each plant
            ax = axes[i, 1]
            if closed:
                r0 = results[(mj or closed[0]).id]
                ax.plot(r0.t, ref_fn(r0), **_REF_STYLE, zorder=5)
            for s in closed:
                res = results[s.id]
                st = dict(_PLANT_STYLE.get(key(s), {"color": "tab:brown", "linestyle": "--"}))
                if "marker" in st:
                    st["markevery"] = max(1, len(res.t) // 25)
                ax.plot(res.t, fn(res), **st, label=_label(s, res))
            ax.set_ylabel(ylabel)
            # column 3: MuJoCo minus each model, closed loop
            ax = axes[i, 2]
            ax.axhline(0.0, color="k", linewidth=0.6)
            if mj is not None:
                rm = results[mj.id]
                diffs = []
                for k, s in enumerate(models):
                    res = results[s.id]
                    d = fn(rm) - _on(res.t, fn(res), rm.t)
                    diffs.append(d)
                    st = dict(_PLANT_STYLE.get(key(s), {"color": "tab:brown", "linestyle": "--"}))
                    st.pop("marker", None)
                    st.update(linewidth=2.8 if k == 0 else 1.3, alpha=0.6 if k == 0 else 1.0, zorder=3 + k)
                    ax.plot(rm.t, d, **st, label=f"MuJoCo minus {key(s)} model")
                if len(diffs) == 2:     # say it when the models' curves coincide
                    gap = np.nanmax(np.abs(diffs[0] - diffs[1])) if np.any(np.isfinite(diffs[0] - diffs[1])) else np.nan
                    ax.text(0.98, 0.95, f"max |{key(models[0])} - {key(models[1])}| = {gap:.2g}",
                            transform=ax.transAxes, fontsize=7, color="0.3", ha="right", va="top",
                            bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8})
            ax.set_ylabel(f"{short} (MuJoCo - model) [{'m' if short == 'z' else 'rad'}]")
        axes[0, 0].set_title("same inputs, open loop (MuJoCo SMC's)")
        axes[0, 1].set_title("SMC closed loop on each plant")
        axes[0, 2].set_title("closed loop: MuJoCo minus model")
        for j in range(3):
            axes[-1, j].set_xlabel("time t [s]")
            handles, labels = axes[0, j].get_legend_handles_labels()
            if handles:
                axes[-1, j].legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=1,
                                   frameon=False)
        _finish(fig, f"{scenario.title}: MuJoCo against the analytic models")
        return _save(fig, out_dir, f"{scenario.name}_mujoco_vs_analytic")


def _short_label(spec) -> str:
    """``FL[paper]`` over ``no drag``: controller, internal model and the plant's drag, for a tick."""
    ctrl = spec.controller.upper() if spec.controller in ("smc", "fl", "lqr") else spec.controller
    model = f"[{spec.controller_model}]" if spec.controller_model else ""
    drag = "no drag" if ("nodrag" in spec.tags or "empty" in spec.tags) else "drag"
    return f"{ctrl}{model}\n{drag}"


def fig_fl_error_split(scenario, results, out_dir):
    """The open question: FL's RMS errors with and without drag, paper and corrected internal models, against SMC.

    Top: RMS tracking errors of the MuJoCo runs that finished (log scale), coloured by controller,
    hatched where the plant has no drag. Bottom, apart: the runs that failed, as the time they
    reached against their horizon with the cause and their RMS up to the failure (a failed run's
    RMS measures its divergence, not its tracking, so it is not drawn on the same axes).
    """
    specs = [s for s in scenario.runs if s.plant == "mujoco" and s.id in results and len(results[s.id].t)]
    if not specs:
        return None
    done = [s for s in specs if results[s.id].ok]
    failed = [s for s in specs if not results[s.id].ok]
    from matplotlib.patches import Patch

    with plt.rc_context(STYLE):
        w = max(8.0, 2.0 * (1.1 * len(done) + 1.0))
        fig = plt.figure(figsize=(w, 3.6 + (0.28 * len(failed) + 0.9 if failed else 0.0)), layout="constrained")
        ratios = [3.2, 0.28 * len(failed) + 0.7] if failed else [1.0]
        gs = fig.add_gridspec(len(ratios), 2, height_ratios=ratios)
        ax_rms = [fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])]
        xs = np.arange(len(done))
        for nm, ax in zip(("phi", "alpha"), ax_rms):
            vals = [analysis.error_stats(results[s.id])[f"{nm}_rms"] for s in done]
            vals = [v if np.isfinite(v) and v > 0 else np.nan for v in vals]
            bars = ax.bar(xs, vals, color=[_color(s.id) for s in done], edgecolor="k", linewidth=0.5)
            for b, s, v in zip(bars, done, vals):
                if "nodrag" in s.tags or "empty" in s.tags:
                    b.set_hatch("//")
                    b.set_facecolor("none")
                    b.set_edgecolor(_color(s.id))
                if np.isfinite(v):
                    ax.annotate(f"{v:.2g}", (b.get_x() + b.get_width() / 2, v), ha="center", va="bottom",
                                fontsize=7, xytext=(0, 1), textcoords="offset points")
            ax.set_xticks(xs)
            ax.set_xticklabels([_short_label(s) for s in done], fontsize=7)
            ax.set_yscale("log")
            fin = [v for v in vals if np.isfinite(v)]
            if fin:
                ax.set_ylim(min(fin) / 3.0, max(fin) * 3.0)
            ax.set_ylabel(f"RMS |{nm} - {nm}_d| [rad]")
            ax.set_title(f"{nm}: runs that finished ({len(done)} of {len(specs)})")
            if not done:
                ax.text(0.5, 0.5, "no run finished", transform=ax.transAxes, ha="center")
        kinds = []
        for s in specs:
            c = _color(s.id)
            lab = s.controller.upper() if s.controller in ("smc", "fl", "lqr") else s.controller
            if (lab, c) not in kinds:
                kinds.append((lab, c))
        key = [Patch(facecolor=c, edgecolor="k", linewidth=0.5, label=lab) for lab, c in kinds]
        key.append(Patch(facecolor="none", edgecolor="0.3", hatch="//", label="plant without drag"))
        fig.legend(handles=key, loc="outside lower center", ncol=len(key), frameon=False, fontsize=7,
                   title="colour: controller; hatched: no drag in the plant", title_fontsize=7)
        if failed:
            ax_f = fig.add_subplot(gs[1, :])
            ys = np.arange(len(failed))[::-1]
            for y, s in zip(ys, failed):
                res = results[s.id]
                tf = res.failure_time if res.failure_time is not None else float(res.t[-1])
                hatch = "//" if ("nodrag" in s.tags or "empty" in s.tags) else None
                ax_f.barh(y, s.t_end, color="0.92", edgecolor="0.6", linewidth=0.5)
                ax_f.barh(y, tf, color="none" if hatch else _color(s.id), edgecolor=_color(s.id), hatch=hatch)
                ax_f.plot([tf], [y], marker="x", color=_color(s.id), markersize=7, mew=2)
                st = analysis.error_stats(res)
                ax_f.text(s.t_end * 1.01, y, f"failed at t = {tf:.3g} s ({res.failure_cause}); RMS up to then: "
                          f"phi {st['phi_rms']:.2g}, alpha {st['alpha_rms']:.2g} rad", va="center", fontsize=7)
            ax_f.set_yticks(ys)
            ax_f.set_yticklabels([_short_label(s).replace("\n", ", ") for s in failed], fontsize=7)
            ax_f.set_xlim(0.0, max(s.t_end for s in failed) * 2.6)
            ax_f.set_xlabel("time reached t [s] (grey: the run's horizon)")
            ax_f.set_title(f"runs that failed ({len(failed)} of {len(specs)}), shown apart: not on the RMS axes")
            ax_f.grid(False)
        _finish(fig, f"{scenario.title}: how much of FL's error is drag, how much model")
        return _save(fig, out_dir, f"{scenario.name}_fl_error_split")


def make_figures(scenario, results: Mapping[str, object], out_dir: str | Path) -> dict[str, Path | None]:
    """Draw every figure listed in ``scenario.figures``; returns ``{kind: PNG path or None if nothing to draw}``."""
    out = Path(out_dir)
    return {kind: figure_function(kind)(scenario, results, out) for kind in scenario.figures}


def fig_doa(scenario, results, out_dir):
    """Figs. 13-14: the scenario's domain-of-attraction sweeps (``results["sweep:ID"]``, summaries
    over ``offset.phi`` x ``offset.alpha``), one heat map per variant at the sweep's longest horizon,
    coloured by outcome; None if the scenario ran no such sweep."""
    from pipesim.sweeps.doa import doa_maps, is_doa, map_label, plot_maps

    panels = []
    for sw in scenario.sweeps:
        got = results.get(f"sweep:{sw.id}")
        if got is None or not is_doa(got.spec):
            continue
        maps = list(doa_maps(got.spec, got.rows).values())
        longest = {}
        for m in maps:
            o = dict(m["others"])
            t = float(o.pop("t_end", "nan"))
            k = tuple(sorted(o.items()))
            if k not in longest or t > longest[k][0]:
                longest[k] = (t, m)
        panels += [(map_label(m), m) for _, m in longest.values()]
    if not panels:
        return None
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return plot_maps(panels, f"{scenario.title}: domains of attraction (outcome by initial offset)",
                     out_dir / f"{scenario.name}_doa.png", pdf=True)
