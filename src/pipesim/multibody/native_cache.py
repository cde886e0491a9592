"""Compile a small C library once and load it only from a private, verified per-user cache.

Where the files live: ``$PIPESIM_CACHE`` if set, else ``$XDG_CACHE_HOME/pipesim`` (an absolute
``XDG_CACHE_HOME`` only, as the XDG specification says), else ``~/.cache/pipesim``. The folder is
created with mode 0700. Before anything in it is used, the folder must be owned by the current
user and give no permission to group or others (``chmod 700`` fixes a refused folder); a refused
folder costs one warning line on stderr and the library is built in a fresh private temporary
folder (removed once loaded) instead, so the run keeps the native speed.

A cache entry is ``<name>_<key>.so`` and ``<name>_<key>.sha256``. ``key`` digests everything
that determines the binary (source, compiler path and version, flags); the ``.sha256`` file holds
the digest of the library recorded when it was built. A library is loaded only if it is a
regular file (not a link) owned by the current user, not writable by group or others, and its
bytes hash to the recorded digest. The bytes are hashed through one open file descriptor and,
on Linux, loaded through that same descriptor (``/proc/self/fd/N``), so the file loaded is the
file hashed. Anything else (missing, truncated, planted, a link, a wrong digest) is rebuilt; its
constructor never runs. A build compiles in a private subfolder of the cache and moves the
result into place atomically, so concurrent processes never see a half-written library.

Threat covered: other users of the machine (the old location was a predictable folder under the
shared temp directory). A process running as the same user can change the Python source as well;
it is outside what a cache can defend against.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import stat
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["NativeBuild", "cache_folder", "check_private_folder", "load_library", "CACHE_ENV"]

CACHE_ENV = "PIPESIM_CACHE"
_MAX_RECORD_BYTES = 256


def _uid() -> int:
    return os.getuid()


def _warn(message: str) -> None:
    print(f"pipesim: warning: {message}", file=sys.stderr)


@dataclass(frozen=True)
class NativeBuild:
    """What to compile: ``compiler [flags] -o OUT SOURCE.c [libs]``.

    ``name`` is the file-name prefix of the cache entry; ``compiler`` a resolved executable path;
    ``depends_on`` names what else the binary depends on (e.g. the version of the headers), so a
    change of it gives a new cache entry.
    """

    name: str
    source: str
    compiler: str
    flags: tuple[str, ...] = ()
    libs: tuple[str, ...] = ()
    depends_on: tuple[str, ...] = ()

    def key(self) -> str:
        """16 hex digits of sha256 over the source, compiler (path and version), flags and
        ``depends_on``."""
        h = hashlib.sha256()
        for part in (self.source, os.path.realpath(self.compiler), _compiler_version(self.compiler),
                     *self.flags, "--", *self.libs, "--", *self.depends_on):
            h.update(part.encode())
            h.update(b"\0")
        return h.hexdigest()[:16]

    def stem(self) -> str:
        return f"{self.name}_{self.key()}"

    def command(self, source_file: Path, output: Path) -> list[str]:
        return [self.compiler, *self.flags, "-o", str(output), str(source_file), *self.libs]


_VERSIONS: dict[str, str] = {}


def _compiler_version(compiler: str) -> str:
    if compiler not in _VERSIONS:
        try:
            proc = subprocess.run([compiler, "--version"], capture_output=True, text=True, timeout=30)
            _VERSIONS[compiler] = proc.stdout.split("\n", 1)[0]
        except (OSError, subprocess.SubprocessError):
            _VERSIONS[compiler] = ""
    return _VERSIONS[compiler]


def cache_folder() -> Path:
    """The per-user cache folder (see the module docstring for the order of the choices)."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "pipesim"


def check_private_folder(folder: Path) -> str:
    """``""`` if ``folder`` is a folder owned by the current user with no group/other permission,
    else the reason it is refused."""
    try:
        st = os.stat(folder)          # follows a link: what counts is the folder written into
    except OSError as exc:
        return f"cannot inspect {folder}: {exc.strerror}"
    if not stat.S_ISDIR(st.st_mode):
        return f"{folder} is not a folder"
    if st.st_uid != _uid():
        return f"{folder} is owned by uid {st.st_uid}, not by the current user (uid {_uid()})"
    if st.st_mode & 0o077:
        return f"{folder} has mode {stat.S_IMODE(st.st_mode):04o}, expected 0700 (chmod 700 it)"
    return ""


def _prepare_folder(folder: Path) -> str:
    """Create ``folder`` (mode 0700) if missing, then check it; ``""`` if usable."""
    if not hasattr(os, "getuid"):
        return "the native cache needs a POSIX system (owner checks)"
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError as exc:
        return f"cannot create {folder}: {exc.strerror}"
    return check_private_folder(folder)


def _sha256_fd(fd: int) -> str:
    h = hashlib.sha256()
    os.lseek(fd, 0, os.SEEK_SET)
    while chunk := os.read(fd, 1 << 16):
        h.update(chunk)
    return h.hexdigest()


def _open_nofollow(path: Path) -> int:
    return os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0))


_USED_NAMES: set[str] = set()


