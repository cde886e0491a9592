"""The MuJoCo plant's operating envelope (docs/envelope.md): Table 1 and Table 3, rotor speed x alpha x
pipe inclination (horizontal, 30 deg, vertical), 5 s holds with gravity on.

    PYTHONPATH=src nice -n 10 python scripts/envelope.py            # docs/envelope.csv, figure (~10 min CPU)
    PYTHONPATH=src python scripts/envelope.py --figure              # the figure again from the CSV
    PYTHONPATH=src python scripts/envelope.py --summary             # the tables of docs/envelope.md

Rows are appended to docs/envelope.csv as they are computed; a stopped run is resumed by running
the script again (the points already in the CSV are kept and skipped). The rolling model's
predictions do not depend on the pipe or on gravity and are computed once per (table, speed, alpha).
"""

from __future__ import annotations

import csv
import math
import shutil
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipesim.params import load_params  # noqa: E402
from pipesim.study.envelope import envelope_point, pipe_label, predicted_growth  # noqa: E402
from pipesim.study.envelope_sites import read_envelope  # noqa: E402

DOCS = Path(__file__).resolve().parent.parent / "docs"
CSV = DOCS / "envelope.csv"
PNG = DOCS / "figures" / "envelope.png"
PACKAGED = DOCS.parent / "src" / "pipesim" / "data" / "envelope.csv"   # read by the report (pipesim.study.envelope_sites)
TABLES = ("table1", "table3")
SPEEDS = (1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 40.0)
ALPHAS = (0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0, 1.2)
PIPES = ("horizontal", math.pi / 6, "vertical")
T_END = 5.0
FIELDS = ("params", "pipe", "inclination", "omega", "alpha", "t_end", "on_wall", "failure_time", "cause",
          "growth_measured", "growth_creep", "growth_rolling", "growth_rolling_reverse", "z_rrms", "phi_dot_rrms", "steps", "cpu_mujoco",
          "cpu_runs", "cpu", "message")


def _key(params: str, pipe: str, omega: float, alpha: float) -> tuple:
    return params, pipe, round(float(omega), 9), round(float(alpha), 9)


