"""Results of runs: the :class:`Result`, its files, and run folders that survive faults.

* :mod:`pipesim.results.result`: :class:`Result`, :class:`BatchResult`, the CSV columns;
* :mod:`pipesim.results.io`: :func:`save_result`, :func:`load_result`;
* :mod:`pipesim.results.store`: atomic run folders, :func:`prepare_output`, safe output names;
* :mod:`pipesim.results.provenance`: package versions, git revision, JSON-safe manifests.
"""

from pipesim.results.io import load_result, read_manifest, run_completed, save_result
from pipesim.results.provenance import git_revision, jsonable, package_versions
from pipesim.results.result import CSV_COLUMNS, CSV_UNITS, BatchResult, Result
from pipesim.results.store import child_path, prepare_output, reserve_default_dir

__all__ = ["Result", "BatchResult", "CSV_COLUMNS", "CSV_UNITS", "save_result", "load_result", "read_manifest",
           "run_completed", "prepare_output", "reserve_default_dir", "child_path", "package_versions",
           "git_revision", "jsonable"]
