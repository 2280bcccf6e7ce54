"""Progress output that suits where it goes: tqdm bars on a terminal, plain lines in a log file.

``progress_bar`` takes tqdm's arguments. When stderr is a terminal it returns a ``tqdm`` bar; otherwise
(``skyduel run ... > log 2>&1``, a CI job, a batch system) a ``LineProgress`` that prints one complete line
per step of an iterable, or for a counter (``update(n)``, such as PPO frames) at most one line every
``SKYDUEL_PROGRESS_SECONDS`` seconds (default 30), plus a last line at the end:

    ppo pursuer: 1.23M/3.00M frame (41%), 8.10k frame/s, elapsed 2m32s, ETA 3m38s, fps=8104, win=0.45

``SKYDUEL_PROGRESS=bar`` or ``=lines`` overrides the choice.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterable, Iterator
from typing import Any, TextIO

__all__ = ["LineProgress", "progress_bar", "use_bars"]

_DEFAULT_SECONDS = 30.0


def use_bars(stream: TextIO | None = None) -> bool:
    """True when progress should be a live bar: ``SKYDUEL_PROGRESS``, else whether ``stream`` is a tty."""
    choice = os.environ.get("SKYDUEL_PROGRESS", "").strip().lower()
    if choice in ("bar", "bars", "tqdm"):
        return True
    if choice in ("line", "lines", "log"):
        return False
    stream = stream if stream is not None else sys.stderr
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # a closed or replaced stream
        return False


def _scaled(value: float, scale: bool) -> str:
    """``1234567`` -> ``1.23M`` (when ``scale``), else an integer with thousands separators."""
    if not scale:
        return f"{value:,.0f}"
    for factor, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(value) >= factor:
            return f"{value / factor:.2f}{suffix}"
    return f"{value:.0f}"


def _duration(seconds: float) -> str:
    """``152.3`` -> ``2m32s``."""
    seconds = round(seconds)
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}h{minutes:02d}m" if hours else f"{minutes}m{secs:02d}s" if minutes else f"{secs}s"


class LineProgress:
    """tqdm's ``update`` / ``set_postfix`` / ``close`` / iteration, printed as whole lines."""

    def __init__(self, iterable: Iterable[Any] | None = None, desc: str | None = None,
                 total: float | None = None, unit: str = "it", unit_scale: bool = False,
                 disable: bool = False, interval: float | None = None, stream: TextIO | None = None,
                 **_: Any) -> None:
        """Count towards ``total`` (or ``len(iterable)``); a line per step of an iterable, else timed."""
        self.iterable = iterable
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)  # type: ignore[arg-type]
        self.desc, self.total, self.unit, self.unit_scale = desc or "progress", total, unit, unit_scale
        self.disable = disable
        if interval is None:
            interval = 0.0 if iterable is not None else float(
                os.environ.get("SKYDUEL_PROGRESS_SECONDS", _DEFAULT_SECONDS))
        self.interval = interval
        self.stream = stream
        self.n = 0.0
        self.postfix: dict[str, Any] = {}
        self.start = time.monotonic()
        self._last_line = self.start
        self._printed_at = -1.0
        self._closed = False

    def line(self) -> str:
        """The current progress as one line."""
        elapsed = time.monotonic() - self.start
        rate = self.n / elapsed if elapsed > 0 else 0.0
        count = _scaled(self.n, self.unit_scale)
        parts = [f"{self.desc}: {count}"]
        if self.total:
            parts[0] += f"/{_scaled(self.total, self.unit_scale)} {self.unit} ({self.n / self.total:.0%})"
        else:
            parts[0] += f" {self.unit}"
        parts.append(f"{_scaled(rate, self.unit_scale) if self.unit_scale else f'{rate:.2f}'} {self.unit}/s")
        parts.append(f"elapsed {_duration(elapsed)}")
        if self.total and rate > 0 and self.n < self.total:
            parts.append(f"ETA {_duration((self.total - self.n) / rate)}")
        parts += [f"{key}={value}" for key, value in self.postfix.items()]
        return ", ".join(parts)

    def _emit(self) -> None:
        """Print the line (once per count)."""
        if self.disable or self.n == self._printed_at:
            return
        print(self.line(), file=self.stream if self.stream is not None else sys.stderr, flush=True)
        self._printed_at = self.n
        self._last_line = time.monotonic()

    def update(self, n: float = 1) -> None:
        """Advance by ``n``; print a line when ``interval`` seconds have passed since the last."""
        self.n += n
        if time.monotonic() - self._last_line >= self.interval:
            self._emit()

    def set_postfix(self, ordered_dict: dict[str, Any] | None = None, refresh: bool = True,
                    **kwargs: Any) -> None:
        """Values shown at the end of the line (tqdm's signature)."""
        self.postfix = {**(ordered_dict or {}), **kwargs}

    def set_description(self, desc: str | None = None, refresh: bool = True) -> None:
        """Change the label."""
        self.desc = desc or self.desc

    def close(self) -> None:
        """Print the last line (if anything changed since the previous one)."""
        if not self._closed:
            self._closed = True
            self._emit()

    def __iter__(self) -> Iterator[Any]:
        """Iterate the wrapped iterable, one step per item."""
        if self.iterable is None:
            raise TypeError("LineProgress without an iterable cannot be iterated")
        try:
            for item in self.iterable:
                yield item
                self.update(1)
        finally:
            self.close()

    def __enter__(self) -> LineProgress:
        """Context manager, as tqdm."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close on exit."""
        self.close()


def progress_bar(iterable: Iterable[Any] | None = None, desc: str | None = None, total: float | None = None,
                 **kwargs: Any) -> Any:
    """A ``tqdm`` bar on a terminal, a ``LineProgress`` elsewhere; takes tqdm's arguments."""
    if use_bars():
        from tqdm.auto import tqdm

        kwargs.pop("interval", None)
        return tqdm(iterable, desc=desc, total=total, **kwargs)
    return LineProgress(iterable, desc=desc, total=total, **kwargs)
