"""Fault injection for tests and drills: a job function whose worker dies once, after doing the work."""

from __future__ import annotations

import dataclasses
import os
import signal
from collections.abc import Callable
from typing import Any

__all__ = ["KillOnFirstAttempt"]


@dataclasses.dataclass(frozen=True)
class KillOnFirstAttempt:
    """Wraps a job function: the first call (across all workers) runs the job, then SIGKILLs its own
    process before the result is returned; later calls just run it. ``marker`` is a path on a filesystem
    every worker sees; its creation decides which call is the first."""

    fn: Callable[[Any], Any]
    marker: str

    def __call__(self, job: Any) -> Any:
        """Run ``fn(job)``; on the first attempt die instead of returning."""
        result = self.fn(job)
        try:
            descriptor = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return result
        os.write(descriptor, str(os.getpid()).encode())
        os.close(descriptor)
        os.kill(os.getpid(), signal.SIGKILL)
        return result  # pragma: no cover - unreachable
