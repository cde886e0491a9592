"""Benchmark of the analytic closed loop (prints figures; asserts nothing).

Scenario: Table 1, corrected plant in the vertical pipe with Eq. 60 drag (3 m/s) and
d(t) = sin t, SMC (tanh, Table 2 gains, corrected internal model), Eq. 61 reference over 4 s
(Eqs. 50-51 would be refused: alpha_d reaches the 1.4 rad margin at 3.74 s), 1 kHz control,
RK4 with the plant's default substeps (7 on Table 1: h lambda <= 2 for the axle friction's creep).

1. Wall time of one 4 s run (best and median of ``--repeat`` runs; target < 0.3 s), interleaved
   with the same run at ``--baseline-substeps`` (default 4, the fixed default before the stiff
   friction set it), and the ratio of the two.
2. A batch of ``--batch`` (1024) runs from different initial states, vectorised over the batch,
   against the same runs one by one (``--separate`` of them timed; fewer than the batch size
   extrapolates per run and says so). Target: the batch at least 20x faster per run.

``--clock cpu`` times this process's CPU time instead of the wall clock (on a shared machine the
wall clock also counts other users' turns).

Usage::

    python benchmarks/bench_analytic.py            # full: 1024 separate runs (~2 min)
    python benchmarks/bench_analytic.py --separate 64 --clock cpu
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from pipesim import load_params
from pipesim.controllers import SlidingModeController
from pipesim.loads.laws import make_disturbance, make_drag
from pipesim.dynamics import make_model
from pipesim.plants import AnalyticPlant
from pipesim.references import eq61_reference
from pipesim.simulate import simulate, simulate_batch

T_END = 4.0
DT = 1e-3


def build(substeps: int | None = None):
    p = load_params("table1")
    loads = [make_drag("eq60", p), make_disturbance("sin")]
    plant = AnalyticPlant(make_model("corrected", p), loads=loads, control_dt=DT, substeps=substeps)
    ctrl = SlidingModeController(make_model("corrected", p), switching="tanh")
    return plant, ctrl, eq61_reference()


def initial_states(n: int, seed: int = 1) -> np.ndarray:
    r0 = eq61_reference().sample(0.0)
    base = np.array([r0[0], r0[1], r0[3], r0[4]])
    rng = np.random.default_rng(seed)
    return base + rng.uniform([-0.1, -0.5, -0.05, -0.2], [0.1, 0.5, 0.05, 0.2], size=(n, 4))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--batch", type=int, default=1024)
    ap.add_argument("--separate", type=int, default=None, help="separate runs to time (default: the batch size)")
    ap.add_argument("--baseline-substeps", type=int, default=4,
                    help="RK4 substeps of the single run timed beside the default's (default 4)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall: perf_counter (default); cpu: this process's CPU time")
    args = ap.parse_args()
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    n_sep = args.batch if args.separate is None else min(args.separate, args.batch)

    plant, ctrl, ref = build()
    base_plant = build(args.baseline_substeps)[0]
    simulate(plant, ctrl, ref, t_end=0.1)  # warm-up (imports, caches)
    walls, base_walls = [], []
    for _ in range(args.repeat):       # interleaved: both see the same machine
        t0 = clock()
        r = simulate(plant, ctrl, ref, t_end=T_END)
        walls.append(clock() - t0)
        t0 = clock()
        rb = simulate(base_plant, ctrl, ref, t_end=T_END)
        base_walls.append(clock() - t0)
    print(f"single run: 4 s closed-loop SMC at 1 kHz (4000 control steps, RK4 x{plant.substeps} substeps): "
          f"best {min(walls):.3f} s, median {statistics.median(walls):.3f} s over {args.repeat} runs "
          f"(target < 0.3 s; {args.clock} clock); status {r.status}")
    print(f"  {r.summary_line()}")
    print(f"  at {base_plant.substeps} substeps: best {min(base_walls):.3f} s; the default costs "
          f"{min(walls) / min(base_walls):.2f} times as much; phi err rms {rb.summary()['phi_err_rms']:.4g} against "
          f"{r.summary()['phi_err_rms']:.4g} rad")

    x0 = initial_states(args.batch)
    t0 = clock()
    b = simulate_batch(plant, ctrl, ref, t_end=T_END, x0=x0)
    t_batch = clock() - t0
    e = np.abs(b.errors()[-1])
    print(f"batch of {args.batch}: {t_batch:.2f} s, {t_batch / args.batch * 1e3:.2f} ms per run; status {b.status}; "
          f"final |error| max phi {e[:, 0].max():.2e} alpha {e[:, 1].max():.2e} rad")

    t0 = clock()
    worst = 0.0
    for i in range(n_sep):
        ri = simulate(plant, ctrl, ref, t_end=T_END, x0=x0[i])
        if i < 8:
            worst = max(worst, float(np.max(np.abs(ri.x - b.x[:, i]))))
    t_sep = clock() - t0
    per_sep = t_sep / n_sep
    note = "" if n_sep == args.batch else f" (timed {n_sep}, extrapolated to {args.batch})"
    print(f"separate runs: {per_sep * args.batch:.1f} s for {args.batch}, {per_sep * 1e3:.1f} ms per run{note}")
    print(f"speed-up of the batch per run: {per_sep / (t_batch / args.batch):.1f}x (target >= 20x); "
          f"batch vs separate max |x| difference (first 8 runs) {worst:.1e}")


if __name__ == "__main__":
    main()
