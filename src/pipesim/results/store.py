"""Run folders that survive faults: checked before the run, written atomically, replaced safely.

A run folder holds only :data:`RUN_FILES`. It is written into a temporary folder beside the
target (``.NAME.tmp-XXXX``) and renamed into place once every file is complete and synced, so a
reader sees either no folder or a complete one; an interruption or a write error (full disk)
removes the temporary folder. A target that appeared meanwhile (another run saving into the same
folder) is refused, never mixed. Replacing (``overwrite``) renames the old folder aside, moves the
new one in and deletes the old one without following symbolic links; a folder holding anything
besides a run's own files is never replaced.

:func:`prepare_output` checks a target before a run starts (so a read-only or uncreatable
``--out`` is reported before the simulation, not after it); :func:`reserve_default_dir` gives
collision-free default names; :func:`child_path` builds output paths from names that must be
slugs and stay under their root.
"""

from __future__ import annotations

import datetime as _dt
import errno
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Callable

from pipesim.errors import ConfigError, OutputError

__all__ = ["RUN_FILES", "SLUG_RE", "prepare_output", "write_run_folder", "reserve_default_dir", "child_path",
           "write_file_atomic", "check_output_files", "publish_files", "staging_folder"]

#: The files of a run folder; a folder holding anything else is not replaced by ``--force``.
RUN_FILES = ("results.csv", "results.mat", "manifest.json")
#: Names that may become one path component: letters, digits, ``_`` and ``-`` (no dots, no slashes).
SLUG_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_\-]*$")


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def _exists(p: Path) -> bool:
    return p.exists() or p.is_symlink()


def _foreign_entries(folder: Path) -> list[str]:
    """Entries of ``folder`` that are not a run's own files (a symlinked run file counts as foreign
    only for what it is: the link itself is removed, never what it points to)."""
    return sorted(e.name for e in os.scandir(folder) if e.name not in RUN_FILES)


def _check_target(p: Path, force: bool, what: str, force_name: str = "--force") -> None:
    if p.is_symlink():
        if not force:
            raise ConfigError(f"{what} {str(p)!r} is a symbolic link; use {force_name} to replace the link "
                              "(what it points to is left alone)")
        return
    if not p.exists():
        return
    if not p.is_dir():
        raise ConfigError(f"{what} {str(p)!r} exists and is not a directory")
    if not any(p.iterdir()):
        return
    if not force:
        raise ConfigError(f"{what} {str(p)!r} exists and is not empty; use {force_name} to overwrite it")
    foreign = _foreign_entries(p)
    if foreign:
        shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
        raise ConfigError(f"{what} {str(p)!r} holds files that are not a run's ({shown}); "
                          f"{force_name} replaces only a run folder ({', '.join(RUN_FILES)})")


def prepare_output(path: str | Path, *, force: bool = False, what: str = "output folder",
                   force_name: str = "--force") -> Path:
    """Check, before a run starts, that a run folder can be saved at ``path``; returns it.

    Refused (:class:`~pipesim.errors.ConfigError`): an existing non-empty folder without
    ``force``; with ``force``, a folder holding files other than :data:`RUN_FILES`; a path that is
    a file; a parent that cannot be created or written (read-only, under a file). Creates the
    missing parent folders; the target itself is created only when the results are saved.
    ``force_name`` is how the caller spells ``force`` in messages (``overwrite=True`` in Python).
    """
    p = Path(path)
    _check_target(p, force, what, force_name)
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(dir=parent, prefix=f".{p.name}.probe-")
        os.rmdir(probe)
    except OSError as exc:
        raise ConfigError(f"{what} {str(p)!r} cannot be created: {_reason(exc)} "
                          f"(in {str(parent) or '.'!r})") from None
    return p


def reserve_default_dir(root: str | Path = "runs", prefix: str = "run") -> Path:
    """Create and return an empty, new folder ``root/PREFIX-YYYYmmdd-HHMMSS`` (``-2``, ``-3``, ...
    appended when that name is taken, e.g. by a run started in the same second)."""
    root = Path(root)
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"output folder {str(root)!r} cannot be created: {_reason(exc)}") from None
    for k in range(1, 10_000):
        p = root / (f"{prefix}-{stamp}" if k == 1 else f"{prefix}-{stamp}-{k}")
        try:
            p.mkdir()
            return p
        except FileExistsError:
            continue
        except OSError as exc:
            raise ConfigError(f"output folder {str(p)!r} cannot be created: {_reason(exc)}") from None
    raise ConfigError(f"no free output folder name {prefix}-{stamp}-N in {str(root)!r}")  # pragma: no cover


