"""Two worker processes give the same run as one: the two roles of a generation train in parallel and the
evaluation chunks run in the pool, yet outcomes, mixtures and member weights equal the serial run's
(tiny nets and budgets on the real quadrotor game, with the DAgger warm start in generation 0)."""

from __future__ import annotations

import json
import time

import pandas as pd
import pytest
import torch

from skyduel.distributed.executor_world import ExecutorWorld
from skyduel.egta.executor import ProcessExecutor
from skyduel.oracles.imitation_config import ImitationConfig
from skyduel.runner import EvaluationConfig, PretrainConfig, RunConfig, method_preset, start_run
from skyduel.runner.config import OracleConfig


def _tiny_config() -> RunConfig:
    """One generation after pretraining; the pursuer starts as a (very small) DAgger clone of FRPN."""
    imitation = ImitationConfig(num_envs=32, rounds=2, steps_per_round=40, epochs=1, value_tail=10)
    return RunConfig(method=method_preset("amspbh"), generations=1, frames_per_oracle=512, num_envs=32,
                     seed=5,
                     pretrain=PretrainConfig(pursuer_opponents=("trajectories", "apf"), frames=512),
                     oracles=OracleConfig(pursuer="imitation:frpn", imitation=imitation),
                     evaluation=EvaluationConfig(training_episodes=6, final_episodes=6, num_envs=64,
                                                 trajectory_plots=0, final_opponents=("hover", "frpn")),
                     ppo_preset="cpu", ppo={"actor_hidden": [16], "critic_hidden": [16], "rollout_steps": 8,
                                            "num_mini_batches": 2})


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    """The same config run serially in this process and with a pool of two worker processes."""
    config = _tiny_config()
    serial = start_run(config, tmp_path_factory.mktemp("serial") / "run", report=False)
    root = tmp_path_factory.mktemp("pool") / "run"
    with ProcessExecutor(max_workers=2) as pool:
        world = ExecutorWorld(config, root / "members", pool, chunk_size=2)
        start = time.perf_counter()
        parallel = start_run(config, root, world=world, report=False)
        parallel.elapsed = time.perf_counter() - start
    return serial, parallel


def test_outcomes_and_mixtures_equal_the_serial_run(runs: tuple) -> None:
    """Every outcome count of every condition, and every mixture, is the serial run's."""
    serial, parallel = runs
    key = ["condition", "pursuer", "evader"]
    left = serial.outcomes.frame.sort_values(key).reset_index(drop=True)
    right = parallel.outcomes.frame.sort_values(key).reset_index(drop=True)
    assert len(left) > 0
    pd.testing.assert_frame_equal(left, right)
    pd.testing.assert_frame_equal(pd.read_parquet(serial.root / "mixtures.parquet"),
                                  pd.read_parquet(parallel.root / "mixtures.parquet"))


def test_members_are_the_same_networks(runs: tuple) -> None:
    """Each learned member's weights are identical, and generation 0's pursuer records its oracle."""
    serial, parallel = runs
    for name in ("pursuer/P-gen00", "pursuer/P-gen01", "evader/E-gen00", "evader/E-gen01"):
        a = torch.load(serial.root / "members" / name / "policy.pt", weights_only=True)["agent"]["model"]
        b = torch.load(parallel.root / "members" / name / "policy.pt", weights_only=True)["agent"]["model"]
        assert a.keys() == b.keys()
        for tensor in a:
            torch.testing.assert_close(a[tensor], b[tensor], rtol=0, atol=0)
    member = json.loads((parallel.root / "members" / "pursuer" / "P-gen00" / "member.json").read_text())
    assert member["oracle"] == "imitation:frpn"
    assert (parallel.root / "members" / "pursuer" / "P-gen00" / "imitation_log.csv").is_file()


def test_wall_time_is_the_real_time(runs: tuple) -> None:
    """progress.json's wall time is the run's real duration (parallel steps count once), not more."""
    _, parallel = runs
    progress = json.loads((parallel.root / "progress.json").read_text())
    assert 0.5 * parallel.elapsed <= progress["wall_seconds"] <= parallel.elapsed


def test_a_train_step_time_includes_the_imitation_before_ppo(runs: tuple) -> None:
    """Generation 0's pursuer step counts its DAgger rounds and critic fit too, not only the PPO log."""
    for run in runs:
        folder = run.root / "members" / "pursuer" / "P-gen00"
        ppo = pd.read_csv(folder / "train_log.csv")["time/total_s"].iloc[-1]
        imitation = pd.read_csv(folder / "imitation_log.csv")["time/total_s"].iloc[-1]
        step = json.loads((run.root / "progress.json").read_text())["times"]["gen00/pursuer/train"]
        assert step >= ppo + imitation
