"""Atomic progress tracking: the ordered list of completed steps of a run, in ``progress.json``.

A step is recorded only after everything it wrote is in place (each write atomic), so a run killed at any
moment restarts at the first unrecorded step; steps are idempotent, so one interrupted after its writes but
before its record simply finds its results and records itself.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from skyduel.errors import ConfigError
from skyduel.io import atomic_write_text

__all__ = ["Progress"]

_VERSION = 1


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
            try:
                data = json.loads(self.path.read_text(encoding="utf-8"))
            except json.JSONDecodeError as error:
                raise ConfigError(f"{self.path} is not valid JSON: {error}") from error
            if data.get("version") != _VERSION:
                raise ConfigError(f"{self.path}: unsupported progress version {data.get('version')!r}")
            self.completed = list(data.get("completed", []))
            self.times = dict(data.get("times", {}))
            self.wall_seconds = float(data.get("wall_seconds", 0.0))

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
