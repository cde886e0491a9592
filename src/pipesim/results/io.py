"""Saving and loading run folders.

:func:`save_result` writes a :class:`~pipesim.results.result.Result` atomically (see
:mod:`pipesim.results.store`); :func:`load_result` reads one back from ``results.csv`` and
``manifest.json`` (and ``results.mat``, when present, for what the CSV does not hold: the
reference's derivatives and the loop's demand and saturation channels).
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from pipesim.errors import ConfigError
from pipesim.results.result import CSV_COLUMNS, STATUSES, Result

__all__ = ["save_result", "load_result", "read_manifest", "run_completed"]

_LOOP_CHANNELS = ("T_m_demand", "T_s_demand", "T_m_saturated", "T_s_saturated")


def save_result(result: Result, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write ``result`` as the run folder ``path`` (:meth:`Result.save`)."""
    return result.save(path, overwrite=overwrite)


def read_manifest(run_dir: str | Path) -> dict[str, Any]:
    """The parsed ``manifest.json`` of a run folder (:class:`~pipesim.errors.ConfigError` if missing or unreadable)."""
    if not isinstance(run_dir, (str, os.PathLike)):
        raise ConfigError(f"read_manifest(run_dir=...) must be the path of a run folder, got {run_dir!r} "
                          f"({type(run_dir).__name__})")
    p = Path(run_dir) / "manifest.json"
    try:
        m = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{str(run_dir)!r} is not a run folder: no manifest.json") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"manifest {str(p)!r} cannot be read: {exc}") from None
    if not isinstance(m, dict):
        raise ConfigError(f"manifest {str(p)!r} is not a JSON object")
    return m


def run_completed(run_dir: str | Path) -> dict[str, Any] | None:
    """The manifest of a run folder whose run finished (status ``ok``, or failed by the simulation
    itself: not interrupted, not stopped by the wall-time limit) and whose files are all there;
    None otherwise (no folder, no manifest, an interrupted run, ...)."""
    d = Path(run_dir)
    if not (d / "results.csv").is_file() or not (d / "results.mat").is_file():
        return None
    try:
        m = read_manifest(d)
    except ConfigError:
        return None
    status = m.get("status")
    cause = (m.get("failure") or {}).get("cause", "") if isinstance(m.get("failure"), dict) else ""
    if status == "ok" or (status == "failed" and cause != "wall-time limit"):
        return m
    return None


def _float_or_none(v):
    if v is None:
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def load_result(run_dir: str | Path) -> Result:
    """The :class:`~pipesim.results.result.Result` saved in ``run_dir``.

    Reads ``results.csv`` (the 12 standard columns and the plant's channels, named in the
    manifest with their units) and ``manifest.json`` (status, failure, wall time; the rest of it
    becomes ``Result.manifest``). From ``results.mat`` when present: ``ref`` (all six columns) and
    the demand/saturation channels; without it, ``ref`` holds ``phi_ref`` and ``alpha_ref`` and
    NaN derivatives. A CSV whose row count differs from the manifest's ``n_samples`` is refused.
    """
    if not isinstance(run_dir, (str, os.PathLike)):
        raise ConfigError(f"load_result(run_dir=...) must be the path of a run folder, got {run_dir!r} "
                          f"({type(run_dir).__name__})")
    d = Path(run_dir)
    m = read_manifest(d)
    csv_path = d / "results.csv"
    try:
        with open(csv_path, encoding="utf-8") as fh, warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)     # "input contained no data": refused below in one line
            header = fh.readline().strip().split(",")
            table = np.loadtxt(fh, delimiter=",", ndmin=2)
    except FileNotFoundError:
        raise ConfigError(f"{str(d)!r} is not a run folder: no results.csv") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(f"{str(csv_path)!r} cannot be read: {exc}") from None
    if tuple(header[:len(CSV_COLUMNS)]) != CSV_COLUMNS:
        raise ConfigError(f"{str(csv_path)!r}: expected the columns {','.join(CSV_COLUMNS)} first, got {','.join(header)}")
    if table.size == 0:
        table = np.zeros((0, len(header)))
    if table.shape[1] != len(header):
        raise ConfigError(f"{str(csv_path)!r}: {table.shape[1]} values a row, {len(header)} column names")
    n = m.get("n_samples")
    if n is not None and n != table.shape[0]:
        raise ConfigError(f"{str(csv_path)!r} has {table.shape[0]} rows, the manifest says {n}: the folder is incomplete")
    col = {name: table[:, k] for k, name in enumerate(header)}
    units = m.get("column_units") or {}
    extra = header[len(CSV_COLUMNS):]
    channel_units = {k: str(units.get(k, "")) for k in extra}
    x = np.column_stack([col["phi"], col["phi_dot"], col["alpha"], col["alpha_dot"]])
    u = np.column_stack([col["T_m"], col["T_s"]])
    ref = np.full((table.shape[0], 6), np.nan)
    ref[:, 0], ref[:, 3] = col["phi_ref"], col["alpha_ref"]
    channels = {"z": col["z"], "z_dot": col["z_dot"], "drag_force": col["drag_force"]}
    channels.update({k: col[k] for k in extra})
    mat_path = d / "results.mat"
    if mat_path.is_file():
        import scipy.io

        try:
            mat = scipy.io.loadmat(mat_path)
        except (OSError, ValueError) as exc:
            raise ConfigError(f"{str(mat_path)!r} cannot be read: {exc}") from None
        r = np.asarray(mat.get("ref", ref))
        if r.shape == ref.shape:
            ref = r.astype(float)
        for k in _LOOP_CHANNELS:
            if k in mat and np.asarray(mat[k]).size == table.shape[0]:
                channels[k] = np.asarray(mat[k], dtype=float).ravel()
    status = m.get("status", "ok")
    if status not in STATUSES:
        raise ConfigError(f"manifest of {str(d)!r}: status must be one of {', '.join(STATUSES)}, got {status!r}")
    failure = m.get("failure") if isinstance(m.get("failure"), dict) else {}
    keep = {k: v for k, v in m.items() if k not in ("status", "failure", "wall_time_s", "n_samples", "t_end_reached",
                                                     "summary", "versions", "git_revision", "csv_columns",
                                                     "column_units")}
    return Result(t=col["t"], x=x, u=u, ref=ref, channels=channels, status=status,
                  failure_time=_float_or_none(failure.get("time")), failure_cause=str(failure.get("cause", "")),
                  failure_message=str(failure.get("message", "")), wall_time=float(m.get("wall_time_s") or 0.0),
                  manifest=keep, channel_units=channel_units)
