"""The operating envelope on tyres (docs/tyres.md): Table 3 with the urethane tread, rotor speed x
alpha x pipe inclination (horizontal, 30 deg, vertical), 60 s holds with gravity on; the rigid
wheels' 5 s holds of the same points are docs/envelope.csv.

    PYTHONPATH=src nice -n 10 python scripts/tyre_envelope.py      # docs/tyres_envelope.csv, figure (~15 min)
    PYTHONPATH=src python scripts/tyre_envelope.py --figure        # the figure again from the CSV

Each point is the held screw (:class:`pipesim.stability.held.HeldScrew`: the rotor's speed held by
MuJoCo's own velocity servo, ``alpha`` by the differential's equalities, gravity on) for
``--t-end`` seconds, checked every 10 ms: a wheel below a tenth of ``F_N`` (``lost_wall``), a
rotor wheel's tread at Coulomb's bound for 20 ms (``slip``); the stator's largest offset and tilt
(a horizontal pipe's sag included: on creeping tyres the leg springs carry the weight) and the
axial speed at the end are recorded. Not the envelope's PI loop (docs/envelope.md): on tyres a sampled speed loop of
gain ``50 m_phi`` is unstable where ``m_phi`` is much more than the rotor's own inertia (alpha >=
0.45 on Table 3: the tread lets the rotor turn against the robot's mass at about 700 Hz;
docs/tyres.md), which would hide the whirl this table is about. Rows are appended as they are
computed; a stopped run resumes (points already in the CSV are skipped).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipesim.params import load_params, with_overrides  # noqa: E402
from pipesim.study.envelope import pipe_label  # noqa: E402

SPEEDS = (1.0, 2.0, 5.0, 10.0, 20.0, 40.0)
ALPHAS = (0.1, 0.3, 0.6, 0.9, 1.2)
PIPES = ("horizontal", math.radians(30.0), "vertical")
FIELDS = ("params", "pipe", "omega", "alpha", "t_end", "on_wall", "failure_time", "cause", "amplitude_max",
          "z_dot", "screw_z_dot", "cpu")


def hold(p, omega: float, alpha: float, pipe, t_end: float) -> dict:
    """One held screw (module docstring): ``on_wall``, ``failure_time``, ``cause``, the largest
    stator amplitude [m] and the axial speed over the last tenth of the hold [m/s]."""
    from pipesim.multibody.native_walls import TYRE, TYRE_HEADER, TYRE_ROW
    from pipesim.stability.held import HeldScrew, OperatingPoint

    held = HeldScrew(p, OperatingPoint(omega, alpha, pipe, True))
    c0 = time.process_time()
    held.start(None, max_offset=math.inf)
    pl, d = held.plant, held.data
    sl = pl._tyre_adr + TYRE_HEADER + TYRE["sliding"] + TYRE_ROW * np.arange(3)
    every = int(round(0.01 / held.dt))
    t0, z0 = d.time, None
    amp_max, slide_since, fail = 0.0, None, None
    lim = 0.1 * p.normal_force
    z_rec = []
    while d.time - t0 < t_end - 1e-9:
        held.advance(every)
        t = d.time - t0
        amp = held.amplitude()
        amp_max = max(amp_max, amp)
        z_rec.append((t, float(d.qpos[pl.idx.stator_qpos + 2])))
        if pl.normal_forces().min() < lim:
            fail = (t, "lost_wall")
        elif d.userdata[sl].any():
            slide_since = t if slide_since is None else slide_since
            if t - slide_since >= 0.02 - 1e-9:
                fail = (t, "slip")
        else:
            slide_since = None
        if fail or not np.isfinite(amp):
            fail = fail or (t, "diverged")
            break
    zr = np.array(z_rec)
    tail = zr[zr[:, 0] >= 0.9 * zr[-1, 0]]
    zd = float(np.polyfit(tail[:, 0], tail[:, 1], 1)[0]) if len(tail) > 2 else float("nan")
    return {"params": p.name, "pipe": pipe_label(pipe), "omega": omega, "alpha": alpha, "t_end": t_end,
            "on_wall": fail is None, "failure_time": fail[0] if fail else float("nan"),
            "cause": fail[1] if fail else "", "amplitude_max": amp_max, "z_dot": zd,
            "screw_z_dot": p.pipe_radius * math.tan(alpha) * omega, "cpu": time.process_time() - c0}


def run(out: Path, t_end: float) -> None:
    p = with_overrides(load_params("table3"), {"tyre_law": "creep", "wheel_material": "urethane"})
    done = set()
    if out.exists():
        with out.open() as f:
            done = {(r["pipe"], float(r["omega"]), float(r["alpha"])) for r in csv.DictReader(f)}
    new = not out.exists()
    with out.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        if new:
            w.writeheader()
        for pipe in PIPES:
            for omega in SPEEDS:
                for alpha in ALPHAS:
                    if (pipe_label(pipe), omega, alpha) in done:
                        continue
                    row = hold(p, omega, alpha, pipe, t_end)
                    w.writerow(row)
                    f.flush()
                    print(f"{row['pipe']:10s} {omega:5.1f} rad/s alpha {alpha:.1f}: "
                          f"{'on the wall' if row['on_wall'] else row['cause'] + ' at %.3g s' % row['failure_time']}"
                          f", amplitude max {row['amplitude_max']:.3g} m, z_dot {row['z_dot']:.4g} of the screw's "
                          f"{row['screw_z_dot']:.4g} m/s ({row['cpu']:.1f} s)", flush=True)


def figure(out: Path, fig_path: Path, rigid: Path = Path("docs/envelope.csv")) -> None:
    """Top row: the tyres' holds (this CSV); bottom row: the rigid wheels' 5 s holds of
    docs/envelope.csv (Table 3, the same speeds; its alpha grid)."""
    with out.open() as f:
        rows = list(csv.DictReader(f))
    with rigid.open() as f:
        rig = [r for r in csv.DictReader(f) if r["params"] == "table3" and float(r["omega"]) in SPEEDS]
    pipes = list(dict.fromkeys(r["pipe"] for r in rows))
    fig, axes = plt.subplots(2, len(pipes), figsize=(4.4 * len(pipes), 6.6), sharey=True, sharex=True)
    for col, pipe in enumerate(pipes):
        for row_i, (data, label) in enumerate(((rows, f"urethane tyres, {rows[0]['t_end']} s holds"),
                                               (rig, "rigid wheels, 5 s holds"))):
            ax = axes[row_i, col]
            for r in (r for r in data if r["pipe"] == pipe):
                ok = r["on_wall"] == "True"
                w, a = float(r["omega"]), float(r["alpha"])
                ax.plot(w, a, "o" if ok else "x", color="tab:green" if ok else "tab:red", ms=7)
                if not ok:
                    ax.annotate(f"{r['cause'][:4]} {float(r['failure_time']):.2g}", (w, a), fontsize=6,
                                xytext=(2, 4), textcoords="offset points")
            ax.set_xscale("log")
            ax.set_title(f"Table 3, {pipe}: {label}", fontsize=9)
            if row_i == 1:
                ax.set_xlabel("rotor speed [rad/s]")
            if col == 0:
                ax.set_ylabel("alpha [rad]")
    fig.suptitle("o: on the wall to the end; x: failed (cause: lost_wall, unstable (the whirl), slip; time [s])",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(fig_path, dpi=120)
    print(f"wrote {fig_path}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/tyres_envelope.csv"))
    ap.add_argument("--t-end", type=float, default=60.0)
    ap.add_argument("--figure", action="store_true", help="only draw the figure from the CSV")
    args = ap.parse_args()
    if not args.figure:
        run(args.out, args.t_end)
    figure(args.out, Path("docs/figures/tyres_envelope.png"))


if __name__ == "__main__":
    main()
