"""One writer per run directory: a lock file ``<run>/.lock`` naming the holder (PID, host, verb).

Every verb that writes a run directory (``skyduel run``, ``run --resume``, ``report``, a sweep point) holds
the lock for as long as it writes; verbs that only read (``compare``, ``sweep --list``, ``evaluate`` of a
member's checkpoint) never take it and keep working while a run is in progress.

The lock file is created complete in one step (written to a temporary file, then hard-linked to
``.lock``, which fails if a lock exists), so there is never a half-written lock. A second writer is
refused with a ``RunLockedError`` that names the holder. A lock whose holder is gone is *stale* and is
taken over: on the same host, when no process has the recorded PID (or the PID now belongs to a process
that started after the lock was taken); from another host, when its heartbeat (the holder touches the
file every ``HEARTBEAT_SECONDS``) is older than ``STALE_SECONDS``, since another host's PIDs cannot be
checked. Release removes the file only if it still holds this lock's token.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import socket
import threading
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from skyduel.errors import SkyduelError

__all__ = ["HEARTBEAT_SECONDS", "LOCK_NAME", "STALE_SECONDS", "LockInfo", "RunLock", "RunLockedError",
           "read_lock", "run_lock"]

LOCK_NAME = ".lock"
HEARTBEAT_SECONDS = 30.0
"""How often the holder refreshes the lock file's modification time."""
STALE_SECONDS = 300.0
"""A lock from another host whose heartbeat is older than this is stale (its holder is presumed dead)."""


class RunLockedError(SkyduelError, RuntimeError):
    """Another process is writing this run directory."""


@dataclasses.dataclass(frozen=True)
class LockInfo:
    """Who holds a run directory's lock."""

    pid: int
    host: str
    verb: str
    started: float  # time.time() when the lock was taken
    token: str
    process_start: float | None = None  # the holder's start time (Linux), to tell a reused PID apart

    def describe(self) -> str:
        """``PID 123 on host "box" (skyduel run, since 2026-01-01 10:00:00 UTC)``."""
        since = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(self.started))
        return f"PID {self.pid} on host {self.host!r} ({self.verb}, since {since})"


def _process_start(pid: int) -> float | None:
    """Start time of process ``pid`` in clock ticks since boot (Linux ``/proc``), or None if unknown."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return float(fields[19])  # field 22 of proc(5): starttime; the split drops pid and comm
    except (OSError, IndexError, ValueError):
        return None


def _alive(pid: int) -> bool:
    """True when a process with ``pid`` exists on this host."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    except OSError:
        return False
    return True


def read_lock(root: str | Path) -> LockInfo | None:
    """The holder recorded in ``root/.lock``, or None when the run directory is not locked.

    Raises ``RunLockedError`` when the lock file exists but cannot be read as a lock.
    """
    path = Path(root) / LOCK_NAME
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return LockInfo(pid=int(data["pid"]), host=str(data["host"]), verb=str(data["verb"]),
                        started=float(data["started"]), token=str(data["token"]),
                        process_start=None if data.get("process_start") is None
                        else float(data["process_start"]))
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise RunLockedError(f"{path} exists but is not a readable lock ({error}); if no skyduel process "
                             f"is writing {Path(root)}, delete {path} and retry") from error


def _is_stale(info: LockInfo, path: Path, host: str) -> bool:
    """True when the holder of ``info`` is gone (see the module docstring)."""
    if info.host == host:
        if not _alive(info.pid):
            return True
        now_start = _process_start(info.pid)
        return info.process_start is not None and now_start is not None and now_start != info.process_start
    try:
        age = time.time() - path.stat().st_mtime
    except FileNotFoundError:
        return True
    return age > STALE_SECONDS


class RunLock:
    """The write lock of one run directory; use ``run_lock(root, verb)`` as a context manager."""

    def __init__(self, root: str | Path, verb: str) -> None:
        """Prepare (not take) the lock of ``root`` for ``verb`` (a label shown to refused writers)."""
        self.root = Path(root)
        self.path = self.root / LOCK_NAME
        self.verb = verb
        self.info: LockInfo | None = None
        self.took_over: LockInfo | None = None  # the stale lock this one replaced, if any
        self._stop = threading.Event()
        self._heartbeat: threading.Thread | None = None

    def acquire(self) -> RunLock:
        """Take the lock, taking over a stale one; raise ``RunLockedError`` naming a live holder."""
        host = socket.gethostname()
        info = LockInfo(pid=os.getpid(), host=host, verb=self.verb, started=time.time(),
                        token=uuid.uuid4().hex, process_start=_process_start(os.getpid()))
        for _ in range(3):  # a stale lock is moved aside once; a racing writer may win in between
            if self._create(info):
                self.info = info
                self._start_heartbeat()
                return self
            holder = read_lock(self.root)
            if holder is None:  # released between our attempt and the read
                continue
            if not _is_stale(holder, self.path, host):
                raise RunLockedError(
                    f"{self.root} is in use by {holder.describe()}; wait for it to finish (read-only "
                    f"commands such as `skyduel compare` work meanwhile). If that process is gone, delete "
                    f"{self.path}")
            self._remove_if(holder.token)
            self.took_over = holder
        raise RunLockedError(f"could not take the lock {self.path}: other writers keep taking it")

    def _create(self, info: LockInfo) -> bool:
        """Create the lock file complete and atomically; False when one exists."""
        self.root.mkdir(parents=True, exist_ok=True)
        temporary = self.root / f".lock.{info.token}.tmp"
        temporary.write_text(json.dumps(dataclasses.asdict(info)), encoding="utf-8")
        try:
            os.link(temporary, self.path)
            return True
        except FileExistsError:
            return False
        finally:
            temporary.unlink(missing_ok=True)

    def _remove_if(self, token: str) -> None:
        """Remove the lock file if it still holds ``token`` (not a newer writer's lock)."""
        aside = self.root / f".lock.{uuid.uuid4().hex}.stale"
        try:
            os.replace(self.path, aside)
        except FileNotFoundError:
            return
        try:
            data = json.loads(aside.read_text(encoding="utf-8"))
            ours = data.get("token") == token
        except (OSError, ValueError):
            ours = False
        if ours:
            aside.unlink(missing_ok=True)
            return
        with contextlib.suppress(FileExistsError):  # someone replaced it meanwhile: put theirs back
            os.link(aside, self.path)
        aside.unlink(missing_ok=True)

    def _start_heartbeat(self) -> None:
        """Touch the lock file every ``HEARTBEAT_SECONDS`` so other hosts see the holder is alive."""
        def beat() -> None:
            while not self._stop.wait(HEARTBEAT_SECONDS):
                with contextlib.suppress(OSError):
                    os.utime(self.path)

        self._heartbeat = threading.Thread(target=beat, name=f"skyduel-lock-{self.root.name}", daemon=True)
        self._heartbeat.start()

    def release(self) -> None:
        """Give the lock back (a no-op if it is not held)."""
        if self.info is None:
            return
        self._stop.set()
        if self._heartbeat is not None:
            self._heartbeat.join(timeout=1.0)
        self._remove_if(self.info.token)
        self.info = None

    def __enter__(self) -> RunLock:
        """Acquire on entering a ``with`` block."""
        return self.acquire()

    def __exit__(self, *exc: Any) -> None:
        """Release on leaving it, whatever happened."""
        self.release()


@contextlib.contextmanager
def run_lock(root: str | Path, verb: str) -> Iterator[RunLock]:
    """Hold the write lock of run directory ``root`` for ``verb`` inside the ``with`` block."""
    lock = RunLock(root, verb).acquire()
    try:
        yield lock
    finally:
        lock.release()
