"""Kill a run (SIGKILL, in a subprocess) in the middle of a generation, resume it, check it is complete.

The run is killed by the runner's test hook at a chosen point (after a member was written but before it
was moved into place, or after a step's results were saved but before the step was recorded), so the test
is deterministic; the resumed run must equal an uninterrupted one exactly.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pandas as pd
import pytest

from skyduel.runner import RunDirectory, resume_run, start_run
from skyduel.runner.config import OpponentMode
from skyduel.runner.loop import KILL_ENV, GenerationLoop
from skyduel.runner.members import read_member
from tests.runner.conftest import build_toy_config


def _run_killed(config, out, kill_at: str, report: bool) -> subprocess.CompletedProcess:
    """Run ``skyduel run`` for ``config`` in a subprocess that SIGKILLs itself at ``kill_at``."""
    path = out.parent / f"{out.name}.toml"
    path.write_text(config.to_toml())
    env = {**os.environ, KILL_ENV: kill_at, "OMP_NUM_THREADS": "1", "OMP_WAIT_POLICY": "PASSIVE"}
    command = "import sys; from skyduel.cli import main; sys.exit(main(sys.argv[1:]))"
    flags = ["--quiet"] if report else ["--quiet", "--no-report"]
    return subprocess.run([sys.executable, "-c", command, "run", str(path), "--out", str(out), *flags],
                          env=env, capture_output=True, text=True, timeout=120)


def _check_complete(directory, config, report: bool) -> None:
    """Every step recorded, every member complete, the final evaluation full, no leftovers."""
    progress = json.loads((directory.root / "progress.json").read_text())
    if config.method.opponents is OpponentMode.LATEST_SEQUENTIAL:  # AMSDRL: the evader trains after
        order = [(role, step) for role in ("pursuer", "evader") for step in ("mixture", "train")]
    else:  # population methods: both mixtures, then both oracles (trained together)
        order = [(role, step) for step in ("mixture", "train") for role in ("pursuer", "evader")]
    steps = [f"gen{g:02d}/{role}/{step}" for g in range(config.generations + 1) for role, step in order]
    final = ["final/evaluate", "final/agents", *(["report"] if report else [])]
    assert progress["completed"] == [*steps, *final]
    for role, prefix in (("pursuer", "P"), ("evader", "E")):
        for generation in range(config.generations + 1):
            folder = directory.root / "members" / role / f"{prefix}-gen{generation:02d}"
            member = read_member(folder)
            assert member is not None and member.generation == generation
            assert (folder / "policy.json").is_file() and (folder / "train_log.csv").is_file()
    assert not (directory.root / "members" / ".staging").exists()
    pairs = GenerationLoop(directory, None).final_pairs()  # type: ignore[arg-type]
    assert directory.outcomes.missing([(p.name, e.name) for p, e in pairs], "evaluation") == []
    for generation in range(config.generations + 1):
        for role in ("pursuer", "evader"):
            assert directory.mixtures.get(generation, role)["probability"].sum() == pytest.approx(1.0)
    assert (directory.root / "report" / "report.html").is_file() == report


@pytest.mark.parametrize(("method", "kill_at", "report"), [
    ("amspbh", "gen01/evader/train:staged", True),
    ("amspb", "gen02/pursuer/mixture:written", False),
    ("amsdrl", "gen01/evader/train:written", False),
])
def test_sigkill_mid_generation_then_resume(tmp_path, method: str, kill_at: str, report: bool) -> None:
    config = build_toy_config(method, generations=2)
    out = tmp_path / "killed"
    result = _run_killed(config, out, kill_at, report)
    assert result.returncode == -signal.SIGKILL, result.stderr
    progress = json.loads((out / "progress.json").read_text())
    step = kill_at.split(":")[0]
    assert step not in progress["completed"]
    assert "gen00/evader/train" in progress["completed"]  # generation 0 survived the kill
    resumed = resume_run(out, report=report)
    _check_complete(resumed, config, report)
    clean = RunDirectory.open(start_run(config, tmp_path / "clean", report=False).root)  # as read from disk
    resumed = RunDirectory.open(resumed.root)
    key = ["pursuer", "evader", "condition"]
    killed_outcomes = resumed.outcomes.frame.sort_values(key).reset_index(drop=True)
    clean_outcomes = clean.outcomes.frame.sort_values(key).reset_index(drop=True)
    pd.testing.assert_frame_equal(killed_outcomes, clean_outcomes)
    pd.testing.assert_frame_equal(resumed.mixtures.frame, clean.mixtures.frame)


def test_resuming_a_finished_run_does_nothing(tmp_path, toy_config) -> None:
    directory = start_run(toy_config, tmp_path / "run", report=False)
    before = (directory.root / "progress.json").read_text()
    resume_run(directory.root, report=False)
    assert (directory.root / "progress.json").read_text() == before
