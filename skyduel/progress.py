"""Progress output that suits where it goes: tqdm bars on a terminal, plain lines in a log file.

``progress_bar`` takes tqdm's arguments. When stderr is a terminal it returns a ``tqdm`` bar; otherwise
(``skyduel run ... > log 2>&1``, a CI job, a batch system) a ``LineProgress`` that prints one complete line
per step of an iterable, or for a counter (``update(n)``, such as PPO frames) at most one line every
``SKYDUEL_PROGRESS_SECONDS`` seconds (default 30), plus a last line at the end:

    ppo pursuer: 1.23M/3.00M frame (41%), 8.10k frame/s, elapsed 2m32s, ETA 3m38s, fps=8104, win=0.45

``SKYDUEL_PROGRESS=bar`` or ``=lines`` overrides the choice; ``SKYDUEL_PROGRESS_SECONDS`` above 60 counts
as 60, so a log hears from a running counter at least once a minute.

Worker processes (``skyduel run --workers 2``) do not print: ``install_relay`` (called by the process
pool's worker initializer) makes ``progress_bar`` return a ``RelayProgress`` that sends records over a
multiprocessing queue, and the parent's ``ProgressPrinter`` (one thread of the pool's owner) prints them: in
a log one whole line per worker at least every interval, prefixed ``[worker K]`` and the step's label (such
as ``P-gen01``), written with one ``write`` call so lines of two workers never mix; on a terminal one tqdm
bar per worker (``position`` K + 1, under the run's own bar). The parent is the only writer, which is why
this is a queue and not workers writing to an inherited file descriptor: it also works where workers have
no shared stderr, and the parent can repeat a quiet worker's line (a checkpoint's scoring sends no frames).
"""

from __future__ import annotations

import contextlib
import os
import queue
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any, TextIO

__all__ = ["LineProgress", "ProgressPrinter", "RelayProgress", "format_progress", "install_relay",
           "progress_bar", "progress_interval", "progress_label", "relay_installed", "use_bars"]

_DEFAULT_SECONDS = 30.0
_MAX_SECONDS = 60.0
_BAR_SECONDS = 0.5  # how often a worker's bar sends its count when the parent draws bars
_relay: tuple[Callable[[dict[str, Any]], None], int] | None = None  # (send, worker index) in a worker
_label = ""  # the step a worker trains (``P-gen01``), prefixed to its bars' descriptions


def progress_interval() -> float:
    """Seconds between two lines of a counter: ``SKYDUEL_PROGRESS_SECONDS`` (default 30) within [0, 60]."""
    try:
        seconds = float(os.environ.get("SKYDUEL_PROGRESS_SECONDS", _DEFAULT_SECONDS))
    except ValueError:
        seconds = _DEFAULT_SECONDS
    return min(max(seconds, 0.0), _MAX_SECONDS) if seconds == seconds else _DEFAULT_SECONDS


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


def format_progress(desc: str, n: float, total: float | None, unit: str, unit_scale: bool, elapsed: float,
                    postfix: dict[str, Any]) -> str:
    """One progress line: count (of total, percent), rate, elapsed, ETA and the postfix values."""
    rate = n / elapsed if elapsed > 0 else 0.0
    parts = [f"{desc}: {_scaled(n, unit_scale)}"]
    if total:
        parts[0] += f"/{_scaled(total, unit_scale)} {unit} ({n / total:.0%})"
    else:
        parts[0] += f" {unit}"
    parts.append(f"{_scaled(rate, unit_scale) if unit_scale else f'{rate:.2f}'} {unit}/s")
    parts.append(f"elapsed {_duration(elapsed)}")
    if total and rate > 0 and n < total:
        parts.append(f"ETA {_duration((total - n) / rate)}")
    parts += [f"{key}={value}" for key, value in postfix.items()]
    return ", ".join(parts)


def _write_line(line: str, stream: TextIO | None) -> None:
    """Write ``line`` and its newline in one call (threads writing whole lines never mix them)."""
    stream = stream if stream is not None else sys.stderr
    stream.write(line + "\n")
    stream.flush()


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
            interval = 0.0 if iterable is not None else progress_interval()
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
        return format_progress(self.desc, self.n, self.total, self.unit, self.unit_scale,
                               time.monotonic() - self.start, self.postfix)

    def _emit(self) -> None:
        """Print the line (once per count)."""
        if self.disable or self.n == self._printed_at:
            return
        _write_line(self.line(), self.stream)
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
    """A ``tqdm`` bar on a terminal, a ``LineProgress`` elsewhere, a ``RelayProgress`` in a relaying worker;
    takes tqdm's arguments."""
    if _label and desc:
        desc = f"{_label} {desc}"
    if _relay is not None:
        kwargs.pop("interval", None)
        return RelayProgress(iterable, desc=desc, total=total, **kwargs)
    if use_bars():
        from tqdm.auto import tqdm

        kwargs.pop("interval", None)
        return tqdm(iterable, desc=desc, total=total, **kwargs)
    return LineProgress(iterable, desc=desc, total=total, **kwargs)


# ----- workers' progress, printed by the parent ---------------------------------------------------------


def install_relay(send: Callable[[dict[str, Any]], None], worker: int) -> None:
    """Make this process a relaying worker: its bars send records through ``send`` (a queue's ``put``)."""
    global _relay
    _relay = (send, int(worker))


def relay_installed() -> bool:
    """True in a worker whose progress goes to the parent (``install_relay``)."""
    return _relay is not None


