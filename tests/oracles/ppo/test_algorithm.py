"""PPO maths: the KL rule, the exact Gaussian KL, the clipped surrogate and value losses, one update."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from skyduel.oracles.ppo import PPO, PPOConfig, RolloutStorage
from skyduel.oracles.ppo.algorithm import (
    adapt_learning_rate,
    clipped_surrogate_loss,
    gaussian_kl,
    value_loss,
)


def test_kl_rule_steps_and_clamps():
    assert adapt_learning_rate(1e-3, kl=0.05, desired_kl=0.016) == pytest.approx(1e-3 / 1.5)
    assert adapt_learning_rate(1e-3, kl=0.001, desired_kl=0.016) == pytest.approx(1.5e-3)
    assert adapt_learning_rate(1e-3, kl=0.016, desired_kl=0.016) == 1e-3  # inside the band
    assert adapt_learning_rate(1e-3, kl=0.0, desired_kl=0.016) == 1e-3  # zero KL leaves it (rsl_rl)
    assert adapt_learning_rate(1.2e-5, kl=1.0, desired_kl=0.016) == 1e-5
    assert adapt_learning_rate(8e-3, kl=1e-6, desired_kl=0.016) == 1e-2


def test_gaussian_kl_matches_torch():
    generator = torch.Generator().manual_seed(0)
    mean_old, mean_new = torch.randn(6, 4, generator=generator), torch.randn(6, 4, generator=generator)
    std_old = torch.rand(6, 4, generator=generator) + 0.2
    std_new = torch.rand(6, 4, generator=generator) + 0.2
    expected = torch.distributions.kl_divergence(torch.distributions.Normal(mean_old, std_old),
                                                 torch.distributions.Normal(mean_new, std_new)).sum(-1)
    torch.testing.assert_close(gaussian_kl(mean_old, std_old, mean_new, std_new), expected)
    assert gaussian_kl(mean_old, std_old, mean_old, std_old).abs().max() < 1e-6


@pytest.mark.parametrize(("ratio", "advantage", "expected"), [
    (1.5, 1.0, -1.2),   # positive advantage: gain capped at 1 + clip
    (0.5, 1.0, -0.5),   # positive advantage, ratio down: unclipped (pessimistic) term
    (1.5, -1.0, 1.5),   # negative advantage, ratio up: unclipped
    (0.5, -1.0, 0.8),   # negative advantage, ratio down: capped at 1 - clip
    (1.1, 2.0, -2.2),   # inside the clip range: plain ratio x advantage
])
def test_clipped_surrogate(ratio, advantage, expected):
    log_probs = torch.log(torch.tensor([ratio]))
    loss = clipped_surrogate_loss(log_probs, torch.zeros(1), torch.tensor([advantage]), clip=0.2)
    assert loss.item() == pytest.approx(expected, rel=1e-6)


def test_value_loss_clipping():
    returns = torch.tensor([1.0])
    # moved from 0 to 1: the clipped value stops at 0.2, the pessimistic max keeps (0.2 - 1)^2
    assert value_loss(torch.tensor([1.0]), torch.zeros(1), returns, clip=0.2).item() == pytest.approx(0.64)
    # moved away from the return: the unclipped error dominates
    assert value_loss(torch.tensor([-1.0]), torch.zeros(1), returns, clip=0.2).item() == pytest.approx(4.0)
    assert value_loss(torch.tensor([1.0]), torch.zeros(1), returns, clip=None).item() == pytest.approx(0.0)


def _filled_storage(agent: PPO, steps: int = 4, games: int = 16, seed: int = 0) -> RolloutStorage:
    generator = torch.Generator().manual_seed(seed)
    storage = RolloutStorage(steps, games, agent.model.obs_size, agent.model.action_size)
    for _ in range(steps):
        obs = torch.randn(games, agent.model.obs_size, generator=generator)
        step = agent.act(obs)
        storage.add(obs, step["actions"], step["log_probs"], step["values"], step["action_means"],
                    step["action_stds"], torch.randn(games, generator=generator),
                    torch.rand(games, generator=generator) < 0.1, torch.zeros(games, dtype=torch.bool),
                    torch.zeros(games))
    storage.compute_returns(torch.zeros(games), 0.99, 0.95)
    return storage


@pytest.mark.parametrize(("desired_kl", "factor"), [(10.0, 1.5), (1e-12, 1 / 1.5)])
def test_learning_rate_adapts_once_per_mini_batch(desired_kl, factor):
    config = PPOConfig(actor_hidden=(16,), critic_hidden=(16,), learning_rate=1e-4, desired_kl=desired_kl,
                       num_epochs=1, num_mini_batches=4, num_envs=16, rollout_steps=4)
    agent = PPO(24, 4, config, seed=1)
    stats = agent.update(_filled_storage(agent))
    # the first mini-batch sees the rollout policy itself (KL = 0, no change); each later one moves lr once
    assert agent.learning_rate == pytest.approx(1e-4 * factor ** 3)
    assert stats["policy/learning_rate"] == agent.learning_rate
    assert agent.optimizer.param_groups[0]["lr"] == agent.learning_rate


def test_update_changes_parameters_and_reports_finite_stats():
    config = PPOConfig(actor_hidden=(16,), critic_hidden=(16,), num_envs=16, rollout_steps=4,
                       num_mini_batches=2, num_epochs=2)
    agent = PPO(24, 4, config, seed=2)
    before = [parameter.detach().clone() for parameter in agent.model.parameters()]
    stats = agent.update(_filled_storage(agent))
    assert all(torch.isfinite(torch.tensor(value)) for value in stats.values())
    changed = [not torch.equal(old, new) for old, new in zip(before, agent.model.parameters(), strict=True)]
    assert all(changed)


def test_same_seed_same_agent_and_samples():
    config = dataclasses.replace(PPOConfig.cpu(), num_envs=8)
    first, second = PPO(24, 4, config, seed=5), PPO(24, 4, config, seed=5)
    other = PPO(24, 4, config, seed=6)
    obs = torch.ones(8, 24)
    torch.testing.assert_close(first.act(obs)["actions"], second.act(obs)["actions"], rtol=0, atol=0)
    assert not torch.equal(first.model.actor[0].weight, other.model.actor[0].weight)
