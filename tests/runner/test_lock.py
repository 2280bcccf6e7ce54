"""One writer per run directory: a second writer is refused with the holder named, a dead holder's lock is
taken over, and read-only verbs keep working while a run holds the lock (toy world)."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from skyduel.cli import main
from skyduel.distributed.sweep import load_sweep
from skyduel.distributed.sweep_runner import run_sweep
from skyduel.runner import resume_run, start_run
from skyduel.runner.lock import LOCK_NAME, STALE_SECONDS, RunLock, RunLockedError, read_lock
from tests.distributed.conftest import EXAMPLE_SWEEP
from tests.runner.conftest import build_toy_config

_HOLD = ("import sys; from skyduel.runner.lock import RunLock; "
         "lock = RunLock(sys.argv[1], 'skyduel run').acquire(); print('held', flush=True); sys.stdin.read(); "
         "lock.release()")


class _Holder:
    """Another process holding the lock of ``root`` until ``release`` (or ``kill``)."""

    def __init__(self, root) -> None:
        env = {**os.environ, "PYTHONPATH": os.getcwd()}
        self.process = subprocess.Popen([sys.executable, "-c", _HOLD, str(root)], stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, text=True, env=env)
        assert self.process.stdout.readline().strip() == "held"

    def release(self) -> None:
        self.process.stdin.close()
        assert self.process.wait(timeout=30) == 0

    def kill(self) -> None:
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(timeout=30)
        self.process.stdin.close()


@pytest.fixture
def finished_run(tmp_path):
    """A finished toy run without a report."""
    return start_run(build_toy_config(), tmp_path / "run", report=False).root


def test_second_writers_are_refused_with_the_holder_named(finished_run, tmp_path, capsys) -> None:
    (finished_run / "progress.json").write_text(
        json.dumps({**json.loads((finished_run / "progress.json").read_text()), "completed": []}))
    before = {path: path.read_bytes() for path in finished_run.rglob("*") if path.is_file()}
    holder = _Holder(finished_run)
    try:
        needle = f"PID {holder.process.pid} on host {socket.gethostname()!r}"
        assert main(["run", "--resume", str(finished_run), "--quiet"]) == 2
        assert needle in capsys.readouterr().err
        assert main(["report", str(finished_run)]) == 2
        assert needle in capsys.readouterr().err
        with pytest.raises(RunLockedError, match="is in use by PID"):
            resume_run(finished_run, report=False)
        # read-only verbs work meanwhile
        assert main(["compare", str(finished_run), "--out", str(tmp_path / "cmp"), "--episodes", "8",
                     "--quiet"]) == 0
        after = {path: path.read_bytes() for path in finished_run.rglob("*")
                 if path.is_file() and path.name != LOCK_NAME}
        assert after == before  # the refused writers changed nothing
    finally:
        holder.release()
    assert read_lock(finished_run) is None  # the holder removed its lock
    assert main(["run", "--resume", str(finished_run), "--quiet", "--no-report"]) == 0
    assert not (finished_run / LOCK_NAME).exists()


def test_a_sweep_point_in_use_is_refused_and_the_others_run(tmp_path) -> None:
    sweep = load_sweep(EXAMPLE_SWEEP, tmp_path)
    busy, free = sweep.points[0], sweep.points[1]
    holder = _Holder(busy.out)
    try:
        results = run_sweep(sweep, only=[busy.name, free.name], echo=lambda line: None)
    finally:
        holder.release()
    status = {result["name"]: result["status"] for result in results}
    assert status[free.name] == "finished"
    assert "RunLockedError" in status[busy.name] and f"PID {holder.process.pid}" in status[busy.name]
    assert not (busy.out / "config.toml").exists()  # nothing was written under the holder's lock


def test_a_killed_holders_lock_is_stale_and_taken_over(finished_run) -> None:
    holder = _Holder(finished_run)
    holder.kill()
    stale = read_lock(finished_run)
    assert stale is not None and stale.pid == holder.process.pid  # SIGKILL left the lock file behind
    lock = RunLock(finished_run, "test").acquire()
    try:
        assert lock.took_over == stale and read_lock(finished_run).token == lock.info.token
    finally:
        lock.release()
    assert read_lock(finished_run) is None


def _fake_lock(root, **fields) -> None:
    data = {"pid": os.getpid(), "host": socket.gethostname(), "verb": "skyduel run", "started": time.time(),
            "token": "x" * 32, "process_start": None, **fields}
    (root / LOCK_NAME).write_text(json.dumps(data))


def test_a_reused_pid_is_stale_but_a_live_holder_is_not(tmp_path) -> None:
    root = tmp_path / "run"
    root.mkdir()
    _fake_lock(root, process_start=-1.0)  # our PID, but a process that started at another time
    if not os.path.exists(f"/proc/{os.getpid()}/stat"):
        pytest.skip("process start times come from /proc (Linux)")
    with RunLock(root, "test") as lock:
        assert lock.took_over is not None
        with pytest.raises(RunLockedError, match=f"PID {os.getpid()}"):  # one writer, even in one process
            RunLock(root, "second").acquire()


def test_another_hosts_lock_is_stale_only_without_a_recent_heartbeat(tmp_path) -> None:
    root = tmp_path / "run"
    root.mkdir()
    _fake_lock(root, host="elsewhere", pid=1)
    with pytest.raises(RunLockedError, match="PID 1 on host 'elsewhere'"):
        RunLock(root, "test").acquire()
    old = time.time() - STALE_SECONDS - 60
    os.utime(root / LOCK_NAME, (old, old))
    with RunLock(root, "test") as lock:
        assert lock.took_over is not None and lock.took_over.host == "elsewhere"


def test_an_unreadable_lock_is_refused_with_the_file_named(tmp_path) -> None:
    root = tmp_path / "run"
    root.mkdir()
    (root / LOCK_NAME).write_bytes(b"\x00garbage")
    with pytest.raises(RunLockedError, match=f"{LOCK_NAME} exists but is not a readable lock"):
        RunLock(root, "test").acquire()
