"""The result of a closed-loop run and its files.

A :class:`Result` is frozen and holds, at the ``n`` control instants (both ends included):

* ``t`` (n,) [s]; ``x`` (n, 4) ``(phi, phi', alpha, alpha')``; ``ref`` (n, 6) (see
  :mod:`pipesim.references`; NaN when there is no reference);
* ``u`` (n, 2) ``(T_m, T_s)`` [N m]: row ``k`` is the input held over ``[t_k, t_k+1)``; the last
  row is the controller's output at ``t_end``, recorded but not applied;
* ``channels`` (each (n,)): ``z`` [m], ``z_dot`` [m/s], ``drag_force`` [N] (every plant), the
  loop's ``T_m_demand``, ``T_s_demand`` [N m] and ``T_m_saturated``, ``T_s_saturated`` (1.0 where
  the limit clipped the input), and every further channel the plant records, listed with its
  unit in ``channel_units`` (the MuJoCo plant's wheel forces, slips, leg compressions, ...).

``status`` is ``"ok"``, ``"failed"`` (the plant or the controller stopped the run; or the
wall-time limit) or ``"interrupted"`` (Ctrl-C); the rows computed up to then are kept, with
``failure_time``, ``failure_cause`` and ``failure_message``.

:meth:`Result.save` writes a run folder atomically (:mod:`pipesim.results.store`):
``results.csv`` (the 12 :data:`CSV_COLUMNS`, then the plant's channels in ``channel_units``
order), ``results.mat`` (``scipy.io.savemat``: every CSV column as a vector plus ``x``, ``u``,
``ref`` and every channel) and ``manifest.json`` (run description, parameters, versions, git
revision, wall time, status, columns with units).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from pipesim.checks import check_bool, found
from pipesim.errors import ConfigError
from pipesim.results.provenance import git_revision, jsonable, package_versions
from pipesim.results.store import prepare_output, write_run_folder

__all__ = ["Result", "BatchResult", "CSV_COLUMNS", "CSV_UNITS", "STATUSES"]

CSV_COLUMNS = ("t", "phi", "phi_dot", "alpha", "alpha_dot", "z", "z_dot", "T_m", "T_s",
               "phi_ref", "alpha_ref", "drag_force")
#: Unit of each standard column.
CSV_UNITS = {"t": "s", "phi": "rad", "phi_dot": "rad/s", "alpha": "rad", "alpha_dot": "rad/s", "z": "m",
             "z_dot": "m/s", "T_m": "N m", "T_s": "N m", "phi_ref": "rad", "alpha_ref": "rad", "drag_force": "N"}
STATUSES = ("ok", "failed", "interrupted")


@dataclass(frozen=True)
class _Series:
    """The fields a run and a batch of runs both begin with: the time series, the status and the failure."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    ref: np.ndarray
    channels: Mapping[str, np.ndarray]
    status: str = "ok"
    failure_time: float | None = None
    failure_cause: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"


