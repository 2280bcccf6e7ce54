"""GAE with capture (terminal, bootstrap 0) vs out-of-bounds/timeout (truncation, bootstrap V(o_{t+1}))."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from skyduel.oracles.ppo import RolloutStorage, compute_gae


def _column(values: list[float]) -> torch.Tensor:
    return torch.tensor(values, dtype=torch.float32).unsqueeze(1)


def _flags(values: list[int]) -> torch.Tensor:
    return torch.tensor(values, dtype=torch.bool).unsqueeze(1)


def _reference_gae(rewards, values, last, terminated, truncated, final, gamma, lam):
    """Scalar per-game loop written from the paper's definition, for comparison."""
    steps, games = rewards.shape
    advantages = np.zeros((steps, games))
    for game in range(games):
        running = 0.0
        for t in reversed(range(steps)):
            if terminated[t, game]:
                next_value, carry = 0.0, 0.0
            elif truncated[t, game]:
                next_value, carry = final[t, game], 0.0
            else:
                next_value = values[t + 1, game] if t + 1 < steps else last[game]
                carry = 1.0
            delta = rewards[t, game] + gamma * next_value - values[t, game]
            running = delta + gamma * lam * carry * running
            advantages[t, game] = running
    return advantages


def test_capture_is_terminal_and_bootstraps_zero():
    rewards, values = _column([1.0, 10.0, 0.5]), _column([0.5, 0.4, 0.3])
    final = _column([0.0, 99.0, 0.0])  # must be ignored: capture wins over any final value
    advantages, returns = compute_gae(rewards, values, torch.tensor([0.2]), _flags([0, 1, 0]),
                                      _flags([0, 1, 0]), final, gamma=0.9, lam=1.0)
    # step 1 ends the episode: return is the reward alone; step 0 continues into step 1
    assert returns[1, 0].item() == pytest.approx(10.0)
    assert returns[0, 0].item() == pytest.approx(1.0 + 0.9 * 10.0)
    # step 2 starts a new episode and bootstraps from the last value
    assert returns[2, 0].item() == pytest.approx(0.5 + 0.9 * 0.2)
    assert advantages[1, 0].item() == pytest.approx(10.0 - 0.4)


def test_truncation_bootstraps_with_final_observation_value():
    rewards, values = _column([1.0, 2.0, 0.5]), _column([0.5, 0.4, 0.3])
    final = _column([0.0, 3.0, 0.0])
    _, returns = compute_gae(rewards, values, torch.tensor([0.2]), _flags([0, 0, 0]), _flags([0, 1, 0]),
                             final, gamma=0.9, lam=1.0)
    assert returns[1, 0].item() == pytest.approx(2.0 + 0.9 * 3.0)  # V(o_{t+1}) of the pre-reset obs
    assert returns[0, 0].item() == pytest.approx(1.0 + 0.9 * (2.0 + 0.9 * 3.0))
    assert returns[2, 0].item() == pytest.approx(0.5 + 0.9 * 0.2)  # not V(o_t) of the reset game


def test_gae_lambda_mixes_td_errors():
    rewards, values = _column([1.0, 1.0]), _column([0.0, 0.5])
    gamma, lam = 0.5, 0.5
    advantages, _ = compute_gae(rewards, values, torch.tensor([2.0]), _flags([0, 0]), _flags([0, 0]),
                                _column([0.0, 0.0]), gamma, lam)
    delta1 = 1.0 + gamma * 2.0 - 0.5
    delta0 = 1.0 + gamma * 0.5 - 0.0
    assert advantages[1, 0].item() == pytest.approx(delta1)
    assert advantages[0, 0].item() == pytest.approx(delta0 + gamma * lam * delta1)


def test_vectorized_gae_matches_scalar_reference():
    rng = np.random.default_rng(3)
    steps, games = 12, 7
    rewards = rng.normal(size=(steps, games))
    values = rng.normal(size=(steps, games))
    final = rng.normal(size=(steps, games))
    last = rng.normal(size=games)
    terminated = rng.random((steps, games)) < 0.15
    truncated = rng.random((steps, games)) < 0.15
    expected = _reference_gae(rewards, values, last, terminated, truncated, final, 0.97, 0.9)

    def tensor(array):
        return torch.tensor(array, dtype=torch.float32)

    advantages, returns = compute_gae(tensor(rewards), tensor(values), tensor(last), torch.tensor(terminated),
                                      torch.tensor(truncated), tensor(final), 0.97, 0.9)
    np.testing.assert_allclose(advantages.numpy(), expected, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(returns.numpy(), expected + values, rtol=1e-5, atol=1e-5)


def test_storage_fills_and_flattens():
    storage = RolloutStorage(3, 2, obs_size=5, action_size=4)
    for t in range(3):
        storage.add(torch.full((2, 5), float(t)), torch.zeros(2, 4), torch.zeros(2), torch.zeros(2),
                    torch.zeros(2, 4), torch.ones(2, 4), torch.ones(2), torch.zeros(2, dtype=torch.bool),
                    torch.zeros(2, dtype=torch.bool), torch.zeros(2))
    assert storage.full
    with pytest.raises(RuntimeError, match="full"):
        storage.add(*([None] * 10))
    storage.compute_returns(torch.zeros(2), gamma=1.0, lam=1.0)
    flat = storage.flat()
    assert flat["obs"].shape == (6, 5)
    assert flat["obs"][:, 0].tolist() == [0, 0, 1, 1, 2, 2]
    assert flat["returns"].tolist() == [3, 3, 2, 2, 1, 1]
