"""Figures of the obstacle-bypass study (:mod:`pipesim.study.bypass`): the unrolled wall and the
wheels' normal forces. Signature of :mod:`pipesim.study.figures`: ``fn(scenario, results, out_dir)``.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Ellipse, Rectangle  # noqa: E402

from pipesim.study.figures import STYLE, _save  # noqa: E402

__all__ = ["fig_bypass_wall", "fig_bypass_forces", "fig_bypass_3d"]

_CASES = (("bypass", "five deposits off the stator lines"), ("bypass_stator", "a sixth on stator wheel 1's line"))
_RUNS = (("fixed_smc", "fixed pitch 0.5 rad, SMC (recorded)", "tab:red", "-"),
         ("planned_smc", "planned pitch, SMC (recorded)", "tab:blue", "-"),
         ("planned_fl", "planned pitch, FL (recorded)", "tab:orange", ":"))


def _wrapped(z, theta):
    """Arrays for plotting a path on [0, 2 pi): NaN where it wraps."""
    th = np.mod(theta, 2 * math.pi)
    jump = np.abs(np.diff(th)) > math.pi
    idx = np.nonzero(jump)[0] + 1
    return np.insert(z, idx, np.nan), np.insert(th, idx, np.nan)


def _context(res):
    from pipesim.params import RobotParams
    from pipesim.pipe import Pipe

    man = res.manifest
    pipe = Pipe.from_mapping({k: v for k, v in man["pipe_with_deposits"].items() if v not in (None, [])})
    fields = {f for f in RobotParams.__dataclass_fields__}
    params = RobotParams(**{k: v for k, v in man["parameters"].items() if k in fields})
    return params, pipe


def _reference_z(res, radius):
    r = res.ref
    zd = radius * np.tan(r[:, 3]) * r[:, 1]
    return np.concatenate([[0.0], np.cumsum(0.5 * (zd[1:] + zd[:-1]) * np.diff(res.t))])


def _draw_wall(ax, results, case, title):
    from pipesim.planning.geometry import WheelLayout, wheel_reach

    first = next((results.get(f"{case}_{p}") for p, *_ in _RUNS if results.get(f"{case}_{p}") is not None), None)
    if first is None:
        ax.set_title(f"{title}: not run")
        return
    params, pipe = _context(first)
    lay = WheelLayout.of(params, pipe)
    for i, d in enumerate(pipe.deposits):
        grow = wheel_reach(lay.wheel_radius, d.height)
        for th in (d.angle % (2 * math.pi),):
            kw = dict(facecolor="0.55", edgecolor="k", lw=0.6, zorder=3)
            if d.shape == "box":
                ax.add_patch(Rectangle((d.z - d.length / 2, th - d.width / 2), d.length, d.width, **kw))
            else:
                ax.add_patch(Ellipse((d.z, th), d.length, d.width, **kw))
            ax.add_patch(Ellipse((d.z, th), d.length + 2 * grow, d.width + 2 * grow / lay.radius, fill=False,
                                 ls="--", lw=0.5, ec="0.3", zorder=3))
            ax.annotate(str(i), (d.z, th + d.width / 2 + 0.08), ha="center", fontsize=7)
    z_st = np.array([0.0, max(max(float(np.max(r.channels["z"])) for p, *_ in _RUNS
                                  if (r := results.get(f"{case}_{p}")) is not None), 0.0)])
    for k, off in enumerate(lay.offsets):
        ax.plot(z_st, [off, off], color="0.35", lw=3.0, alpha=0.5, solid_capstyle="butt",
                label="stator wheel lines (swept)" if k == 0 else None)
    planned = results.get(f"{case}_planned_smc")
    for part, label, color, ls in _RUNS:
        res = results.get(f"{case}_{part}")
        if res is None:
            continue
        z = np.asarray(res.channels["z"]) + lay.ring_spacing
        for k, off in enumerate(lay.offsets):
            if f"wheel_z_rotor_{k}" in res.channels:      # the plant's recorded wheel centres
                zz, th = _wrapped(np.asarray(res.channels[f"wheel_z_rotor_{k}"]),
                                  np.asarray(res.channels[f"wheel_angle_rotor_{k}"]))
            else:
                zz, th = _wrapped(z, res.x[:, 0] + off)
            ax.plot(zz, th, color=color, ls=ls, lw=1.6 if part == "planned_smc" else 1.1, zorder=2,
                    label=label if k == 0 else None)
        if part in ("fixed_smc", "planned_smc"):
            zr = _reference_z(res, lay.radius) + lay.ring_spacing
            for k, off in enumerate(lay.offsets):
                zz, th = _wrapped(zr, res.ref[:, 0] + off)
                ax.plot(zz, th, color="0.2", ls=(0, (2, 2)), lw=0.6, zorder=4,
                        label=("reference paths (planned, Eq. 1)" if part == "planned_smc" else None) if k == 0
                        else None)
    b = (planned or first).manifest.get("bypass", {})
    note = "" if b.get("deposits_in_plant", True) else " (plant without deposits: geometric overlaps)"
    ax.set_title(f"{title}{note}")
    ax.set_xlabel("axial position z of the wall point [m]")
    ax.set_ylabel("angle on the wall [rad]")
    ax.set_ylim(0, 2 * math.pi)
    ax.set_yticks([0, 2 * math.pi / 3, 4 * math.pi / 3, 2 * math.pi], ["0", "2pi/3", "4pi/3", "2pi"])


def fig_bypass_wall(scenario, results, out_dir):
    """Unrolled wall of each case: deposits (grey; dashed: grown by the wheel's reach), the stator
    wheels' lines over their sweep, the rotor wheels' recorded paths of each run and the reference paths."""
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
        for ax, (case, title) in zip(axes, _CASES):
            _draw_wall(ax, results, case, title)
        axes[0].legend(loc="upper left", fontsize=6, framealpha=0.9)
        fig.suptitle(f"{scenario.title}: rotor-wheel paths on the unrolled wall")
        return _save(fig, out_dir, f"{scenario.name}_bypass_wall")


def fig_bypass_forces(scenario, results, out_dir):
    """Normal force of each wheel on the wall against time (dotted: on a deposit), fixed pitch and
    planned pitch (SMC), both cases."""
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
        for col, case in enumerate(("bypass", "bypass_stator")):
            for row, (part, label) in enumerate((("fixed_smc", "fixed pitch, SMC"), ("planned_smc", "planned, SMC"))):
                ax = axes[row, col]
                res = results.get(f"{case}_{part}")
                if res is None:
                    ax.set_title(f"{case} {label}: not run")
                    continue
                for w in ("rotor_0", "rotor_1", "rotor_2", "stator_0", "stator_1", "stator_2"):
                    ch = res.channels.get(f"normal_force_{w}")
                    if ch is not None:
                        line, = ax.plot(res.t, ch, lw=0.9, ls="-" if w.startswith("rotor") else "--", label=w)
                        ob = res.channels.get(f"obstacle_force_{w}")
                        if ob is not None and np.any(ob > 0):
                            ax.plot(res.t, ob, lw=1.4, ls=":", color=line.get_color(), label=f"{w} on a deposit")
                if not res.ok:
                    ax.axvline(res.failure_time, color="k", lw=0.8)
                    ax.annotate(f"stops: {res.failure_cause}", (res.failure_time, 0.5), xycoords=("data", "axes fraction"),
                                fontsize=7, rotation=90, ha="right")
                b = res.manifest.get("bypass", {})
                note = "" if b.get("deposits_in_plant", True) else " (plant without deposits)"
                ax.set_title(f"{dict(_CASES)[case]}: {label}{note}")
                ax.set_ylabel("normal force [N]")
        for ax in axes[-1]:
            ax.set_xlabel("t [s]")
        for ax in axes.ravel():
            if ax.get_legend_handles_labels()[0]:
                ax.legend(ncol=2, fontsize=6)
        fig.suptitle(f"{scenario.title}: wheel normal forces")
        return _save(fig, out_dir, f"{scenario.name}_bypass_forces")


def fig_bypass_3d(scenario, results, out_dir):
    """3-D view of the first case: the pipe wall (wireframe), the deposits (surface patches of their
    footprints, drawn at their height), the recorded rotor-wheel paths of the fixed and planned runs."""
    from pipesim.planning.geometry import WheelLayout

    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(6.5, 7))
        ax = fig.add_subplot(projection="3d")
        first = next((r for p, *_ in _RUNS if (r := results.get(f"bypass_{p}")) is not None), None)
        if first is None:
            ax.set_title("obstacle bypass: not run")
            return _save(fig, out_dir, f"{scenario.name}_bypass_3d")
        params, pipe = _context(first)
        lay = WheelLayout.of(params, pipe)
        R = lay.radius
        zz = np.linspace(0.0, 0.6, 13)
        tt = np.linspace(0, 2 * math.pi, 49)
        T, Z = np.meshgrid(tt, zz)
        ax.plot_wireframe(R * np.cos(T), R * np.sin(T), Z, color="0.8", lw=0.3)
        for d in pipe.deposits:
            u = np.linspace(-1, 1, 9)
            U, V = np.meshgrid(u, u)
            th, z = d.angle + V * d.width / 2, d.z + U * d.length / 2
            inside = np.ones_like(U, dtype=bool) if d.shape == "box" else (U ** 2 + V ** 2 <= 1.0)
            rr = np.where(inside, R - d.height, np.nan)
            ax.plot_surface(rr * np.cos(th), rr * np.sin(th), z, color="0.35", shade=True)
        for part, label, color, ls in _RUNS:
            res = results.get(f"bypass_{part}")
            if res is None:
                continue
            for k in range(3):
                if f"wheel_z_rotor_{k}" in res.channels:
                    z, th = res.channels[f"wheel_z_rotor_{k}"], res.channels[f"wheel_angle_rotor_{k}"]
                else:
                    z, th = res.channels["z"] + lay.ring_spacing, res.x[:, 0] + lay.offsets[k]
                ax.plot(R * np.cos(th), R * np.sin(th), z, color=color, ls=ls, lw=1.2, label=label if k == 0 else None)
        for k, off in enumerate(lay.offsets):
            zs = np.array([0.0, max(float(np.max(r.channels["z"])) for p, *_ in _RUNS
                                    if (r := results.get(f"bypass_{p}")) is not None)])
            ax.plot(R * np.cos([off, off]), R * np.sin([off, off]), zs, color="0.35", lw=3, alpha=0.6,
                    label="stator wheel lines (swept)" if k == 0 else None)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.set_box_aspect((1, 1, 0.6 / (2 * R)))
        ax.view_init(elev=15, azim=-60)
        ax.legend(loc="upper left", fontsize=6)
        ax.set_title("obstacle bypass: recorded rotor-wheel paths and the five deposits (3-D)", fontsize=8)
        return _save(fig, out_dir, f"{scenario.name}_bypass_3d")
