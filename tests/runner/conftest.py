"""Shared fixtures of the runner tests: tiny toy-world configs."""

from __future__ import annotations

import pytest

from skyduel.runner import EvaluationConfig, PretrainConfig, RunConfig, method_preset


def build_toy_config(method: str = "amspbh", generations: int = 2, seed: int = 0) -> RunConfig:
    """A run config over the toy world that finishes in well under a second."""
    return RunConfig(method=method_preset(method), generations=generations, frames_per_oracle=200_000,
                     num_envs=8, seed=seed, world="toy", pretrain=PretrainConfig(frames=300_000),
                     evaluation=EvaluationConfig(training_episodes=64, final_episodes=128, num_envs=64,
                                                 trajectory_plots=1),
                     ppo_preset="cpu")


@pytest.fixture
def toy_config() -> RunConfig:
    """The default toy config (AMSPBH, two generations)."""
    return build_toy_config()
