"""Shared fixtures: a tiny vectorized single-agent env with OpponentMixtureEnv's interface."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.oracles.ppo import PPOConfig


class ToyReachEnv:
    """A point that must reach the origin: velocity actions, capture = terminal, OOB / timeout = truncation.

    Observations (N, 24): position in columns 0-2, the rest zeros. Outcome codes follow the game contract
    (1 capture, 2 escape (timeout), 3 pursuer out of bounds). Games reset themselves; ``final_obs`` holds
    the pre-reset observation.
    """

    dt = 0.1
    speed = 1.0
    capture_radius = 0.2
    bound = 2.0

    def __init__(self, num_envs: int, seed: int = 0, horizon: int = 40) -> None:
        self.num_envs = num_envs
        self.horizon = horizon
        self.rng = np.random.default_rng(seed)
        self.position = np.zeros((num_envs, 3), dtype=np.float32)
        self.time = np.zeros(num_envs, dtype=np.int64)

    def _spawn(self, mask: np.ndarray) -> None:
        count = int(mask.sum())
        direction = self.rng.normal(size=(count, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        radius = self.rng.uniform(0.6, 1.4, size=(count, 1))
        self.position[mask] = (direction * radius).astype(np.float32)
        self.time[mask] = 0

    def _obs(self) -> np.ndarray:
        obs = np.zeros((self.num_envs, 24), dtype=np.float32)
        obs[:, :3] = self.position
        return obs

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self._spawn(np.ones(self.num_envs, dtype=bool))
        return self._obs(), {}

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        actions = np.clip(np.asarray(actions, dtype=np.float32), -1.0, 1.0)
        before = np.linalg.norm(self.position, axis=1)
        self.position = self.position + self.speed * self.dt * actions[:, :3]
        self.time += 1
        after = np.linalg.norm(self.position, axis=1)
        captured = after <= self.capture_radius
        out = np.abs(self.position).max(axis=1) > self.bound
        timeout = self.time >= self.horizon
        reward = (2.0 * (before - after) + 10.0 * captured - 10.0 * (out & ~captured)).astype(np.float32)
        terminated = captured
        truncated = ~captured & (out | timeout)
        outcome = np.where(captured, 1, np.where(out, 3, np.where(timeout, 2, 0)))
        final_obs = self._obs()
        done = terminated | truncated
        if done.any():
            self._spawn(done)
        return self._obs(), reward, terminated, truncated, {"final_obs": final_obs, "outcome": outcome}


@pytest.fixture
def toy_env_factory():
    """Return the ToyReachEnv class (call it with num_envs, seed)."""
    return ToyReachEnv


@pytest.fixture
def tiny_config() -> PPOConfig:
    """A small, fast PPO config for the toy env."""
    return PPOConfig(actor_hidden=(32, 32), critic_hidden=(32, 32), learning_rate=1e-3, num_envs=64,
                     rollout_steps=16, num_mini_batches=4, num_epochs=3, frames=64 * 16 * 40)
