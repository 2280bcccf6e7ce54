"""What ``skyduel run ... > log 2>&1`` shows: whole progress lines from the workers' training (two worker
processes, or in process), no carriage returns, and a closing summary that names each opponent once."""

from __future__ import annotations

import os
import queue
import re
import subprocess
import sys
from pathlib import Path

import pytest

from skyduel.progress import ProgressPrinter
from tests.runner.conftest import build_toy_config

REPOSITORY = Path(__file__).resolve().parents[2]
# ``[worker 1] E-gen01 toy evader: 80.00k/200.00k frame (40%), 3.1M frame/s, elapsed 0s, ETA 0s, win=0.70``
PROGRESS_LINE = re.compile(r"^(\[worker (?P<worker>\d)\] )?(?P<member>[PE]-gen\d\d) toy "
                           r"(?P<role>pursuer|evader): "
                           r"[\d.]+[kMG]?/[\d.]+[kMG]? frame \(\d+%\), [\d.]+[kMG]? frame/s, elapsed \w+"
                           r"(, ETA \w+)?, win=[01]\.\d\d$")


def _run_toy(tmp_path: Path, workers: int) -> tuple[str, str]:
    """Run the toy world's CLI with stdout and stderr to files; return both texts."""
    config = tmp_path / "toy.toml"
    config.write_text(build_toy_config(generations=1).to_toml())
    environment = {**os.environ, "PYTHONPATH": str(REPOSITORY), "SKYDUEL_PROGRESS_SECONDS": "0",
                   "SKYDUEL_PROGRESS": "lines", "OMP_NUM_THREADS": "1"}
    out, err = tmp_path / "stdout.log", tmp_path / "stderr.log"
    with out.open("wb") as stdout, err.open("wb") as stderr:
        subprocess.run([sys.executable, "-m", "skyduel.cli", "run", str(config), "--out",
                        str(tmp_path / "run"), "--no-report", "--workers", str(workers)], check=True,
                       stdout=stdout, stderr=stderr, env=environment, timeout=300, cwd=tmp_path)
    return out.read_text(), err.read_bytes().decode()


@pytest.fixture(scope="module")
def pool_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, str]:
    """A one-generation toy run with two worker processes."""
    return _run_toy(tmp_path_factory.mktemp("pool"), workers=2)


def _progress_lines(stderr: str) -> list[re.Match[str]]:
    """The training progress lines of a run's stderr (each must be whole)."""
    lines = [line for line in stderr.split("\n") if " toy " in line]
    matches = [PROGRESS_LINE.match(line) for line in lines]
    assert all(matches), [line for line, match in zip(lines, matches, strict=True) if match is None]
    return matches  # type: ignore[return-value]


def test_workers_progress_reaches_the_log_as_whole_lines(pool_run: tuple[str, str]) -> None:
    """Every training step of both roles (generations 0 and 1) reports through the parent: with an interval
    of 0 s one line per toy training step (5 per member), each whole, none with a carriage return."""
    _, stderr = pool_run
    assert "\r" not in stderr
    matches = _progress_lines(stderr)
    members = {match["member"] for match in matches}
    assert members == {"P-gen00", "E-gen00", "P-gen01", "E-gen01"}
    assert all(match["worker"] in ("0", "1") for match in matches)  # from the pool, printed by the parent
    for member in members:
        assert sum(match["member"] == member for match in matches) == 5
    assert {match["role"] for match in matches if match["member"].startswith("P")} == {"pursuer"}


def test_in_process_run_prints_the_same_lines(tmp_path: Path) -> None:
    """With one worker the run trains in process and prints the same lines itself (no worker prefix)."""
    _, stderr = _run_toy(tmp_path, workers=1)
    assert "\r" not in stderr
    matches = _progress_lines(stderr)
    assert {match["member"] for match in matches} == {"P-gen00", "E-gen00", "P-gen01", "E-gen01"}
    assert all(match["worker"] is None for match in matches)


