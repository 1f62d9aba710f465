"""The package's one on-disk cache: checksummed files written atomically.

Generated kernels (:mod:`diffdrive_gym.simulation.codegen`) and linear models
(:mod:`diffdrive_gym.simulation.linearize`) live in :func:`cache_dir` under names that hash
everything that determines their content (:func:`content_key`). Each file starts with a
one-line header carrying the SHA-256 of the rest, so a truncated or corrupted file is
detected (:func:`read_checksummed` returns None) and rebuilt. Every write, here and in
the scripts that save models and results, goes through :func:`write_atomically`: a
temporary file in the same directory, flushed, then moved over the target with
``os.replace``, so
a reader never sees half a file, even when two processes build the same entry at once.

The cache holds code that is imported (the generated kernels, numba's pickled machine
code), so it is refused, as ssh refuses a loose key file, unless it is private
(:func:`private_cache_dir`): owned by the user running the process and writable by no
one else. A location that cannot be used (no home directory, a path under a regular file,
a read-only directory when an entry must be built) raises :class:`CacheDirError` naming
``DIFFDRIVE_GYM_CACHE_DIR`` before anything is derived; there is no silent fallback to a
temporary directory, which would rebuild everything in every process. Processes that
build the same entry at once take turns on a lock file beside it (:func:`build_lock`),
so the first builds and the others find its result.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import os
import stat
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

try:
    import fcntl
except ImportError:  # not POSIX: no build lock (concurrent first builds both build)
    fcntl = None

CACHE_ENV_VAR = "DIFFDRIVE_GYM_CACHE_DIR"
HEADER_PREFIX = b"# diffdrive-gym cache, sha256="


class CacheDirError(OSError):
    """The cache location cannot be used, or is not private; the message says why and
    how to choose another (``DIFFDRIVE_GYM_CACHE_DIR``)."""


def _unusable(path: Path | str, why: str, fix: str = "") -> CacheDirError:
    return CacheDirError(f"the diffdrive-gym cache {str(path)!r} {why}; {fix}set "
                         f"{CACHE_ENV_VAR} to a directory of your own that only you can "
                         "write (created if missing)")


def cache_dir() -> Path:
    """``$DIFFDRIVE_GYM_CACHE_DIR``, else ``$XDG_CACHE_HOME/diffdrive_gym``, else
    ``~/.cache/diffdrive_gym`` (created on first write). CacheDirError if none of them
    can be resolved (no ``HOME`` and no home directory for the user)."""
    override = os.environ.get(CACHE_ENV_VAR)
    if override:
        return Path(override)
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        try:
            base = os.path.join(Path.home(), ".cache")
        except (RuntimeError, KeyError):  # no HOME and no passwd entry for this user
            raise _unusable("~/.cache/diffdrive_gym", "cannot be located: there is no "
                            "home directory (HOME is unset and the user has none)") from None
    return Path(base) / "diffdrive_gym"


def _trusted_owner(uid: int) -> bool:
    return uid in (os.geteuid(), 0)  # root can change anything anyway (ssh's rule)


def is_private(path: Path | str, st: os.stat_result | None = None) -> bool:
    """True if ``path`` is owned by this process's user (or root) and not writable by its
    group or by others: ssh's rule for a key file."""
    st = st or os.stat(path)
    return _trusted_owner(st.st_uid) and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


def check_private_dir(path: Path) -> None:
    """CacheDirError unless ``path`` is a directory that :func:`is_private`."""
    try:
        st = os.stat(path)
    except OSError as error:
        raise _unusable(path, f"cannot be read ({error.strerror})") from None
    if not stat.S_ISDIR(st.st_mode):
        raise _unusable(path, "is not a directory")
    if not _trusted_owner(st.st_uid):
        raise _unusable(path, f"is owned by uid {st.st_uid}, not by you (uid "
                        f"{os.geteuid()}): it holds code that is imported, so a directory "
                        "another user controls is refused")
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        who = "others" if st.st_mode & stat.S_IWOTH else "its group"
        raise _unusable(path, f"is writable by {who} (mode {stat.S_IMODE(st.st_mode):o}): "
                        "it holds code that is imported, so anyone who can write there "
                        "could run code in your processes",
                        fix=f"make it private (chmod go-w {str(path)!r}) or ")


def private_cache_dir(create: bool = True) -> Path:
    """:func:`cache_dir`, created (mode 0700, with numba's ``__pycache__`` beside the
    modules) if missing and ``create``, after checking that it and ``__pycache__`` are
    private directories (:func:`check_private_dir`: owned by you or root, writable by no
    one else). CacheDirError otherwise, naming ``DIFFDRIVE_GYM_CACHE_DIR``."""
    path = cache_dir()
    if create and not path.is_dir():
        try:
            path.mkdir(mode=0o700, parents=True)  # the parents with the umask's mode
        except FileExistsError:  # path is a file (check_private_dir says so), or a parent
            if not path.exists():
                raise _unusable(path, "cannot be created: a part of it is a file, not a "
                                "directory") from None
        except OSError as error:
            raise _unusable(path, f"cannot be created ({error.strerror})") from None
    check_private_dir(path)
    numba_dir = path / "__pycache__"
    if create and not numba_dir.exists():
        with contextlib.suppress(OSError):  # read-only: numba keeps its code elsewhere
            numba_dir.mkdir(mode=0o700)  # before numba makes it with the umask's mode
    if numba_dir.exists():
        check_private_dir(numba_dir)
    return path


