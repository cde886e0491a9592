"""Benchmark of the sweep executors (prints a table of ratios measured in one run; asserts nothing).

1. A MuJoCo sweep (``doa_adams`` cut to ``--mujoco-members`` members: SMC / LQR from offsets of
   the initial phi and alpha, Table 3, Eq. 60 drag) on the process pool with 2 workers against 1
   (target >= 1.8x on 2 free cores).
2. The same sweep on a Dask ``LocalCluster`` of 2 worker processes against the process pool of 2
   (target: overhead <= 10 %).
3. The analytic 32 x 32 domain-of-attraction grid (SMC on the corrected model, Table 1, Eq. 50,
   1.75 s, vectorised in batches of 512: one per worker) on the process pool of 2 (target < 10 s).
   A batch's time goes to numpy's per-call overhead on (512,) arrays: the model's terms (sin,
   cos, tanh; about 40 %), the loads and the RK4 stages; batches of 128 cost 2.4x more per member.
3b. The same grid on MuJoCo (SMC of the MATLAB study on the MuJoCo plant, 1.75 s; ``--mujoco-grid``
   0 leaves it out) on the process pool of 2 (target < 10 min).
4. Peak memory (RSS) of the workers of a fresh pool of 2 that ran one MuJoCo member and one
   analytic batch of 128 members (from each worker's own ``getrusage``; the pool may give both
   tasks to one worker, whose peak is then the larger).

Every timing includes starting the executor (the fork server or the cluster). The summaries of
the three MuJoCo sweeps are compared byte for byte (the numbers may not depend on the executor).

Usage::

    python benchmarks/bench_sweep.py                      # ~4 min on 2 free cores
    python benchmarks/bench_sweep.py --mujoco-grid 0      # ~1 min: without the MuJoCo grid
    python benchmarks/bench_sweep.py --mujoco-members 32  # quicker (startup then dominates the ratios)
"""

from __future__ import annotations

import argparse
import resource
import shutil
import tempfile
import time
from pathlib import Path


def _rss_task(task):
    """Run one sweep task, then the worker's peak RSS [MB] (Linux reports kB)."""
    from pipesim.sweeps.tasks import run_task

    run_task(task)
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _mujoco_spec(n: int):
    from pipesim.study.scenarios import scenario_run_keys
    from pipesim.sweeps.spec import sweep_from_mapping

    side = max(2, int(round((n / 2) ** 0.5)))
    data = {"name": "bench_mujoco", "base": {"scenario": "adams_study", "run": "smc_corrected", "t_end": 1.0},
            "axes": [{"key": "variant", "values": [{"name": "smc", "controller": "smc"},
                                                   {"name": "lqr", "controller": "lqr",
                                                    "controller_options": {"gains": "continuous"}}]},
                     {"key": "offset.phi", "start": -5.0, "stop": 5.0, "num": side},
                     {"key": "offset.alpha", "start": -0.5, "stop": 0.5, "num": side}]}
    return sweep_from_mapping(data, scenario_run=scenario_run_keys)


def _doa_spec(n: int):
    from pipesim.study.scenarios import scenario_run_keys
    from pipesim.sweeps.spec import sweep_from_mapping

    data = {"name": "bench_doa", "batch_size": 512,
            "base": {"scenario": "matlab_study", "run": "smc_corrected", "hold": "zoh", "t_end": 1.75},
            "axes": [{"key": "offset.phi", "start": -20.0, "stop": 20.0, "num": n},
                     {"key": "offset.alpha", "start": -1.4, "stop": 1.4, "num": n}]}
    return sweep_from_mapping(data, scenario_run=scenario_run_keys)


def _mujoco_grid_spec(n: int):
    from pipesim.study.scenarios import scenario_run_keys
    from pipesim.sweeps.spec import sweep_from_mapping

    data = {"name": "bench_doa_mujoco", "base": {"scenario": "matlab_study", "run": "smc_mujoco", "t_end": 1.75},
            "axes": [{"key": "offset.phi", "start": -20.0, "stop": 20.0, "num": n},
                     {"key": "offset.alpha", "start": -1.4, "stop": 1.4, "num": n}]}
    return sweep_from_mapping(data, scenario_run=scenario_run_keys)


def _timed(spec, tmp: Path, name: str, **kw) -> tuple[float, bytes]:
    from pipesim.sweeps import run_sweep

    out = tmp / name
    t0 = time.perf_counter()
    res = run_sweep(spec, out, **kw)
    wall = time.perf_counter() - t0
    assert res.complete, name
    return wall, (out / "summary.csv").read_bytes()


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mujoco-members", type=int, default=128)
    ap.add_argument("--grid", type=int, default=32)
    ap.add_argument("--mujoco-grid", type=int, default=32)
    args = ap.parse_args(argv)
    from pipesim.sweeps.executors import open_executor

    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    try:
        mj = _mujoco_spec(args.mujoco_members)
        t1, s1 = _timed(mj, tmp, "pool1", workers=1)
        t2, s2 = _timed(mj, tmp, "pool2", workers=2)
        td, sd = _timed(mj, tmp, "dask2", workers=2, scheduler="local")
        doa = _doa_spec(args.grid)
        tg, _ = _timed(doa, tmp, "doa", workers=2)
        tm = None
        if args.mujoco_grid:
            tm, _ = _timed(_mujoco_grid_spec(args.mujoco_grid), tmp, "doa_mujoco", workers=2)
        from pipesim.sweeps.tasks import make_tasks

        tasks = make_tasks(mj.members[:1], 1, (0.05, 0.05)) + make_tasks(doa.members[:128], 128, (0.05, 0.05))
        with open_executor(2) as ex:
            got = {id(t): r for t, r in ex.map_unordered(_rss_task, tasks)}
        rss = [got[id(t)] for t in tasks]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    n = len(mj.members)
    print(f"| measure | value | target |\n|---|---|---|")
    print(f"| MuJoCo sweep, {n} members x 1 s: pool 1 worker | {t1:.1f} s | |")
    print(f"| same, pool 2 workers | {t2:.1f} s (speed-up {t1 / t2:.2f}x) | >= 1.8x |")
    print(f"| same, Dask LocalCluster 2 workers | {td:.1f} s (overhead {100 * (td / t2 - 1):+.1f} % vs pool) | <= 10 % |")
    print(f"| summaries identical (pool 1, pool 2, Dask) | {s1 == s2 == sd} | True |")
    print(f"| analytic {args.grid} x {args.grid} DoA grid, 1.75 s, pool 2 workers | {tg:.1f} s | < 10 s |")
    if tm is not None:
        print(f"| MuJoCo {args.mujoco_grid} x {args.mujoco_grid} DoA grid, SMC, 1.75 s, pool 2 workers | "
              f"{tm:.0f} s ({tm / 60:.1f} min) | < 10 min |")
    print(f"| peak worker RSS after: one MuJoCo member; one analytic batch of 128 | "
          f"{rss[0]:.0f} MB; {rss[1]:.0f} MB | |")


if __name__ == "__main__":
    main()