@dataclass(frozen=True)
class Result(_Series):
    """Time series of one closed-loop run (see module docstring for shapes and units)."""

    failure_message: str = ""
    wall_time: float = 0.0
    manifest: Mapping[str, Any] = field(default_factory=dict)
    #: The plant's further channels (each in ``channels``), in column order, with their units.
    channel_units: Mapping[str, str] = field(default_factory=dict)

    @property
    def interrupted(self) -> bool:
        return self.status == "interrupted"

    @property
    def csv_columns(self) -> tuple[str, ...]:
        """The 12 :data:`CSV_COLUMNS` followed by the plant's channels."""
        return CSV_COLUMNS + tuple(self.channel_units)

    def column_units(self) -> dict[str, str]:
        """Unit of every CSV column, in order."""
        return {**CSV_UNITS, **self.channel_units}

    def errors(self) -> np.ndarray:
        """Tracking errors ``(phi - phi_d, alpha - alpha_d)`` [rad], shape (n, 2)."""
        return np.stack([self.x[:, 0] - self.ref[:, 0], self.x[:, 2] - self.ref[:, 3]], axis=-1)

    def summary(self) -> dict[str, float]:
        """RMS and max tracking errors [rad], max ``|T_m|``, ``|T_s|`` [N m], saturation counts."""
        e = self.errors()
        out: dict[str, float] = {}
        for k, nm in enumerate(("phi", "alpha")):
            ek = e[:, k]
            fin = np.isfinite(ek)
            out[f"{nm}_err_rms"] = float(np.sqrt(np.mean(ek[fin] ** 2))) if fin.any() else float("nan")
            out[f"{nm}_err_max"] = float(np.max(np.abs(ek[fin]))) if fin.any() else float("nan")
        out["T_m_max"] = float(np.max(np.abs(self.u[:, 0]))) if len(self.u) else float("nan")
        out["T_s_max"] = float(np.max(np.abs(self.u[:, 1]))) if len(self.u) else float("nan")
        for nm in ("T_m", "T_s"):
            sat = self.channels.get(f"{nm}_saturated")
            out[f"{nm}_saturated_samples"] = int(np.sum(sat)) if sat is not None else 0
        for ev in self.manifest.get("events") or ():   # pipe-world events (MuJoCo): counts per kind
            key = f"events_{ev['kind']}"
            out[key] = out.get(key, 0) + 1
            if ev["kind"] == "stuck":     # [s] the time spent stuck, over its events
                out["stuck_time"] = out.get("stuck_time", 0.0) + float(ev["t_end"] - ev["t"])
        return out

    def summary_line(self) -> str:
        """One line: RMS/max errors of phi and alpha, max |T_m|, |T_s|, status."""
        s = self.summary()

        def err(nm):
            rms, mx = s[f"{nm}_err_rms"], s[f"{nm}_err_max"]
            if not (np.isfinite(rms) and np.isfinite(mx)):
                return f"{nm} err n/a (no reference)"
            return f"{nm} err rms {rms:.3e} max {mx:.3e} rad"
        line = (f"{err('phi')} | {err('alpha')} | "
                f"max|T_m| {s['T_m_max']:.4g} N m | max|T_s| {s['T_s_max']:.4g} N m")
        nsat = s["T_m_saturated_samples"] + s["T_s_saturated_samples"]
        if nsat:
            line += f" | saturated samples T_m {s['T_m_saturated_samples']}, T_s {s['T_s_saturated_samples']}"
        events = {k[len("events_"):]: v for k, v in s.items() if k.startswith("events_")}
        if events:
            line += " | events: " + ", ".join(f"{v} {k}" for k, v in events.items())
        stopped = self.manifest.get("stopped_on")
        if self.ok and stopped:
            line += (f" | ok, stopped on {stopped['kind']} at t = {self.t[-1]:.4g} s, simulated in "
                     f"{self.wall_time:.3g} s")
        elif self.ok:
            line += f" | ok, {self.t[-1]:.4g} s simulated in {self.wall_time:.3g} s"
        elif self.interrupted:
            reached = f"{self.t[-1]:.6g}" if len(self.t) else "none"
            line += f" | INTERRUPTED at t = {self.failure_time:.6g} s (rows up to t = {reached} s kept)"
        else:
            line += f" | FAILED at t = {self.failure_time:.6g} s: {self.failure_cause}"
        return line

    def csv_table(self) -> np.ndarray:
        """The CSV columns (:attr:`csv_columns`) as an (n, 12 + extra) array."""
        c = self.channels
        cols = [self.t, self.x, c["z"], c["z_dot"], self.u, self.ref[:, 0], self.ref[:, 3], c["drag_force"]]
        cols += [c[k] for k in self.channel_units]
        return np.column_stack(cols)

    def full_manifest(self) -> dict[str, Any]:
        """Manifest: run options and descriptions, versions, git revision, wall time, status, summary."""
        m = dict(self.manifest)
        m.update({
            "status": self.status,
            "failure": None if self.ok else {"time": self.failure_time, "cause": self.failure_cause,
                                             "message": self.failure_message},
            "wall_time_s": self.wall_time,
            "n_samples": int(len(self.t)),
            "t_end_reached": float(self.t[-1]) if len(self.t) else None,
            "summary": self.summary(),
            "versions": package_versions(),
            "git_revision": git_revision(),
            "csv_columns": list(self.csv_columns),
            "column_units": self.column_units(),
        })
        return m

    def write_files(self, folder: Path) -> None:
        """Write ``results.csv``, ``results.mat`` and ``manifest.json`` into the existing ``folder``
        (no atomicity here: :meth:`save` calls it on a temporary folder)."""
        import scipy.io

        table = self.csv_table()
        cols = self.csv_columns
        np.savetxt(folder / "results.csv", table, delimiter=",", header=",".join(cols), comments="", fmt="%.17g")
        mat: dict[str, Any] = {name: table[:, k] for k, name in enumerate(cols)}
        mat.update({"x": self.x, "u": self.u, "ref": self.ref, "status": self.status})
        for k, v in self.channels.items():
            mat.setdefault(k, np.asarray(v))
        scipy.io.savemat(folder / "results.mat", mat, do_compression=True)
        (folder / "manifest.json").write_text(json.dumps(jsonable(self.full_manifest()), indent=2), encoding="utf-8")

    def save(self, directory: str | Path, *, overwrite: bool = False) -> Path:
        """Write the run folder ``directory`` atomically (see :mod:`pipesim.results.store`).

        An existing non-empty folder is refused unless ``overwrite`` is True; it is then replaced
        as a whole (only a folder holding nothing but a run's files is replaced).
        """
        if not isinstance(directory, (str, os.PathLike)):
            raise ConfigError(f"Result.save(directory=...) must be a path, got {found(directory)}")
        overwrite = check_bool(overwrite, "Result.save(overwrite=...)")   # "no" must not mean yes
        d = prepare_output(directory, force=overwrite, force_name="Result.save(..., overwrite=True)")
        return write_run_folder(d, self.write_files, overwrite=overwrite)


