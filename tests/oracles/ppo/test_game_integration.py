"""The PPO oracle on the real game: numpy and torch game backends, outcome codes, CUDA when present."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from skyduel import game
from skyduel.oracles import make_policy
from skyduel.oracles.ppo import NeuralPolicy, PPOConfig, PPOOracle
from skyduel.policy import Role


def _tiny(device: str = "cpu") -> PPOConfig:
    return PPOConfig(actor_hidden=(16,), critic_hidden=(16,), num_envs=8, rollout_steps=8, num_mini_batches=2,
                     num_epochs=1, frames=64, device=device)


@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_best_response_runs_on_both_game_backends(backend):
    config = _tiny()

    def factory(num_envs: int, seed: int):
        return game.PursuitEvasionEnv(num_envs, None, seed, backend=backend, device="cpu")

    oracle = PPOOracle(config, env_factory=factory, progress=False, tensorboard=False)
    evader = make_policy("hover", config.num_envs, None, 0)
    policy = oracle.best_response(Role.PURSUER, [evader], [1.0], seed=0)
    assert isinstance(policy, NeuralPolicy)
    assert oracle.last_trainer.frames == 64
    assert np.isfinite(oracle.last_trainer.storage.returns.numpy()).all()


@pytest.mark.cuda
@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")
def test_best_response_on_cuda_with_torch_game():
    config = dataclasses.replace(_tiny("cuda"), num_envs=64, frames=64 * 8)
    oracle = PPOOracle(config, progress=False, tensorboard=False)
    policy = oracle.best_response(Role.EVADER, [make_policy("frpn", 64, None, 0)], [1.0], seed=0)
    assert policy.device.type == "cuda"
    actions = policy.act(torch.zeros(4, 24, device="cuda"))
    assert actions.device.type == "cuda"
