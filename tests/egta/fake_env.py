"""A tiny vectorized two-player game with the ``PursuitEvasionEnv`` reset/step shape, for engine tests.

Each game has a spawn value ``u`` in [0, 1) and lasts ``1 + floor(4 u)`` steps; the pursuer wins when the
mean of ``a_p[0] - a_e[0]`` plus ``u - 0.5`` is positive; ``u < 0.05`` / ``u > 0.95`` are out-of-bounds
endings. Games restart themselves from the env's own generator when they end.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


class FakeDuelEnv:
    """N parallel fake duels."""

    def __init__(self, num_envs: int, seed: int = 0) -> None:
        self.num_envs = num_envs
        self._rng = np.random.default_rng(seed)
        self.u = np.zeros(num_envs)
        self.t = np.zeros(num_envs, dtype=np.int64)
        self.score = np.zeros(num_envs)

    def _obs(self) -> dict[str, np.ndarray]:
        obs = np.zeros((self.num_envs, 24), dtype=np.float32)
        obs[:, 0] = self.u
        obs[:, 1] = self.t
        return {"pursuer": obs, "evader": obs.copy()}

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        if options is not None:
            self.u = np.asarray(options["states"]["u"], dtype=np.float64).copy()
        else:
            self.u = self._rng.uniform(size=self.num_envs)
        self.t[:] = 0
        self.score[:] = 0.0
        return self._obs(), {}

    def step(self, actions: dict[str, np.ndarray]):
        self.t += 1
        self.score += actions["pursuer"][:, 0] - actions["evader"][:, 0]
        length = 1 + np.floor(4 * self.u).astype(np.int64)
        done = self.t >= length
        pursuer_wins = self.score / self.t + (self.u - 0.5) > 0
        outcome = np.where(self.u < 0.05, 3, np.where(self.u > 0.95, 4, np.where(pursuer_wins, 1, 2)))
        outcome = np.where(done, outcome, 0)
        games = np.flatnonzero(done)
        episode = {"index": games, "outcome": outcome[games], "length": self.t[games].astype(np.float64),
                   "capture_closing_speed": np.where(outcome[games] == 1, 1.5, np.nan)}
        final = self._obs()
        if games.size:
            self.u[games] = self._rng.uniform(size=games.size)
            self.t[games] = 0
            self.score[games] = 0.0
        rewards = {"pursuer": np.zeros(self.num_envs), "evader": np.zeros(self.num_envs)}
        info = {"outcome": outcome, "final_obs": final, "episode": episode}
        return self._obs(), rewards, outcome == 1, done & (outcome != 1), info


def fake_initial_conditions(blocks: Sequence[tuple[int, np.random.Generator]]) -> dict[str, Any]:
    """Draw each block's spawn values from its own generator."""
    return {"states": {"u": np.concatenate([rng.uniform(size=count) for count, rng in blocks])}}


class FakePolicy:
    """Constant 'strength' plus a per-episode offset drawn in ``reset`` (a stateful policy per slot)."""

    def __init__(self, name: str, role: str, strength: float) -> None:
        self.name = name
        self.role = role
        self.strength = strength
        self.offset = np.zeros(0)
        self.calls = 0
        self.rows_seen = 0

    def reset(self, mask: np.ndarray | None = None, rng: np.random.Generator | None = None) -> None:
        if mask is None:
            self.offset = np.zeros(0)
            return
        if self.offset.shape[0] != mask.shape[0]:
            self.offset = np.zeros(mask.shape[0])
        rng = rng if rng is not None else np.random.default_rng()
        self.offset[mask] = rng.uniform(-0.2, 0.2, size=int(mask.sum()))

    def act(self, obs: np.ndarray, index: np.ndarray | None = None) -> np.ndarray:
        assert index is not None and index.shape[0] == obs.shape[0]
        self.calls += 1
        self.rows_seen += obs.shape[0]
        actions = np.zeros((obs.shape[0], 4), dtype=np.float32)
        actions[:, 0] = self.strength + self.offset[index]
        return actions


def fake_env_factory(num_envs: int) -> FakeDuelEnv:
    """Picklable factory of fake environments."""
    return FakeDuelEnv(num_envs, seed=123)
