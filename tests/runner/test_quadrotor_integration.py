"""End to end on the real quadrotor game with tiny nets and budgets: train, SIGKILL mid-generation, resume.

The killed run is a ``skyduel run`` subprocess; it is killed from outside (SIGKILL) once generation 1 has
started, or by the runner's hook at a fixed point. The resumed run must hold every member (full agent,
ONNX export, training log), a complete empirical game and mixtures, and a report.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from skyduel.runner import (
    EvaluationConfig,
    PretrainConfig,
    RunConfig,
    RunDirectory,
    method_preset,
    resume_run,
)
from skyduel.runner.loop import KILL_ENV, GenerationLoop
from skyduel.runner.members import read_member


def _build_tiny_config(method: str) -> RunConfig:
    """Two generations of tiny PPO (16-unit nets, ~1k frames per oracle) and 8-episode evaluations."""
    return RunConfig(method=method_preset(method), generations=2, frames_per_oracle=1024, num_envs=64, seed=3,
                     pretrain=PretrainConfig(frames=1024),
                     evaluation=EvaluationConfig(training_episodes=8, final_episodes=8, num_envs=256,
                                                 trajectory_plots=1,
                                                 final_opponents=("hover", "circle", "apf")),
                     ppo_preset="cpu", ppo={"actor_hidden": [16], "critic_hidden": [16], "rollout_steps": 8,
                                            "num_mini_batches": 2})


def _start(config: RunConfig, out, kill_at: str | None = None) -> subprocess.Popen:
    """Start ``skyduel run`` for ``config`` in a subprocess."""
    path = out.parent / f"{out.name}.toml"
    path.write_text(config.to_toml())
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OMP_WAIT_POLICY": "PASSIVE"}
    if kill_at:
        env[KILL_ENV] = kill_at
    command = "import sys; from skyduel.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.Popen([sys.executable, "-c", command, "run", str(path), "--out", str(out), "--quiet"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _completed(out) -> list[str]:
    """Steps recorded in ``progress.json`` so far."""
    try:
        return json.loads((out / "progress.json").read_text())["completed"]
    except (FileNotFoundError, json.JSONDecodeError):
        return []


def _kill_when(process: subprocess.Popen, out, step: str, timeout: float = 150.0) -> None:
    """SIGKILL ``process`` as soon as ``step`` is recorded."""
    deadline = time.monotonic() + timeout
    while step not in _completed(out):
        assert process.poll() is None, process.stderr.read() if process.stderr else ""
        assert time.monotonic() < deadline, "the run did not reach the kill point"
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)


def _check_run(root, config: RunConfig) -> None:
    """Members, empirical game, mixtures and report are complete and consistent."""
    from skyduel.oracles.ppo import load_policy

    directory = RunDirectory.open(root)
    assert directory.progress.completed[-3:] == ["final/evaluate", "final/agents", "report"]
    for role, prefix in (("pursuer", "P"), ("evader", "E")):
        for generation in range(config.generations + 1):
            folder = root / "members" / role / f"{prefix}-gen{generation:02d}"
            member = read_member(folder)
            assert member is not None and member.generation == generation
            for name in ("policy.pt", "policy.onnx", "train_log.csv"):
                assert (folder / name).is_file(), folder / name
            assert load_policy(folder, role).role.value == role
    pairs = GenerationLoop(directory, None).final_pairs()  # type: ignore[arg-type]
    final = directory.outcomes.frame[directory.outcomes.frame["condition"] == "evaluation"]
    assert len(final) == len(pairs)
    assert (final[["capture", "escape", "pursuer_oob", "evader_oob"]].sum(axis=1) == final["episodes"]).all()
    for generation in range(1, config.generations + 1):
        for role in ("pursuer", "evader"):
            mixture = directory.mixtures.get(generation, role)
            assert mixture["probability"].sum() == pytest.approx(1.0)
            assert mixture["win_rate"].between(0.0, 1.0).all()
    assert (root / "report" / "report.html").is_file()
    assert (root / "report" / "figures" / "heatmap.png").is_file()


def test_amspbh_external_sigkill_in_generation_one_then_resume(tmp_path) -> None:
    config = _build_tiny_config("amspbh")
    out = tmp_path / "run"
    process = _start(config, out)
    _kill_when(process, out, "gen01/pursuer/mixture")
    assert process.returncode == -signal.SIGKILL
    assert "final/evaluate" not in _completed(out)
    resume_run(out)
    _check_run(out, config)


@pytest.mark.slow
@pytest.mark.parametrize(("method", "kill_at"), [("amspb", "gen01/evader/train:staged"),
                                                 ("amsdrl", "gen02/pursuer/train:written")])
def test_other_methods_killed_mid_generation_then_resumed(tmp_path, method: str, kill_at: str) -> None:
    config = _build_tiny_config(method)
    out = tmp_path / "run"
    process = _start(config, out, kill_at)
    process.wait(timeout=300)
    assert process.returncode == -signal.SIGKILL
    resume_run(out)
    _check_run(out, config)
