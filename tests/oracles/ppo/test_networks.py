"""Observation normalizer statistics and the actor-critic shapes."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from skyduel.oracles.ppo import ActorCritic, DeterministicActor, EmpiricalNormalizer


def test_normalizer_matches_batch_statistics_when_updated_in_chunks():
    rng = np.random.default_rng(0)
    data = rng.normal(loc=[1.0, -3.0, 10.0], scale=[0.1, 2.0, 5.0], size=(1000, 3))
    normalizer = EmpiricalNormalizer(3)
    for chunk in np.array_split(data, [1, 7, 300, 301, 640]):
        normalizer.update(torch.tensor(chunk, dtype=torch.float32))
    assert normalizer.count.item() == 1000
    np.testing.assert_allclose(normalizer.mean.numpy(), data.astype(np.float32).mean(axis=0), rtol=1e-5)
    np.testing.assert_allclose(normalizer.var.numpy(), data.astype(np.float32).var(axis=0), rtol=1e-4)
    x = torch.tensor(data[:5], dtype=torch.float32)
    expected = (data[:5] - data.mean(axis=0)) / (data.std(axis=0) + 1e-2)
    np.testing.assert_allclose(normalizer(x).numpy(), expected, rtol=1e-4, atol=1e-4)


def test_fresh_normalizer_is_identity_and_empty_update_is_ignored():
    normalizer = EmpiricalNormalizer(4)
    normalizer.update(torch.zeros(0, 4))
    x = torch.randn(3, 4)
    torch.testing.assert_close(normalizer(x), x / 1.01)
    assert normalizer.count.item() == 0


def test_actor_critic_shapes_and_state_independent_std():
    model = ActorCritic(24, 4, (32, 16), (8,), init_std=0.5)
    obs = torch.randn(7, 24)
    distribution = model.distribution(obs)
    assert distribution.mean.shape == (7, 4)
    torch.testing.assert_close(distribution.stddev, torch.full((7, 4), 0.5))
    assert model.value(obs).shape == (7,)
    linear_widths = [layer.out_features for layer in model.actor if isinstance(layer, torch.nn.Linear)]
    assert linear_widths == [32, 16, 4]
    assert any(isinstance(layer, torch.nn.ELU) for layer in model.critic)


def test_deterministic_actor_is_clamped_mean_with_normalizer():
    model = ActorCritic(24, 4, (32,), (32,))
    model.update_normalizer(torch.randn(100, 24) * 3 + 1)
    with torch.no_grad():
        model.actor[-1].bias.fill_(5.0)  # push the mean outside [-1, 1]
    actor = DeterministicActor(model)
    obs = torch.randn(9, 24)
    with torch.no_grad():
        torch.testing.assert_close(actor(obs), model.action_mean(obs).clamp(-1, 1))
    assert actor(obs).abs().max().item() == pytest.approx(1.0)
