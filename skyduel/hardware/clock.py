"""Clocks for the trial runner: wall-clock time on hardware, a simulated clock in tests.

The runner never busy-spins: it asks the clock to ``sleep_until`` the next tick. ``SimulatedClock`` jumps
straight there and first calls every registered ``advance`` hook (simulated drones, simulated motion
capture) so that simulated trials run as fast as the CPU allows and are deterministic.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol, runtime_checkable

__all__ = ["Clock", "RealClock", "SimulatedClock"]


@runtime_checkable
class Clock(Protocol):
    """A monotonic time source in seconds that can sleep until a deadline."""

    def now(self) -> float:
        """Return the current time [s]."""
        ...

    def sleep_until(self, deadline: float) -> None:
        """Block (without spinning) until ``now() >= deadline``."""
        ...


class RealClock:
    """Wall-clock time from ``time.monotonic``; ``sleep_until`` uses ``time.sleep``."""

    def now(self) -> float:
        """Return monotonic wall-clock seconds."""
        return time.monotonic()

    def sleep_until(self, deadline: float) -> None:
        """Sleep until ``deadline`` (returns at once if it has passed)."""
        remaining = deadline - time.monotonic()
        if remaining > 0:
            time.sleep(remaining)


class SimulatedClock:
    """A clock that jumps forward; hooks registered with ``on_advance`` simulate what happens meanwhile."""

    def __init__(self, start: float = 0.0) -> None:
        """Start the clock at ``start`` seconds."""
        self._now = float(start)
        self._hooks: list[Callable[[float], None]] = []

    def now(self) -> float:
        """Return the simulated time [s]."""
        return self._now

    def on_advance(self, hook: Callable[[float], None]) -> None:
        """Call ``hook(new_time)`` every time the clock moves forward (in registration order)."""
        self._hooks.append(hook)

    def sleep_until(self, deadline: float) -> None:
        """Advance to ``deadline`` and run the hooks; a deadline in the past does nothing."""
        if deadline <= self._now:
            return
        self._now = float(deadline)
        for hook in self._hooks:
            hook(self._now)

    def sleep(self, seconds: float) -> None:
        """Advance by ``seconds``."""
        self.sleep_until(self._now + seconds)