@dataclass(frozen=True)
class BatchResult(_Series):
    """Time series of a batch of runs: ``x`` (n, nb, 4), ``u`` (n, nb, 2), ``ref`` (n, 6), channels (n, nb)."""

    wall_time: float = 0.0
    #: Each member's status, failure time [s] (NaN if ok), cause and number of rows computed;
    #: a failed member's rows after its failure are NaN.
    member_status: tuple[str, ...] = ()
    member_failure_time: np.ndarray | None = None
    member_failure_cause: tuple[str, ...] = ()
    member_rows: np.ndarray | None = None

    def member(self, i: int, manifest: Mapping[str, Any] | None = None) -> Result:
        """Member ``i`` as a :class:`Result` of the rows it computed (no saturation flags)."""
        n = int(self.member_rows[i]) if self.member_rows is not None else len(self.t)
        st = self.member_status[i] if self.member_status else self.status
        ft = self.member_failure_time[i] if self.member_failure_time is not None else self.failure_time
        u = self.u[:n, i]
        channels = {"z": self.channels["z"][:n, i], "z_dot": self.channels["z_dot"][:n, i],
                    "drag_force": self.channels["drag_force"][:n, i],
                    "T_m_demand": u[:, 0], "T_s_demand": u[:, 1]}
        return Result(t=self.t[:n].copy(), x=self.x[:n, i].copy(), u=u.copy(), ref=self.ref[:n].copy(),
                      channels=channels, status=st, failure_time=None if st == "ok" else float(ft),
                      failure_cause=self.member_failure_cause[i] if self.member_failure_cause else self.failure_cause,
                      manifest=dict(manifest or {}))

    def errors(self) -> np.ndarray:
        """``(phi - phi_d, alpha - alpha_d)`` [rad], shape (n, nb, 2)."""
        return np.stack([self.x[..., 0] - self.ref[:, None, 0], self.x[..., 2] - self.ref[:, None, 3]], axis=-1)