@contextlib.contextmanager
def file_lock(path: Path, wait: bool = True) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``path`` (created, mode 0600) until the block ends;
    with ``wait=False``, BlockingIOError if another process holds it. OSError if the
    file cannot be created. No lock where ``fcntl`` does not exist (not POSIX)."""
    if fcntl is None:
        yield
        return
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        yield
    finally:
        os.close(fd)  # releases the lock


@contextlib.contextmanager
def build_lock(target: Path) -> Iterator[bool]:
    """Hold :func:`file_lock` on ``<target>.lock`` while building ``target``, so that
    processes building it at once take turns (the next one finds it built). Yields
    False, without locking, if the directory cannot be written: a read-only cache is
    still usable for the entries it holds (:func:`require_writable` says so otherwise)."""
    with contextlib.ExitStack() as stack:
        try:
            stack.enter_context(file_lock(target.with_name(target.name + ".lock")))
        except OSError:
            yield False
            return
        yield True


def require_writable(directory: Path) -> None:
    """CacheDirError, naming ``DIFFDRIVE_GYM_CACHE_DIR``, unless a file can be created
    in ``directory``: called before a cache entry is built, not after."""
    try:
        tempfile.TemporaryFile(dir=directory).close()
    except OSError as error:
        raise _unusable(directory, f"cannot be written ({error.strerror}), so the "
                        "kernels cannot be built there") from None


def distribution_version(distribution: str) -> str:
    """The installed version of a distribution, or "unknown"."""
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def content_key(parts: Iterable[str | bytes], *, toolchain: Iterable[str] = ()) -> str:
    """A 20-hex-digit hash of ``parts`` (sources, options) plus the Python version and
    the versions of the ``toolchain`` distributions (e.g. "sympy", "numba")."""
    digest = hashlib.sha256()
    for part in (sys.version, *(distribution_version(d) for d in toolchain), *parts):
        digest.update(part if isinstance(part, bytes) else part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:20]


def source_of(*module_files: str | Path) -> list[bytes]:
    """The bytes of source files (for :func:`content_key`)."""
    return [Path(f).read_bytes() for f in module_files]


def write_atomically(path: str | Path, data: str | bytes, mode: int = 0o644) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f"{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data.encode() if isinstance(data, str) else data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, mode)  # mkstemp makes it 0600; the cache is plain data
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_atomically(save: Callable[[Path], Any], path: str | Path) -> None:
    """Call ``save(tmp)`` for a temporary path beside ``path`` (e.g. SB3's ``model.save``),
    then rename it onto ``path``; nothing is left behind if ``save`` fails."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp{''.join(path.suffixes)}")
    try:
        save(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def save_atomically_together(saves: Mapping[str | Path, Callable[[Path], Any]]) -> None:
    """:func:`save_atomically` for a set of files that belong together (a model, its
    statistics, its metadata): every ``save(tmp)`` runs first, each temporary is synced to
    disk, then all are renamed in the given order (put the file that marks the set
    complete last). A failed save leaves the old files and no temporary; a kill can only
    fall between two renames, microseconds apart."""
    paths = [Path(path) for path in saves]
    temporaries = [path.with_name(f"{path.name}.{os.getpid()}.tmp{''.join(path.suffixes)}")
                   for path in paths]
    try:
        for path, tmp, save in zip(paths, temporaries, saves.values(), strict=True):
            path.parent.mkdir(parents=True, exist_ok=True)
            save(tmp)
            with open(tmp, "rb+") as handle:
                os.fsync(handle.fileno())
        for path, tmp in zip(paths, temporaries, strict=True):
            os.replace(tmp, path)
    finally:
        for tmp in temporaries:
            tmp.unlink(missing_ok=True)


TEMPORARY_MARK = ".tmp"
"""What every temporary name of :func:`write_atomically` and :func:`save_atomically`
contains (``<name>.<pid or random>.tmp[.suffix]``)."""


def remove_temporaries(directory: str | Path) -> list[Path]:
    """Delete the temporaries that killed writers left in ``directory`` and below (call it
    only where no writer runs: e.g. a training run's directory, under its lock); the
    paths removed."""
    removed = []
    for path in Path(directory).rglob(f"*{TEMPORARY_MARK}*"):
        if path.is_file() and (path.name.endswith(TEMPORARY_MARK)
                               or f"{TEMPORARY_MARK}." in path.name):
            path.unlink(missing_ok=True)
            removed.append(path)
    return removed


def save_figure(fig: Any, path: str | Path, dpi: int = 110) -> Path:
    """Save a matplotlib figure atomically (its format from the suffix) and close it."""
    path = Path(path)
    save_atomically(lambda tmp: fig.savefig(tmp, dpi=dpi, format=path.suffix[1:]), path)
    import matplotlib.pyplot as plt  # only the scripts that plot need matplotlib

    plt.close(fig)
    return path


def write_checksummed(path: str | Path, payload: bytes) -> None:
    """Atomically write the header line (checksum of ``payload``) and ``payload``."""
    header = HEADER_PREFIX + hashlib.sha256(payload).hexdigest().encode() + b"\n"
    write_atomically(path, header + payload)


def read_checksummed(path: str | Path) -> bytes | None:
    """The payload of a file written by :func:`write_checksummed`, or None if it is
    missing, unreadable or does not match its checksum."""
    try:
        data = Path(path).read_bytes()
    except OSError:
        return None
    header, _, payload = data.partition(b"\n")
    if not header.startswith(HEADER_PREFIX):
        return None
    if header[len(HEADER_PREFIX):] != hashlib.sha256(payload).hexdigest().encode():
        return None
    return payload