def main() -> None:
    done = {}
    if CSV.exists():
        fill_reverse()   # rows of an older run get the column first, so appended rows line up
        for r in read_rows(CSV):
            done[_key(r["params"], r["pipe"], r["omega"], r["alpha"])] = r
    new = not CSV.exists() or not done
    with open(CSV, "w" if new else "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        if new:
            w.writeheader()
        for name in TABLES:
            p = load_params(name)
            for alpha in ALPHAS:
                for omega in SPEEDS:
                    pred = None
                    for pipe in PIPES:
                        k = _key(name, pipe_label(pipe), omega, alpha)
                        if k in done:
                            continue
                        if pred is None:
                            pred = predicted_growth(p, omega, alpha)
                        r = envelope_point(p, omega, alpha, pipe, t_end=T_END, prediction=pred)
                        w.writerow({k2: (f"{r[k2]:.6g}" if isinstance(r[k2], float) else r[k2]) for k2 in FIELDS})
                        f.flush()
                        print(name, r["pipe"], alpha, omega, r["cause"] or "on the wall", f"{r['failure_time']:.3f}",
                              f"{r['growth_measured']:.3g} / {r['growth_creep']:.3g}", f"{r['cpu']:.2f} s", flush=True)
    fill_reverse()
    figure(read_rows(CSV), PNG)
    shutil.copyfile(CSV, PACKAGED)


def fill_reverse() -> None:
    """Add ``growth_rolling_reverse`` to rows written without it (the rolling model alone: cheap)."""
    rows = list(csv.DictReader(open(CSV)))
    cache = {}
    changed = False
    for r in rows:
        if r.get("growth_rolling_reverse") in (None, ""):
            k = (r["params"], r["omega"], r["alpha"])
            if k not in cache:
                cache[k] = predicted_growth(load_params(r["params"]), float(r["omega"]), float(r["alpha"]),
                                            creep_prediction=False)["growth_rolling_reverse"]
            r["growth_rolling_reverse"] = f"{cache[k]:.6g}"
            changed = True
    if changed:
        with open(CSV, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=FIELDS)
            w.writeheader()
            for r in rows:
                w.writerow({k: r.get(k, "") for k in FIELDS})


def read_rows(path: Path) -> list[dict]:
    """The rows of ``docs/envelope.csv`` (numbers as floats), to resume and to redraw the figure."""
    return read_envelope(path)


def study_paths() -> list[dict]:
    """The reference paths ``(t, phi_dot_d, alpha_d)`` the shipped studies' runs track (Table, pipe, label)."""
    from pipesim.references import make_reference
    from pipesim.study.bypass import bypass_pipe, bypass_references

    out = []
    for ref, t_end, params, label in (("eq50", 3.5, "table1", "matlab_study, fluid_vs_empty (Eq. 50, 3.5 s)"),
                                      ("eq61", 4.0, "table3", "adams_study, obstacle_bypass setting (Eq. 61, 4 s)")):
        r = make_reference(ref)
        t = np.linspace(0.0, t_end, 801)
        s = r.sample(t)
        out.append({"label": label, "params": params, "pipe": "vertical", "t": t, "phi_dot": s[:, 1], "alpha": s[:, 3]})
    p3 = load_params("table3")
    fixed, planned = bypass_references(p3, bypass_pipe("obstacle_bypass"))
    for r, label in ((fixed, "obstacle_bypass fixed pitch (alpha 0.5)"), (planned, "obstacle_bypass planned pitch")):
        t = np.linspace(r.t0, r.t1, 801)
        s = r.sample(t)
        out.append({"label": label, "params": "table3", "pipe": "vertical", "t": t, "phi_dot": s[:, 1], "alpha": s[:, 3]})
    return out


def _edges(v: np.ndarray, log: bool) -> np.ndarray:
    v = np.log(v) if log else np.asarray(v, float)
    mid = 0.5 * (v[1:] + v[:-1])
    e = np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
    return np.exp(e) if log else e


def figure(rows, path: Path, paths: list[dict] | None = None) -> None:
    from matplotlib.colors import LogNorm

    from pipesim.study.envelope_sites import EnvelopeSlice

    paths = study_paths() if paths is None else paths
    tables = [t for t in TABLES if any(r["params"] == t for r in rows)]
    fig, axes = plt.subplots(len(tables), len(PIPES), figsize=(5.2 * len(PIPES), 4.6 * len(tables)),
                             sharex=True, sharey=True, squeeze=False, layout="constrained")
    cmap = plt.get_cmap("viridis").copy()
    colors = {p["label"]: c for p, c in zip(paths, ("tab:orange", "tab:red", "tab:cyan", "tab:pink", "w"))}
    mesh = None
    for i, name in enumerate(tables):
        for j, pipe in enumerate(PIPES):
            ax = axes[i, j]
            inc = math.pi / 2 if pipe == "vertical" else (0.0 if pipe == "horizontal" else float(pipe))
            sl = EnvelopeSlice.from_rows(rows, name, inc)
            tw = np.where(sl.on_wall, T_END, sl.t_wall)
            xe, ye = _edges(sl.speeds, True), _edges(sl.alphas, False)
            mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(tw), cmap=cmap, vmin=0.0, vmax=T_END, shading="flat")
            mine = [r for r in rows if r["params"] == name and r["inclination"] == sl.inclination]
            for r in mine:
                if r["on_wall"]:   # agreement with the corrected model where the hold stayed on the wall
                    ax.text(r["omega"], r["alpha"], f"{100 * r['z_rrms']:.2g}", ha="center", va="center",
                            fontsize=6.5, color="k")
                elif r["cause"] != "unstable":
                    ax.plot(r["omega"], r["alpha"], "x", color="m", ms=8, mew=2)
            g = np.where(np.isfinite(sl.growth), sl.growth, np.nan)
            cs = ax.contour(sl.speeds, sl.alphas, g, levels=(0.25, 0.5, 1, 2, 5, 10, 20, 40), colors="w",
                            linewidths=0.8, norm=LogNorm())
            ax.clabel(cs, fmt="%g /s", fontsize=6.5, inline_spacing=2)
            if sl.pipe == "vertical":
                for pth in (p for p in paths if p["params"] == name):
                    c = colors[pth["label"]]
                    w, a = pth["phi_dot"], pth["alpha"]
                    fwd = np.where((w >= 0) & (w >= xe[0]), w, np.nan)
                    back = np.where((w < 0) & (-w >= xe[0]), -w, np.nan)
                    ax.plot(fwd, a, "-", color=c, lw=2.2, label=pth["label"])
                    if np.isfinite(back).any():
                        ax.plot(back, a, "--", color=c, lw=2.2, label=pth["label"] + ": rotor turning back")
                    ax.plot(abs(w[-1]), a[-1], "o", color=c, ms=6, mec="k")
            ax.set_xscale("log")
            ax.set_xlim(xe[0], xe[-1])
            ax.set_ylim(ye[0], ye[-1])
            ax.set_xticks(sl.speeds, [f"{w:g}" for w in sl.speeds])
            ax.set_yticks(sl.alphas, [f"{a:g}" for a in sl.alphas])
            ax.minorticks_off()
            ax.set_title(f"{name.replace('table', 'Table ')}, {sl.pipe}" + ("" if sl.pipe in ("horizontal", "vertical")
                                                                            else " incline") + " pipe", fontsize=10)
            if i == len(tables) - 1:
                ax.set_xlabel("rotor speed held [rad/s]")
            if j == 0:
                ax.set_ylabel("alpha held [rad]")
    handles, labels = [], []
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    handles.append(plt.Line2D([], [], ls="", marker="x", color="m", ms=8, mew=2))
    labels.append("hold ended by another cause (slip) than the whirl")
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8,
               title="studies' reference paths in the vertical pipe (dot: the end)", title_fontsize=8)
    cb = fig.colorbar(mesh, ax=axes, shrink=0.8, pad=0.01)
    cb.set_label(f"time on the wall [s] ({T_END:g} = the whole hold)")
    fig.suptitle("Operating envelope of the MuJoCo plant: 5 s holds of rotor speed and alpha, gravity on\n"
                 "colour: time until a wheel left the wall; numbers: z relative RMS to the corrected model [%] "
                 "where it stayed; white lines: predicted whirl growth [1/s]; coloured: the studies' paths",
                 fontsize=10)
    fig.savefig(path, dpi=110)


