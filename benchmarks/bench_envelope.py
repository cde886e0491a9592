"""Cost of the operating envelope (docs/envelope.md): seconds per operating point, against bare ``mj_step``.

For a few points of ``scripts/envelope.py`` (a hold that stays on the wall for 5 s, holds that
leave it at 0.6-1.1 s) it times, in this process's CPU time (``--clock wall`` for the wall clock),
best of ``--repeat``:

* ``point``: :func:`pipesim.study.envelope.envelope_point` with the prediction given (what the
  script pays per row: the MuJoCo hold, and where it stayed on the wall the corrected model's hold
  and the comparison);
* ``mujoco hold``: the MuJoCo hold alone (:func:`~pipesim.study.envelope.hold_run`: plant build,
  reset with its leg settle, the PI speed loop and the steering hold, sampling, failure checks);
* ``bare mj_step``: ``mj_step`` replaying that very hold (the recorder and replay of
  ``benchmarks/bench_mujoco.py``: the MuJoCo state after the reset, every interval's inputs, the
  same native wall callback; the final state is checked to match the hold's bit for bit), so the
  ratio hold / bare is what the plant, the loop and the checks cost on top of the physics;
* ``prediction``: :func:`~pipesim.study.envelope.predicted_growth` (the rolling model, and the
  creep model, which reads MuJoCo's creep coefficients from a held plant run for 0.1 s); the script
  pays it once per (table, speed, alpha), i.e. once for three pipes.

Run: ``python benchmarks/bench_envelope.py [--repeat N] [--clock cpu|wall]``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from pipesim.params import load_params  # noqa: E402
from pipesim.plants import make_plant  # noqa: E402
from pipesim.study.envelope import envelope_point, hold_run, predicted_growth  # noqa: E402

POINTS = (("table3", "vertical", 2.0, 0.3), ("table3", "vertical", 10.0, 0.8), ("table3", "horizontal", 10.0, 0.3),
          ("table3", math.pi / 6, 5.0, 0.45), ("table1", "vertical", 5.0, 0.3))
T_END = 5.0


def _bench_mujoco():
    spec = importlib.util.spec_from_file_location("bench_mujoco", Path(__file__).with_name("bench_mujoco.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _recorder(bm):
    class Recorder(bm._Recorder):
        """bench_mujoco's recorder, also keeping ``(qpos, qvel)`` after the last interval that finished."""

        last = None

        def step(self, u) -> None:
            super().step(u)
            d = self._plant.data
            self.last = np.concatenate([d.qpos, d.qvel])

    return Recorder


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f"--repeat must be >= 1, got {args.repeat}")
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    bm = _bench_mujoco()
    print(f"clock: {args.clock}, best of {args.repeat}")
    print(f"{'point':<36} {'held [s]':>8} {'steps':>6} {'point [s]':>9} {'hold [s]':>8} {'bare [s]':>8} "
          f"{'hold/bare':>9} {'predict [s]':>11}")
    tot = {"point": 0.0, "hold": 0.0, "bare": 0.0, "pred": 0.0}
    for name, pipe, omega, alpha in POINTS:
        p = load_params(name)
        best = {k: math.inf for k in tot}
        for _ in range(args.repeat):
            c0 = clock()
            pred = predicted_growth(p, omega, alpha)
            best["pred"] = min(best["pred"], clock() - c0)
            c0 = clock()
            row = envelope_point(p, omega, alpha, pipe, t_end=T_END, prediction=pred)
            best["point"] = min(best["point"], clock() - c0)
            c0 = clock()
            plant = make_plant("mujoco", p, pipe=pipe, gravity=True)
            rec = _recorder(bm)(plant)
            hold_run(rec, omega, alpha, T_END)
            best["hold"] = min(best["hold"], clock() - c0)
            # a failed hold's last interval stopped inside its step: the replay is of the intervals it finished
            bare, final = bm.replay(plant, rec, clock)
            best["bare"] = min(best["bare"], bare)
        held = T_END if row["on_wall"] else row["failure_time"]
        same = "" if np.array_equal(final, rec.last) else "  (replay differs from the hold)"
        label = f"{name} {row['pipe']} {omega:g} rad/s alpha {alpha:g}"
        print(f"{label:<36} {held:8.3f} {row['steps']:6d} {best['point']:9.3f} {best['hold']:8.3f} {best['bare']:8.3f} "
              f"{best['hold'] / best['bare']:9.2f} {best['pred']:11.3f}{same}")
        for k in tot:
            tot[k] += best[k]
    n = len(POINTS)
    print(f"mean per point: {tot['point'] / n:.3f} s (MuJoCo hold {tot['hold'] / n:.3f} s, bare mj_step "
          f"{tot['bare'] / n:.3f} s, ratio {tot['hold'] / tot['bare']:.2f}); prediction {tot['pred'] / n:.3f} s "
          f"per (table, speed, alpha)")


if __name__ == "__main__":
    main()