@contextlib.contextmanager
def progress_label(label: str) -> Iterator[None]:
    """Prefix ``label`` (the step, e.g. ``P-gen01``) to the descriptions of the bars opened inside."""
    global _label
    previous, _label = _label, str(label)
    try:
        yield
    finally:
        _label = previous


class RelayProgress(LineProgress):
    """tqdm's counter API in a worker: sends ``{worker, desc, n, total, ...}`` records to the parent at most
    every interval (``SKYDUEL_PROGRESS_SECONDS``; half a second when the parent draws bars) and at close."""

    def __init__(self, iterable: Iterable[Any] | None = None, desc: str | None = None,
                 total: float | None = None, **kwargs: Any) -> None:
        """As ``LineProgress``; what would be printed is sent through the installed relay instead."""
        interval = _BAR_SECONDS if use_bars() else progress_interval()
        super().__init__(iterable, desc=desc, total=total, interval=interval, **kwargs)
        self.bar_id = f"{os.getpid()}-{id(self)}-{time.monotonic_ns()}"

    def record(self) -> dict[str, Any]:
        """The state the parent prints."""
        worker = _relay[1] if _relay is not None else 0
        return {"worker": worker, "bar": self.bar_id, "desc": self.desc, "n": float(self.n),
                "total": self.total, "unit": self.unit, "unit_scale": self.unit_scale,
                "elapsed": time.monotonic() - self.start, "closed": self._closed,
                "postfix": {key: str(value) for key, value in self.postfix.items()}}

    def _emit(self) -> None:
        """Send the record (once per count, and once at close)."""
        if self.disable or _relay is None or (self.n == self._printed_at and not self._closed):
            return
        _relay[0]({**self.record(), "new": self.n != self._printed_at})
        self._printed_at = self.n
        self._last_line = time.monotonic()


class ProgressPrinter:
    """The parent's side of the relay: prints the records that workers put on ``records`` from a thread.

    In a log (``bars`` False) each record becomes one whole line ``[worker K] <line>``, and a worker whose
    bar is open but silent (scoring checkpoints between two training segments) gets its last line again,
    with the time since, once per interval; on a terminal each worker has a tqdm bar at ``position`` K + 1.
    """

    def __init__(self, records: Any, bars: bool | None = None, stream: TextIO | None = None,
                 interval: float | None = None) -> None:
        """Start the printing thread over ``records`` (a queue; ``None`` on it ends the thread)."""
        self.records = records
        self.bars = use_bars(stream) if bars is None else bars
        self.stream = stream
        self.interval = progress_interval() if interval is None else interval
        self._open: dict[int, tuple[dict[str, Any], float, float]] = {}  # worker: record, received, printed
        self._bars: dict[int, tuple[str, Any]] = {}
        self._thread = threading.Thread(target=self._run, name="skyduel-progress", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        """Print records until ``None`` arrives."""
        while True:
            try:
                record = self.records.get(timeout=min(max(self.interval, 0.05), 1.0))
            except queue.Empty:
                record = {}
            except (EOFError, OSError):  # the queue was closed under us
                break
            if record is None:
                break
            if record:
                self.show(record)
            if not self.bars:
                self._repeat_quiet()
        for _, bar in self._bars.values():
            bar.close()

    def show(self, record: dict[str, Any]) -> None:
        """Print one record: a line in a log, a bar update on a terminal."""
        worker = int(record["worker"])
        if self.bars:
            self._draw(worker, record)
            return
        now = time.monotonic()
        if record.get("new", True):  # a close without a new count only ends the bar
            _write_line(f"[worker {worker}] {self._line(record, 0.0)}", self.stream)
        if record.get("closed"):
            self._open.pop(worker, None)
        else:
            self._open[worker] = (record, now, now)

    @staticmethod
    def _line(record: dict[str, Any], later: float) -> str:
        """The record's line, ``later`` seconds after it was sent."""
        return format_progress(record["desc"], record["n"], record["total"], record["unit"],
                               record["unit_scale"], record["elapsed"] + later, record["postfix"])

    def _repeat_quiet(self) -> None:
        """Print again the last line of each open bar that has been silent for an interval."""
        now = time.monotonic()
        for worker, (record, received, printed) in list(self._open.items()):
            if now - printed >= max(self.interval, 1.0):
                _write_line(f"[worker {worker}] {self._line(record, now - received)} (busy)", self.stream)
                self._open[worker] = (record, received, now)

    def _draw(self, worker: int, record: dict[str, Any]) -> None:
        """Move worker ``worker``'s tqdm bar to the record (a new bar for a new one)."""
        from tqdm.auto import tqdm

        current = self._bars.get(worker)
        if current is None or current[0] != record["bar"]:
            if current is not None:
                current[1].close()
            bar = tqdm(total=record["total"], desc=f"[worker {worker}] {record['desc']}", unit=record["unit"],
                       unit_scale=record["unit_scale"], position=worker + 1, leave=False, file=self.stream)
            current = self._bars[worker] = (record["bar"], bar)
        bar = current[1]
        bar.update(record["n"] - bar.n)
        bar.set_postfix(record["postfix"], refresh=False)
        if record.get("closed"):
            bar.close()
            del self._bars[worker]

    def close(self) -> None:
        """Print what is left on the queue and stop the thread."""
        with contextlib.suppress(ValueError, OSError):
            self.records.put(None)
        self._thread.join(timeout=10.0)
