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
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import sys
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

CACHE_ENV_VAR = "DIFFDRIVE_GYM_CACHE_DIR"
HEADER_PREFIX = b"# diffdrive-gym cache, sha256="


def cache_dir() -> Path:
    """``$DIFFDRIVE_GYM_CACHE_DIR``, else ``$XDG_CACHE_HOME/diffdrive_gym``, else
    ``~/.cache/diffdrive_gym`` (created on first write)."""
    override = os.environ.get(CACHE_ENV_VAR)
    if override:
        return Path(override)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    return Path(base) / "diffdrive_gym"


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