def _load_fd(fd: int, path: Path) -> ctypes.CDLL:
    """Load the library open on ``fd`` (Linux: through the descriptor itself, so the bytes
    mapped are the bytes hashed; elsewhere by path, inside the private folder).

    The dynamic loader returns an already loaded library when the name matches, so a
    ``/proc/self/fd/N`` name is used once per process: a reused descriptor number is first
    duplicated to a number not used before.
    """
    if not os.path.isdir("/proc/self/fd"):
        return ctypes.CDLL(str(path))
    held = []
    try:
        while f"/proc/self/fd/{fd}" in _USED_NAMES:
            fd = os.dup(fd)
            held.append(fd)
        name = f"/proc/self/fd/{fd}"
        _USED_NAMES.add(name)
        return ctypes.CDLL(name)
    finally:
        for extra in held:
            os.close(extra)


def _read_record(path: Path) -> str:
    """The recorded hex digest, or ``""`` if the record is missing or malformed."""
    try:
        fd = _open_nofollow(path)
    except OSError:
        return ""
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_uid != _uid() or st.st_mode & 0o022:
            return ""
        text = os.read(fd, _MAX_RECORD_BYTES).decode("ascii", "replace").strip()
    finally:
        os.close(fd)
    return text if len(text) == 64 and all(c in "0123456789abcdef" for c in text) else ""


def _load_verified(library: Path, record: Path) -> tuple[ctypes.CDLL | None, str]:
    """``(library, "")`` if the cache entry passes every check, else ``(None, why)``."""
    expected = _read_record(record)
    try:
        fd = _open_nofollow(library)
    except OSError as exc:
        return None, f"cannot open {library.name}: {exc.strerror}"
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            return None, f"{library.name} is not a regular file"
        if st.st_uid != _uid() or st.st_mode & 0o022:
            return None, f"{library.name} is not owned by the current user or is writable by others"
        if not expected:
            return None, f"{library.name} has no valid hash record"
        if _sha256_fd(fd) != expected:
            return None, f"{library.name} does not match its recorded hash"
        try:
            return _load_fd(fd, library), ""
        except OSError as exc:
            return None, f"{library.name} failed to load: {exc}"
    finally:
        os.close(fd)


def _build(build: NativeBuild, folder: Path, publish: bool) -> ctypes.CDLL:
    """Compile in a private subfolder of ``folder``, load the result through the descriptor that
    was hashed, and (``publish``) record its digest and move it into place atomically."""
    stem = build.stem()
    with tempfile.TemporaryDirectory(prefix=f".build-{stem}-", dir=folder) as work:
        src, out = Path(work) / f"{stem}.c", Path(work) / f"{stem}.so"
        src.write_text(build.source)
        proc = subprocess.run(build.command(src, out), capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compilation failed: {' '.join(proc.stderr.split())[:500]}")
        fd = _open_nofollow(out)
        try:
            digest = _sha256_fd(fd)
            lib = _load_fd(fd, out)
        finally:
            os.close(fd)
        if publish:
            try:
                rec_tmp = Path(work) / f"{stem}.sha256"
                rec_tmp.write_text(digest + "\n")
                os.replace(rec_tmp, folder / f"{stem}.sha256")
                os.replace(out, folder / f"{stem}.so")
            except OSError as exc:        # full disk, ...: this process keeps the library it loaded
                _warn(f"native library built but not stored in {folder} ({exc.strerror}); "
                      "it will be built again next time")
    return lib


def load_library(build: NativeBuild, folder: Path | None = None) -> ctypes.CDLL:
    """The compiled library of ``build``: from the cache if its entry verifies, else rebuilt.

    ``folder`` defaults to :func:`cache_folder`. A refused folder costs one warning line and a
    build in a private temporary folder. Raises ``RuntimeError`` if compilation fails (the
    caller falls back to its Python path).
    """
    folder = cache_folder() if folder is None else Path(folder)
    problem = _prepare_folder(folder)
    if problem:
        return _build_private(build, problem)
    stem = build.stem()
    library, record = folder / f"{stem}.so", folder / f"{stem}.sha256"
    if os.path.lexists(library):
        lib, why = _load_verified(library, record)
        if lib is not None:
            return lib
        try:
            for path in (library, record):
                if os.path.lexists(path):
                    os.unlink(path)
        except OSError as exc:
            return _build_private(build, f"cache entry {library} rejected ({why}) and not removable "
                                         f"({exc.strerror})")
        _warn(f"native library cache entry rejected ({why}); rebuilding it")
    try:
        return _build(build, folder, publish=True)
    except OSError as exc:                # no room for the build folder, ...
        return _build_private(build, f"cannot build in {folder} ({exc.strerror})")


def _build_private(build: NativeBuild, problem: str) -> ctypes.CDLL:
    """Build in a fresh private temporary folder, removed once the library is loaded."""
    _warn(f"native library cache refused: {problem}; building in a private temporary folder")
    private = Path(tempfile.mkdtemp(prefix="pipesim-native-"))   # mode 0700, unpredictable name
    try:
        return _build(build, private, publish=False)
    finally:
        shutil.rmtree(private, ignore_errors=True)   # the loaded mapping outlives the file