def test_summary_names_each_opponent_once(pool_run: tuple[str, str]) -> None:
    """The closing summary pools the trajectory evaders into one row instead of listing "trajectories"
    beside the pooled row that includes it."""
    stdout, _ = pool_run
    rows = [line.split(" win rate ")[0].split(" vs ", 1) for line in stdout.splitlines()
            if " win rate " in line]
    keys = [(role.strip(), opponent.strip()) for role, opponent in rows]
    assert len(keys) == len(set(keys)) and keys
    opponents = [opponent for _, opponent in keys]
    assert "trajectories" not in opponents and "traj." not in opponents
    assert any(opponent.startswith("trajectory evaders (") for opponent in opponents)


def test_printer_writes_whole_lines_and_repeats_a_quiet_worker() -> None:
    """Records from two workers become whole prefixed lines; an open bar that went quiet is printed again
    (marked busy) once its interval has passed, a closed one is not."""
    records: queue.Queue = queue.Queue()
    stream = _Lines()
    printer = ProgressPrinter(records, bars=False, stream=stream, interval=3600.0)
    printer.close()  # its thread ends; the test calls what the thread would

    def record(worker: int, n: float, closed: bool = False) -> dict:
        return {"worker": worker, "bar": f"b{worker}", "desc": f"P-gen0{worker} ppo pursuer", "n": n,
                "total": 100.0, "unit": "frame", "unit_scale": True, "elapsed": 10.0, "closed": closed,
                "postfix": {"win": "0.50"}, "new": True}

    printer.show(record(0, 40.0))
    printer.show(record(1, 20.0))
    printer.show({**record(1, 20.0, closed=True), "new": False})  # ends worker 1's bar, prints nothing
    assert stream.lines == ["[worker 0] P-gen00 ppo pursuer: 40/100 frame (40%), 4 frame/s, elapsed 10s, "
                            "ETA 15s, win=0.50",
                            "[worker 1] P-gen01 ppo pursuer: 20/100 frame (20%), 2 frame/s, elapsed 10s, "
                            "ETA 40s, win=0.50"]
    received, printed = printer._open[0][1:]
    printer._open[0] = (printer._open[0][0], received - 7200.0, printed - 7200.0)  # two hours later
    printer._repeat_quiet()
    assert len(stream.lines) == 3 and stream.lines[-1].startswith("[worker 0] P-gen00 ppo pursuer: 40/100")
    assert stream.lines[-1].endswith("(busy)") and "elapsed 2h00m" in stream.lines[-1]


def test_printer_draws_one_bar_per_worker_on_a_terminal() -> None:
    """With bars, each worker's records move its own tqdm bar (position: worker + 1, under the run's bar);
    a new bar of the same worker replaces its finished one; a closed record closes it."""
    import io

    printer = ProgressPrinter(queue.Queue(), bars=True, stream=io.StringIO())
    printer.close()

    def record(worker: int, bar: str, n: float, closed: bool = False) -> dict:
        return {"worker": worker, "bar": bar, "desc": "P-gen01 ppo pursuer", "n": n, "total": 100.0,
                "unit": "frame", "unit_scale": True, "elapsed": 1.0, "closed": closed, "postfix": {}}

    printer.show(record(0, "a", 10.0))
    printer.show(record(1, "b", 20.0))
    # tqdm keeps a fixed position negated
    assert {worker: abs(bar.pos) for worker, (_, bar) in printer._bars.items()} == {0: 1, 1: 2}
    assert printer._bars[1][1].n == 20.0
    printer.show(record(1, "c", 5.0))  # worker 1's next job
    assert printer._bars[1][0] == "c" and printer._bars[1][1].n == 5.0
    printer.show(record(0, "a", 100.0, closed=True))
    assert set(printer._bars) == {1}
    printer._bars[1][1].close()


class _Lines:
    """A stream that keeps what was written, checking that every write is whole lines."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def write(self, text: str) -> int:
        assert text.endswith("\n") and text.count("\n") == 1 and "\r" not in text
        self.lines.append(text[:-1])
        return len(text)

    def flush(self) -> None:
        pass