def _alpha_table(cell) -> list[str]:
    """A markdown table, one row per (table, pipe), one column per alpha; ``cell(name, pipe_label, alpha) -> str``."""
    out = ["| table | pipe | " + " | ".join(f"alpha {a:g}" for a in ALPHAS) + " |", "|---|---|" + "---|" * len(ALPHAS)]
    for name in TABLES:
        for pipe in PIPES:
            lab = pipe_label(pipe)
            out.append(f"| {name} | {lab} | " + " | ".join(cell(name, lab, a) for a in ALPHAS) + " |")
    return out


def _range_cell(values, fmt: str) -> str:
    return f"{min(values):{fmt}}-{max(values):{fmt}}" if values else ""


def _boundary_cell(rows):
    """The cell of the boundary table: the highest speed held 5 s, and how long the next one up stayed."""
    def cell(name, lab, a):
        sel = sorted((r for r in rows if r["params"] == name and r["pipe"] == lab and r["alpha"] == a),
                     key=lambda r: r["omega"])
        last, nxt = None, None
        for r in sel:
            if r["on_wall"]:
                last = r["omega"]
            else:
                nxt = r
                break
        text = "-" if last is None else f"{last:g}"
        return text + (f" ({nxt['failure_time']:.2f} s at {nxt['omega']:g})" if nxt is not None else " (all)")
    return cell


