"""Atomic file writes: a temporary file in the same folder, fsync, then rename over the target.

A write that fails (a full disk, ``ENOSPC``, on writing or on the rename; a read-only file system; ...)
leaves the previous file untouched and no temporary file behind, and raises ``AtomicWriteError`` (an
``OSError`` and a ``SkyduelError``, so the CLI prints one line) naming the file. ``DamagedFileError``
is what readers of a run directory raise for a truncated or foreign file, with what to do about it.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from skyduel.errors import ConfigError, SkyduelError

__all__ = ["AtomicWriteError", "DamagedFileError", "atomic_path", "atomic_write_bytes", "atomic_write_text",
           "atomic_write_with"]


class AtomicWriteError(SkyduelError, OSError):
    """An atomic write failed; the previous version of the file is unchanged."""

    def __str__(self) -> str:
        """The message without OSError's ``[Errno N]`` prefix."""
        return str(self.strerror)


class DamagedFileError(ConfigError):
    """A file that a run depends on is truncated, garbage or inconsistent; the message says what to do."""

    def __init__(self, path: str | os.PathLike[str], problem: str, fix: str) -> None:
        """Build ``<path> is damaged (<problem>); <fix>`` (``problem`` is cut to its first line)."""
        first_line = str(problem).strip().splitlines()[0] if str(problem).strip() else "unreadable"
        super().__init__(f"{path} is damaged ({first_line[:200]}); {fix}")
        self.path = Path(path)


_replace = os.replace
"""The rename of every atomic write (a seam where tests inject faults such as ``ENOSPC``)."""


def _write_failed(target: Path, error: OSError) -> AtomicWriteError:
    """The ``AtomicWriteError`` for a failed write of ``target``."""
    reason = os.strerror(error.errno) if error.errno else str(error)
    return AtomicWriteError(error.errno or 0, f"writing {target} failed ({reason}); the previous version of "
                            "the file is unchanged")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically.

    An exception (or a kill) before the rename leaves any existing file at ``path`` untouched; an
    ``OSError`` while writing or renaming is raised as ``AtomicWriteError`` naming ``path``.
    """
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        os.close(handle)
    except OSError as error:
        raise _write_failed(target, error) from error
    temporary_path = Path(temporary)
    try:
        try:
            yield temporary_path
            with open(temporary_path, "rb+") as stream:
                os.fsync(stream.fileno())
            _replace(temporary_path, target)
        except AtomicWriteError:
            raise
        except OSError as error:
            raise _write_failed(target, error) from error
        _fsync_directory(target.parent)
    finally:
        if temporary_path.exists():
            temporary_path.unlink()


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as temporary:
        temporary.write_bytes(data)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_with(path: str | os.PathLike[str], writer: Callable[[Path], None]) -> None:
    """Call ``writer(temporary_path)`` and move the result onto ``path`` atomically."""
    with atomic_path(path) as temporary:
        writer(temporary)


def _fsync_directory(directory: Path) -> None:
    """Flush a directory entry so the rename survives a crash (best effort on platforms without it)."""
    try:
        descriptor = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)
