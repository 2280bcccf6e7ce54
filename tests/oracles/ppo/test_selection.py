"""Checkpoint selection: the oracle scores each segment's actor on the same games and returns the best one."""

from __future__ import annotations

import dataclasses

import pytest

from skyduel.errors import ConfigError
from skyduel.oracles import make_policy
from skyduel.oracles.ppo import PPOConfig, PPOOracle
from skyduel.oracles.ppo.selection import mixture_win_rate


def _config(points: int) -> PPOConfig:
    """Tiny nets and rollouts, ``points`` scored checkpoints of 32 games."""
    return dataclasses.replace(PPOConfig.cpu(), actor_hidden=(16,), critic_hidden=(16,), num_envs=16,
                               rollout_steps=8, num_mini_batches=2, selection_points=points,
                               selection_games=32)


def test_the_kept_checkpoint_is_the_best_scored_one(tmp_path) -> None:
    """Three segments are scored; the returned policy re-scores to the best recorded win rate exactly."""
    oracle = PPOOracle(_config(3), progress=False, tensorboard=False)
    judges = [make_policy("hover", 32, None, 4), make_policy("circle", 32, None, 5)]
    opponents = [make_policy("hover", 16, None, 1), make_policy("circle", 16, None, 2)]
    policy = oracle.best_response("pursuer", opponents, [0.5, 0.5], frames=3 * 128, seed=2, log_dir=tmp_path,
                                  selection_opponents=judges)
    selection = policy.agent_state["metadata"]["selection"]
    rates = [candidate["win_rate"] for candidate in selection["candidates"]]
    assert [candidate["frames"] for candidate in selection["candidates"]] == [128, 256, 384]
    assert selection["win_rate"] == max(rates)
    assert selection["frames"] == selection["candidates"][rates.index(max(rates))]["frames"]
    again = mixture_win_rate(policy, "pursuer", judges, [0.5, 0.5], 32, seed=2)
    assert again == pytest.approx(selection["win_rate"])
    assert "selection/win_rate" in (tmp_path / "train_log.csv").read_text().splitlines()[0]


def test_without_selection_the_last_agent_is_kept() -> None:
    """selection_points = 0 (the paper): no selection record, every frame trained is counted."""
    oracle = PPOOracle(_config(0), progress=False, tensorboard=False)
    policy = oracle.best_response("pursuer", [make_policy("hover", 16, None, 1)], [1.0], frames=256, seed=0,
                                  selection_opponents=[make_policy("hover", 32, None, 3)])
    assert "selection" not in policy.agent_state["metadata"]
    assert policy.agent_state["frames"] == 256


def test_negative_selection_points_are_refused() -> None:
    """The error names the field."""
    with pytest.raises(ConfigError, match="selection_points"):
        dataclasses.replace(PPOConfig.cpu(), selection_points=-1)


def test_unknown_selection_conditions_are_refused() -> None:
    """Only the game's two conditions can score checkpoints; the error names the field."""
    with pytest.raises(ConfigError, match="selection_conditions"):
        dataclasses.replace(PPOConfig.cpu(), selection_conditions=("deployment",))
    with pytest.raises(ConfigError, match="selection_conditions"):
        dataclasses.replace(PPOConfig.cpu(), selection_conditions=())
