"""Where a run came from: package versions, git revision, and manifest values made JSON-safe."""

from __future__ import annotations

import dataclasses
import math
import platform
import subprocess
import sys
from importlib import metadata as importlib_metadata
from pathlib import Path

import numpy as np

__all__ = ["package_versions", "git_revision", "jsonable"]


def package_versions() -> dict[str, str | None]:
    """Versions of Python, pipesim and its main dependencies (None where not installed)."""
    out: dict[str, str | None] = {"python": sys.version.split()[0], "platform": platform.platform()}
    for pkg in ("pipesim", "numpy", "scipy", "mujoco", "sympy", "matplotlib"):
        try:
            out[pkg] = importlib_metadata.version(pkg)
        except importlib_metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def git_revision() -> str | None:
    """``git describe --always --dirty`` of the repository holding this package, or None."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "-C", str(here), "describe", "--always", "--dirty", "--abbrev=40"],
                             capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def jsonable(obj):
    """``obj`` with numpy values, paths, dataclasses and tuples turned into JSON types; a
    non-finite float becomes its string (``"nan"``, ``"inf"``), which JSON cannot hold."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else str(v)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return jsonable(dataclasses.asdict(obj))
    return obj
