"""Sweeps: one run description varied over grids and random samples, run on local processes or
Dask, resumable (:mod:`pipesim.sweeps.spec`, :mod:`~pipesim.sweeps.tasks`,
:mod:`~pipesim.sweeps.executors`, :mod:`~pipesim.sweeps.engine`, :mod:`~pipesim.sweeps.metrics`)."""

from pipesim.sweeps.engine import SweepOutcome, read_summary, run_sweep
from pipesim.sweeps.spec import SweepSpec, builtin_sweeps, load_sweep, sweep_from_mapping

__all__ = ["SweepSpec", "SweepOutcome", "load_sweep", "sweep_from_mapping", "builtin_sweeps", "run_sweep",
           "read_summary"]
