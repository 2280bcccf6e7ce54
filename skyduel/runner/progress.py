"""Atomic progress tracking: the ordered list of completed steps of a run, in ``progress.json``.

A step is recorded only after everything it wrote is in place (each write atomic), so a run killed at any
moment restarts at the first unrecorded step; steps are idempotent, so one interrupted after its writes but
before its record simply finds its results and records itself.

A damaged ``progress.json`` (truncated, garbage, a foreign JSON document) raises ``DamagedFileError``:
deleting it is always safe, since the resume then checks every step again and reuses what is on disk.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from skyduel.io import DamagedFileError, atomic_write_text

__all__ = ["PROGRESS_FIX", "Progress"]

_VERSION = 1
PROGRESS_FIX = ("restore it from a copy, or delete it and resume: every step is then checked again, and "
                "the results already on disk (members, outcomes) are reused")


class Progress:
    """The completed steps of one run, persisted after every change."""

    def __init__(self, path: Path) -> None:
        """Load ``path`` if it exists, else start empty (nothing is written until ``complete``)."""
        self.path = Path(path)
        self.completed: list[str] = []
        self.times: dict[str, float] = {}
        self.wall_seconds = 0.0
        """Wall-clock time of the run so far, summed over its sessions (steps that ran in parallel count
        once, unlike the sum of ``times``)."""
        if self.path.is_file():
            self.completed, self.times, self.wall_seconds = _read(self.path)

    def done(self, step: str) -> bool:
        """True when ``step`` has completed."""
        return step in self.completed

    def complete(self, step: str, seconds: float | None = None, wall: float = 0.0) -> None:
        """Record ``step`` as completed (its own time ``seconds``; ``wall`` seconds of the run's clock
        passed since the previous record) and save atomically."""
        if step in self.completed:
            return
        self.completed.append(step)
        if seconds is not None:
            self.times[step] = round(float(seconds), 3)
        self.wall_seconds = round(self.wall_seconds + float(wall), 3)
        self.save()

    @property
    def last(self) -> str | None:
        """The last completed step, or None."""
        return self.completed[-1] if self.completed else None

    def save(self) -> None:
        """Write ``progress.json`` atomically."""
        updated = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        data: dict[str, Any] = {"version": _VERSION, "last_completed": self.last, "completed": self.completed,
                                "times": self.times, "wall_seconds": self.wall_seconds, "updated": updated}
        atomic_write_text(self.path, json.dumps(data, indent=2))


def _read(path: Path) -> tuple[list[str], dict[str, float], float]:
    """The completed steps, their times and the run's wall time in ``path`` (``DamagedFileError`` if it
    is no progress file)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise DamagedFileError(path, f"not valid JSON: {error}", PROGRESS_FIX) from error
    if not isinstance(data, dict):
        raise DamagedFileError(path, f"a JSON {type(data).__name__}, not a progress record", PROGRESS_FIX)
    if data.get("version") != _VERSION:
        raise DamagedFileError(path, f"unsupported progress version {data.get('version')!r}", PROGRESS_FIX)
    completed, times = data.get("completed", []), data.get("times", {})
    if not (isinstance(completed, list) and all(isinstance(step, str) for step in completed)):
        raise DamagedFileError(path, "'completed' is not a list of step names", PROGRESS_FIX)
    if not (isinstance(times, dict) and all(isinstance(value, int | float) for value in times.values())):
        raise DamagedFileError(path, "'times' is not a table of seconds", PROGRESS_FIX)
    wall = data.get("wall_seconds", 0.0)
    if isinstance(wall, bool) or not isinstance(wall, int | float):
        raise DamagedFileError(path, "'wall_seconds' is not a number of seconds", PROGRESS_FIX)
    return list(completed), {str(key): float(value) for key, value in times.items()}, float(wall)
