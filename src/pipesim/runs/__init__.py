"""Runs: one description of a run (:class:`~pipesim.runs.spec.RunSpec`) and one way to execute it
(:func:`~pipesim.runs.execute.execute`), used by ``pipesim run``, the scenarios, ``reproduce`` and
the Python API alike."""

from pipesim.runs.execute import BuiltRun, build_run, check_run_size, execute
from pipesim.runs.spec import RUN_DEFAULTS, RUN_KEYS, RunSpec

__all__ = ["RunSpec", "RUN_DEFAULTS", "RUN_KEYS", "BuiltRun", "build_run", "execute", "check_run_size"]
