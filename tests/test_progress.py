"""Progress output: whole lines with count, rate, ETA and postfix when not on a terminal."""

from __future__ import annotations

import io

from skyduel.progress import LineProgress, progress_bar, use_bars


def test_counter_prints_whole_lines_with_rate_and_eta() -> None:
    stream = io.StringIO()
    bar = LineProgress(total=4_000_000, unit="frame", unit_scale=True, desc="ppo pursuer", interval=0.0,
                       stream=stream)
    bar.update(1_000_000)
    bar.set_postfix({"fps": "8104", "win": "0.45"})
    bar.update(1_000_000)
    bar.close()
    bar.close()  # a second close prints nothing more
    lines = stream.getvalue().splitlines()
    assert len(lines) == 2 and "\r" not in stream.getvalue()
    assert lines[0].startswith("ppo pursuer: 1.00M/4.00M frame (25%)") and "ETA" in lines[0]
    assert "frame/s" in lines[1] and lines[1].endswith("fps=8104, win=0.45")


def test_iterable_prints_a_line_per_step_and_timed_counter_waits() -> None:
    stream = io.StringIO()
    assert list(LineProgress(range(3), desc="generations", unit="gen", stream=stream)) == [0, 1, 2]
    assert [line.split(",")[0] for line in stream.getvalue().splitlines()] == [
        "generations: 1/3 gen (33%)", "generations: 2/3 gen (67%)", "generations: 3/3 gen (100%)"]
    quiet = io.StringIO()
    bar = LineProgress(total=10, interval=3600.0, stream=quiet)
    for _ in range(10):
        bar.update(1)
    assert quiet.getvalue() == ""  # nothing before the interval...
    bar.close()
    assert quiet.getvalue().count("\n") == 1  # ...and one last line at the end


def test_choice_follows_the_stream_and_the_override(monkeypatch) -> None:
    monkeypatch.delenv("SKYDUEL_PROGRESS", raising=False)
    assert not use_bars(io.StringIO())
    monkeypatch.setenv("SKYDUEL_PROGRESS", "bar")
    assert use_bars(io.StringIO())
    monkeypatch.setenv("SKYDUEL_PROGRESS", "lines")
    assert isinstance(progress_bar(total=5, desc="x", disable=True), LineProgress)


def test_interval_comes_from_the_environment_and_is_at_most_a_minute(monkeypatch) -> None:
    from skyduel.progress import progress_interval

    monkeypatch.delenv("SKYDUEL_PROGRESS_SECONDS", raising=False)
    assert progress_interval() == 30.0
    monkeypatch.setenv("SKYDUEL_PROGRESS_SECONDS", "5")
    assert progress_interval() == 5.0
    monkeypatch.setenv("SKYDUEL_PROGRESS_SECONDS", "600")
    assert progress_interval() == 60.0  # a log hears from a running counter at least once a minute
    monkeypatch.setenv("SKYDUEL_PROGRESS_SECONDS", "soon")
    assert progress_interval() == 30.0


def test_a_line_is_one_write() -> None:
    """Each line and its newline go out in one write call, so threads printing whole lines never mix."""
    writes: list[str] = []

    class Stream(io.StringIO):
        def write(self, text: str) -> int:
            writes.append(text)
            return len(text)

    bar = LineProgress(total=10, interval=0.0, stream=Stream(), desc="x")
    bar.update(5)
    bar.update(5)
    bar.close()  # nothing new to print
    assert len(writes) == 2 and all(text.endswith("\n") and text.count("\n") == 1 for text in writes)
