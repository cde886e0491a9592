"""Where a sweep's tasks run: a local process pool or a Dask cluster, behind one interface.

:func:`open_executor` returns a context manager whose ``map_unordered(fn, tasks)`` yields
``(task, fn(task))`` as tasks finish. ``scheduler=None``: a pool of ``workers`` local processes
(started by a fork server that has imported pipesim once; workers ignore Ctrl-C, which the
parent handles by stopping them); ``"local"``: a Dask ``LocalCluster`` of ``workers`` single-
threaded worker processes; ``"tcp://HOST:PORT"``: the Dask scheduler at that address (its
workers must be able to import pipesim). Dask is the ``cluster`` extra.
"""

from __future__ import annotations

import os
import signal
from typing import Any, Callable, Iterator, Sequence

from pipesim.errors import ConfigError

__all__ = ["open_executor", "default_workers", "check_scheduler"]


#: Local worker processes per usable core at most (more only thrash: every run is CPU-bound).
MAX_WORKERS_PER_CORE = 8


def default_workers() -> int:
    """Cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def check_scheduler(scheduler: str | None) -> str | None:
    """``None``, ``"local"`` or a ``tcp://HOST:PORT`` address; else a one-line error."""
    if scheduler is None or scheduler == "local":
        return scheduler
    if isinstance(scheduler, str) and scheduler.startswith(("tcp://", "tls://")) and ":" in scheduler[6:]:
        return scheduler
    raise ConfigError(f"--scheduler must be 'local' (a Dask LocalCluster) or a scheduler address tcp://HOST:PORT, "
                      f"got {scheduler!r}")


def _quiet_worker() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _Pool:
    kind = "process pool"

    def __init__(self, workers: int):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["pipesim.sweeps.tasks", "pipesim.runs", "pipesim.simulate"])
        self.workers = workers
        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_quiet_worker)

    def map_unordered(self, fn: Callable, tasks: Sequence[Any]) -> Iterator[tuple[Any, Any]]:
        from concurrent.futures import as_completed

        futs = {self.pool.submit(fn, t): t for t in tasks}
        for f in as_completed(futs):
            yield futs[f], f.result()

    def close(self, abort: bool) -> None:
        if abort:
            # stop the members being computed now: their work is redone on --resume
            procs = list(getattr(self.pool, "_processes", {}).values())
            self.pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                p.terminate()
            for p in procs:
                p.join(5)
        else:
            self.pool.shutdown(wait=True)


class _Dask:
    def __init__(self, workers: int, address: str):
        from pipesim.extras import require

        require("distributed", "--scheduler (Dask)")
        from distributed import Client, LocalCluster

        self.cluster = None
        if address == "local":
            self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None, silence_logs=40)
            self.client = Client(self.cluster)
            self.kind = "dask LocalCluster"
        else:
            try:
                self.client = Client(address, timeout=10)
            except (OSError, TimeoutError) as exc:
                raise ConfigError(f"--scheduler {address}: cannot connect ({exc})") from None
            self.kind = f"dask scheduler {address}"
        self.workers = len(self.client.scheduler_info().get("workers", {})) or workers

    def map_unordered(self, fn: Callable, tasks: Sequence[Any]) -> Iterator[tuple[Any, Any]]:
        from distributed import as_completed

        futs = {}
        for t in tasks:
            futs[self.client.submit(fn, t, pure=False)] = t
        for f in as_completed(list(futs)):
            yield futs[f], f.result()

    def close(self, abort: bool) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


class _Executor:
    def __init__(self, workers: int, scheduler: str | None):
        self.impl = _Pool(workers) if scheduler is None else _Dask(workers, scheduler)

    def __enter__(self):
        return self.impl

    def __exit__(self, exc_type, exc, tb):
        self.impl.close(abort=exc_type is not None)
        return False


def open_executor(workers: int | None = None, scheduler: str | None = None) -> _Executor:
    """The executor for ``workers`` (default: the cores) on ``scheduler`` (see the module docstring)."""
    n = default_workers() if workers is None else workers
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ConfigError(f"--workers must be an integer >= 1, got {workers!r}")
    scheduler = check_scheduler(scheduler)
    limit = MAX_WORKERS_PER_CORE * default_workers()
    if scheduler is None or scheduler == "local":
        if n > limit:   # every worker is a process of its own here: 10^5 would fork-bomb the machine
            raise ConfigError(f"--workers must be at most {limit} on this machine ({MAX_WORKERS_PER_CORE} per core "
                              f"this process may use: the runs are CPU-bound), got {n}")
    return _Executor(n, scheduler)