def child_path(root: str | Path, *names: str, what: str = "name") -> Path:
    """``root / names[0] / names[1] ...`` where every name is a slug (:data:`SLUG_RE`) and the
    resolved path (symbolic links followed) stays under the resolved ``root``."""
    for n in names:
        if not isinstance(n, str) or not SLUG_RE.match(n):
            raise ConfigError(f"{what} {n!r} cannot name an output folder: expected letters, digits, '_' and '-' "
                              "(no '/', '.', or leading '-')")
    root = Path(root)
    p = root.joinpath(*names)
    base = root.resolve()
    if not p.resolve().is_relative_to(base):
        raise ConfigError(f"output path {str(p)!r} resolves outside {str(root)!r} (a symbolic link?)")
    return p


def _fsync_tree(folder: Path) -> None:
    for e in os.scandir(folder):
        if e.is_file(follow_symlinks=False):
            fd = os.open(e.path, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _remove(p: Path) -> None:
    """Remove ``p`` without following symbolic links (a link is unlinked, a folder deleted)."""
    if p.is_symlink() or not p.is_dir():
        p.unlink(missing_ok=True)
    else:
        shutil.rmtree(p)


def write_run_folder(target: str | Path, write: Callable[[Path], None], *, overwrite: bool = False) -> Path:
    """Run ``write(tmp)`` into a fresh temporary folder beside ``target``, then rename it to ``target``.

    Without ``overwrite`` an existing non-empty ``target`` (one that appeared while the run was
    computing, say) is refused with :class:`~pipesim.errors.OutputError`; an empty one is replaced.
    With ``overwrite`` an existing run folder is replaced as a whole: no file of the previous run
    stays, and symbolic links in it (or the target itself being one) are removed, never written
    through. Any error or interruption removes the temporary folder and leaves ``target`` as it was.
    """
    target = Path(target)
    parent = target.parent
    if overwrite and _exists(target):
        _check_target(target, True, "output folder")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{target.name}.tmp-"))
    except OSError as exc:
        raise OutputError(f"results not saved: cannot create a folder in {str(parent)!r}: {_reason(exc)}") from None
    try:
        try:
            write(tmp)
            _fsync_tree(tmp)
        except OSError as exc:
            raise OutputError(f"results not saved in {str(target)!r}: writing failed ({_reason(exc)}); "
                              "nothing was left behind") from None
        if overwrite and _exists(target):
            old = Path(tempfile.mkdtemp(dir=parent, prefix=f".{target.name}.old-"))
            os.rename(target, old / "run")          # moves a symbolic link itself, not its target
            try:
                os.rename(tmp, target)
            except OSError:
                os.rename(old / "run", target)
                raise
            _remove(old / "run")
            os.rmdir(old)
        else:
            try:
                os.rename(tmp, target)
            except OSError as exc:
                if exc.errno in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR, errno.EISDIR):
                    raise OutputError(f"results not saved: {str(target)!r} appeared while this run was computing "
                                      "(another run saving there?); rerun with another --out") from None
                raise OutputError(f"results not saved in {str(target)!r}: {_reason(exc)}") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_file_atomic(path: str | Path, data: bytes | str, *, durable: bool = True) -> Path:
    """Write ``data`` (bytes, or text written as UTF-8) to ``path`` through a temporary file beside
    it, renamed into place when complete: a reader sees the old file or the whole new one, and a
    symbolic link at ``path`` is replaced by the file, never written through. An interruption or a
    write error leaves nothing behind. ``durable``: flushed to the disk before the rename (it then
    survives a crash of the machine too); False for many small files where a killed process is
    the case to survive (a sweep's member records)."""
    path = Path(path)
    if isinstance(data, str):
        data = data.encode("utf-8")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.tmp-")
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), 0o666 & ~_umask())       # as open() would create it, not mkstemp's 0600
            fh.write(data)
            if durable:
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def check_output_files(folder: str | Path, names, *, force: bool = False, what: str = "--out") -> Path:
    """Check, before the work starts, that the files ``names`` can be written into ``folder``.

    Refused (:class:`~pipesim.errors.ConfigError`): ``folder`` a symbolic link (give the folder it
    points to), a file, or a path that cannot be created or written; without ``force``, a folder
    that already holds one of ``names`` (the message names it). Other files in it are left alone.
    Creates nothing. Returns ``folder`` as a Path.
    """
    p = Path(folder)
    if p.is_symlink():
        raise ConfigError(f"{what} {str(p)!r} is a symbolic link; give the folder itself")
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{what} {str(p)!r} exists and is not a folder")
    if p.is_dir():
        taken = sorted(n for n in names if _exists(p / n))
        if taken and not force:
            raise ConfigError(f"{what} {str(p)!r} already holds {', '.join(taken)}; use --force to replace "
                              f"{'them' if len(taken) > 1 else 'it'}")
        for n in taken:
            if (p / n).is_dir() and not (p / n).is_symlink():
                raise ConfigError(f"{what} {str(p)!r}: {n!r} is a folder, not a file this command writes")
    probe_in = p if p.is_dir() else next((a for a in p.parents if a.exists()), Path("."))
    if not probe_in.is_dir():
        raise ConfigError(f"{what} {str(p)!r} cannot be created: {str(probe_in)!r} is not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(dir=probe_in, prefix=".pipesim-probe-"))
    except OSError as exc:
        raise ConfigError(f"{what} {str(p)!r} cannot be written: {_reason(exc)} (in {str(probe_in)!r})") from None
    return p


def publish_files(staged: str | Path, folder: str | Path, *, force: bool = False, what: str = "--out",
                  remove: tuple[str, ...] = ()) -> list[Path]:
    """Move every file written into the folder ``staged`` into ``folder`` (created if missing) and
    remove ``staged``; returns the new paths in name order.

    Each file is renamed into place whole, so none is left half-written; a symbolic link in
    ``folder`` with a file's name is replaced, never written through. Without ``force`` a name that
    appeared in ``folder`` meanwhile is refused (:class:`~pipesim.errors.OutputError`) before any
    file is moved. ``staged`` is removed in every case. With ``force``, the files ``remove`` (an
    earlier output of the same command that this one does not write) are unlinked from ``folder``, so
    no file of an earlier result stays beside the new ones.
    """
    staged, p = Path(staged), Path(folder)
    try:
        names = sorted(e.name for e in os.scandir(staged) if e.is_file(follow_symlinks=False))
        if p.is_symlink() or (p.exists() and not p.is_dir()):
            raise OutputError(f"{what} {str(p)!r} became a symbolic link or a file meanwhile; nothing was written")
        taken = [n for n in names if _exists(p / n)]
        if taken and not force:
            raise OutputError(f"{what} {str(p)!r}: {', '.join(taken)} appeared meanwhile; nothing was written "
                              "(rerun with --force to replace)")
        try:
            p.mkdir(parents=True, exist_ok=True)
            out = []
            for n in names:
                if (p / n).is_dir() and not (p / n).is_symlink():
                    raise OutputError(f"{what} {str(p)!r}: {n!r} is a folder; {n} not written")
                os.replace(staged / n, p / n)
                out.append(p / n)
            if force:
                for n in remove:
                    if n not in names and ((p / n).is_symlink() or (p / n).is_file()):
                        (p / n).unlink()
        except OSError as exc:
            raise OutputError(f"{what} {str(p)!r}: writing failed ({_reason(exc)})") from None
        return out
    finally:
        shutil.rmtree(staged, ignore_errors=True)


def staging_folder(folder: str | Path) -> Path:
    """A new empty temporary folder beside ``folder`` (created with its parents) for :func:`publish_files`."""
    p = Path(folder)
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(dir=parent, prefix=f".{p.name}.tmp-"))
    except OSError as exc:
        raise OutputError(f"cannot create a folder in {str(parent)!r}: {_reason(exc)}") from None
