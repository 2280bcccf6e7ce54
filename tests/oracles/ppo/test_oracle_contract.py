"""``PPOOracle.best_response`` is the ``skyduel.egta.Oracle`` call: population members in (``StoredMember``
opponents, a member warm start), a policy named after its folder out, the learner's files in the folder."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from skyduel.egta.oracle import BestResponseRequest
from skyduel.errors import ConfigError
from skyduel.oracles.ppo import NeuralPolicy
from skyduel.oracles.stored import StoredMember
from skyduel.policy import Role
from tests.oracles.ppo.test_trainer import ToyOracle


def test_best_response_takes_a_request_of_members(toy_env_factory, tiny_config, tmp_path: Path) -> None:
    """The loop's request runs as is: budget in frames, the member folder, then a warm start from it."""
    config = dataclasses.replace(tiny_config, frames=tiny_config.frames_per_rollout * 2)
    oracle = ToyOracle(config, toy_env_factory)
    hover = StoredMember("hover", Role.EVADER, "handcrafted")
    first = BestResponseRequest("pursuer", (hover,), np.array([1.0]), config.frames_per_rollout, None, 0,
                                tmp_path / "P-gen00")
    policy = first.call(oracle)
    assert isinstance(policy, NeuralPolicy) and policy.name == "P-gen00"
    assert (tmp_path / "P-gen00" / "policy.pt").is_file()
    assert oracle.last_trainer.frames == config.frames_per_rollout
    previous = StoredMember("P-gen00", Role.PURSUER, "learned", tmp_path / "P-gen00")
    second = oracle.best_response("pursuer", [hover], np.array([1.0]), budget=config.frames_per_rollout,
                                  warm_start=previous, seed=1, folder=tmp_path / "P-gen01", generation=1)
    assert second.name == "P-gen01" and second.agent_state["frames"] == 2 * config.frames_per_rollout
    with pytest.raises(ConfigError, match="not a PPO member"):
        oracle.best_response("pursuer", [hover], np.array([1.0]), warm_start=hover)