def summary(rows) -> str:
    """The markdown tables of docs/envelope.md from the CSV (``--summary``)."""
    from pipesim.study.envelope_sites import place

    out = ["Boundary: the highest held speed [rad/s] up to which every hold stayed on the wall for 5 s "
           "(\"-\": not even 1 rad/s); in brackets the time on the wall [s] of the next speed up.", "",
           *_alpha_table(_boundary_cell(rows))]
    out += ["", "e-folds at failure (predicted growth x time on the wall) of the holds that ended as unstable, "
            "min-max over speeds, per alpha:", "",
            *_alpha_table(lambda name, lab, a: _range_cell(
                [r["growth_creep"] * r["failure_time"] for r in rows if r["params"] == name and r["pipe"] == lab
                 and r["alpha"] == a and r["cause"] == "unstable" and np.isfinite(r["growth_creep"])], ".1f"))]
    fails = [r for r in rows if r["cause"] == "unstable"]
    ratio = np.array([r["growth_measured"] / r["growth_creep"] for r in fails
                      if np.isfinite(r["growth_creep"]) and r["growth_creep"] > 0])
    stay = [r for r in rows if r["on_wall"]]
    out += ["", f"points {len(rows)}, on the wall {len(stay)}, left it {len(rows) - len(stay)}; causes: "
            + ", ".join(f"{c or 'none'} {sum(r['cause'] == c for r in rows)}" for c in sorted({r['cause'] for r in rows})),
            f"measured / creep-model growth over the failures: median {np.median(ratio):.3f}, "
            f"5-95 % {np.percentile(ratio, 5):.3f}-{np.percentile(ratio, 95):.3f}, min {ratio.min():.3f}, max {ratio.max():.3f}"]
    for name in TABLES:
        for lab in ("horizontal", "30 deg", "vertical"):
            sel = [r for r in fails if r["params"] == name and r["pipe"] == lab and np.isfinite(r["growth_creep"])]
            if sel:
                rr = np.array([r["growth_measured"] / r["growth_creep"] for r in sel])
                ws = np.array([r["omega"] for r in sel])
                hi = rr[ws >= 5]
                out.append(f"  {name} {lab}: ratio {rr.min():.3f}-{rr.max():.3f}"
                           + (f" ({hi.min():.3f}-{hi.max():.3f} from 5 rad/s)" if hi.size else ""))
    out += ["", "measured / predicted (creep model) growth of the holds that left the wall, min-max over speeds:", "",
            *_alpha_table(lambda name, lab, a: _range_cell(
                [r["growth_measured"] / r["growth_creep"] for r in fails if r["params"] == name and r["pipe"] == lab
                 and r["alpha"] == a and np.isfinite(r["growth_creep"]) and np.isfinite(r["growth_measured"])], ".2f"))]
    out.append("")
    if stay:
        z = np.array([r["z_rrms"] for r in stay])
        pd = np.array([r["phi_dot_rrms"] for r in stay])
        out.append(f"on the wall: z relative RMS {100 * z.min():.3g}-{100 * z.max():.3g} % (median {100 * np.median(z):.3g}), "
                   f"phi_dot {100 * pd.min():.2g}-{100 * pd.max():.2g} %")
    nocreep = [r for r in rows if not np.isfinite(r["growth_creep"])]
    out.append(f"creep prediction missing (held plant not settled in 0.1 s) at {len(set((r['params'], r['omega'], r['alpha']) for r in nocreep))} "
               "(table, speed, alpha): " + ", ".join(sorted({f"{r['params']} {r['omega']:g}/{r['alpha']:g}" for r in nocreep})))
    cpu = np.array([r["cpu"] for r in rows])
    cm = np.array([r["cpu_mujoco"] for r in rows])
    on = np.array([r["on_wall"] for r in rows])
    out.append(f"CPU per point: mean {cpu.mean():.3f} s (on the wall {cpu[on].mean():.3f}, left it {cpu[~on].mean():.3f}); "
               f"MuJoCo hold alone mean {cm.mean():.3f} s; total {cpu.sum():.0f} s for {len(rows)} points")
    out += ["", "| study path | table, pipe | duration [s] | peak rotor speed [rad/s] | alpha [rad] | whirl e-folds "
            "| envelope's budget [e-folds] | where | 5 s hold at the peak |", "|---|---|---|---|---|---|---|---|---|"]
    for pth in study_paths():
        site = place(rows, pth["params"], math.pi / 2, pth["t"], pth["phi_dot"], pth["alpha"])
        w, a, on_, tw = site["hold"]
        where = (f"inside, margin {site['margin']:.1f}" if site["inside"] else f"outside, by {-site['margin']:.1f}")
        out.append(f"| {pth['label']} | {pth['params']}, vertical | {site['duration']:.3g} | {site['speed_max']:.3g} | "
                   f"{site['alpha_min']:.2f}-{site['alpha_max']:.2f} | {site['efolds']:.2f} | {site['budget']:.1f} | "
                   f"{where} | {w:g} rad/s, {a:g}: {'on the wall' if on_ else f'left at {tw:.2f} s'} |")
    return "\n".join(out)


if __name__ == "__main__":
    if sys.argv[1:] == ["--figure"]:   # redraw from the CSV
        figure(read_rows(CSV), PNG)
    elif sys.argv[1:] == ["--summary"]:   # the tables of docs/envelope.md
        print(summary(read_rows(CSV)))
    elif sys.argv[1:]:
        sys.exit(f"usage: {sys.argv[0]} [--figure | --summary], got {' '.join(sys.argv[1:])!r}")
    else:
        main()
