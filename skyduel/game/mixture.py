"""``OpponentMixtureEnv``: the single-agent vectorized view used to train one role against a frozen mixture.

Each game draws its opponent from ``probabilities`` at every reset (the first ``reset`` and every
autoreset), independently per game, from the wrapper's own generator. The opponent's identity is not in
the observation. Every step evaluates each opponent ONCE, batched over the games currently assigned to
it (``act(obs[rows], index=rows)``; an opponent with no games this step is not called), so the cost grows
with the number of opponents, never with the number of games. Opponents are told about new episodes in
their slots with ``reset(mask, rng)`` (mask (N,) over game slots), so stateful opponents work unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from skyduel.dynamics.backend import is_torch, to_numpy
from skyduel.game import _arrays
from skyduel.policy import Policy, Role, opposite

__all__ = ["OpponentMixtureEnv"]

_STREAM = 0x6D6978  # second word of the wrapper's seed, so that seed s does not replay the env's stream


class OpponentMixtureEnv:
    """Train ``role`` in ``env`` against opponents drawn per game from a fixed mixture."""

    def __init__(self, env: Any, role: Role | str, opponents: Sequence[Policy],
                 probabilities: Sequence[float], seed: int | None = None, blocks: int = 1) -> None:
        """Wrap ``env`` (a ``PursuitEvasionEnv``); ``probabilities[k]`` is the weight of ``opponents[k]``.

        With ``blocks`` > 1 each reset draws the opponents of every block of ``num_envs / blocks`` games
        (and their per-episode randomness) from a fresh generator of the reset's seed, as that many
        separate wrappers of one block each would (the checkpoint scoring's conditions in one env)."""
        self.env = env
        self.role = Role(role)
        self.opponent_role = opposite(self.role)
        self.opponents = list(opponents)
        self.probabilities = _check_probabilities(probabilities, len(self.opponents))
        for k, opponent in enumerate(self.opponents):
            for method in ("act", "reset"):
                if not callable(getattr(opponent, method, None)):
                    raise TypeError(f"opponents[{k}] ({type(opponent).__name__}) has no {method}() method")
            declared = getattr(opponent, "role", None)
            if declared is not None and Role(declared) is not self.opponent_role:
                raise ValueError(f"opponents[{k}] ({getattr(opponent, 'name', '?')}) plays {Role(declared)}, "
                                 f"but training {self.role} needs {self.opponent_role} opponents")
        self.num_envs = int(env.num_envs)
        if blocks < 1 or self.num_envs % blocks:
            raise ValueError(f"blocks: {blocks} does not divide the {self.num_envs} games into equal blocks")
        self.blocks = int(blocks)
        self._seed = seed
        self._rng = _mixture_rng(seed)
        self.assignment = np.zeros(self.num_envs, dtype=np.int64)
        """Index of the opponent each game plays in its current episode (numpy (N,))."""
        self._opponent_obs: Any = None

    @property
    def observation_dim(self) -> int:
        """Length of one observation (24)."""
        return int(self.env.observation_dim)

    @property
    def action_dim(self) -> int:
        """Length of one action (4)."""
        return int(self.env.action_dim)

    def reset(self, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset every game, draw every game's opponent; return ``(obs (N, 24), info)``."""
        if seed is not None:
            self._rng = _mixture_rng(seed)
            self._seed = seed
        obs, info = self.env.reset(seed=seed, options=options)
        self._opponent_obs = obs[str(self.opponent_role)]
        size = self.num_envs // self.blocks
        for start in range(0, self.num_envs, size):
            if self.blocks > 1:
                self._rng = _mixture_rng(self._seed)
            block = np.zeros(self.num_envs, dtype=bool)
            block[start:start + size] = True
            self._draw(block)
        return obs[str(self.role)], {**info, "opponent": self.assignment.copy()}

    def step(self, actions: Any) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Step with the learner's ``actions`` (N, 4); opponents act on their own observations."""
        if self._opponent_obs is None:
            raise RuntimeError("OpponentMixtureEnv.step called before reset()")
        opponent_actions = self._opponent_actions()
        obs, rewards, terminated, truncated, info = self.env.step(
            {str(self.role): actions, str(self.opponent_role): opponent_actions})
        played = self.assignment.copy()
        episode = dict(info["episode"])
        episode["opponent"] = played[to_numpy(episode["index"]).astype(np.int64)]
        done = to_numpy(info["outcome"]) != 0
        self._opponent_obs = obs[str(self.opponent_role)]
        if done.any():
            self._draw(done)
        mine = str(self.role)
        wrapped = {**info, "final_obs": info["final_obs"][mine], "episode": episode, "opponent": played,
                   "final_obs_opponent": info["final_obs"][str(self.opponent_role)]}
        return obs[mine], rewards[mine], terminated, truncated, wrapped

    def close(self) -> None:
        """Close the wrapped environment."""
        self.env.close()

    def _draw(self, mask: np.ndarray) -> None:
        """Draw new opponents for the games in ``mask`` (N,) and tell every opponent about its new slots."""
        count = int(mask.sum())
        self.assignment[mask] = self._rng.choice(len(self.opponents), size=count, p=self.probabilities)
        for k, opponent in enumerate(self.opponents):
            slots = mask & (self.assignment == k)
            if slots.any():
                opponent.reset(slots, self._rng)

    def _opponent_actions(self) -> Any:
        """Actions (N, 4) of the opponents, one batched call per opponent over its current games."""
        obs = self._opponent_obs
        actions = _arrays.empty(obs, (self.num_envs, self.action_dim))
        for k, opponent in enumerate(self.opponents):
            rows = np.flatnonzero(self.assignment == k)
            if rows.size == 0:
                continue
            index = _as_index(rows, obs)
            chosen = opponent.act(obs[index], index)
            shape = tuple(getattr(chosen, "shape", ()))
            if shape != (rows.size, self.action_dim):
                name = getattr(opponent, "name", "?")
                raise ValueError(f"opponents[{k}] ({name}) returned actions of shape {shape} for {rows.size} "
                                 f"games, expected ({rows.size}, {self.action_dim})")
            actions[index] = _like(chosen, obs)
        return actions


def _mixture_rng(seed: int | None) -> np.random.Generator:
    """The wrapper's generator: a stream distinct from the wrapped env's for the same ``seed``."""
    return np.random.default_rng(None if seed is None else [int(seed), _STREAM])


def _check_probabilities(probabilities: Sequence[float], count: int) -> np.ndarray:
    """Validate a mixture over ``count`` opponents; return it as float64."""
    if count == 0:
        raise ValueError("OpponentMixtureEnv needs at least one opponent")
    values = np.asarray(to_numpy(probabilities) if is_torch(probabilities) else probabilities,
                        dtype=np.float64)
    if values.shape != (count,):
        raise ValueError(f"probabilities must have one entry per opponent ({count}), got shape "
                         f"{values.shape}")
    if not np.isfinite(values).all() or (values < 0).any():
        raise ValueError(f"probabilities must be finite and >= 0, got {values.tolist()}")
    total = float(values.sum())
    if not math.isclose(total, 1.0, abs_tol=1e-6):
        raise ValueError(f"probabilities must sum to 1, got {values.tolist()} (sum {total:.9g})")
    return values / total


def _as_index(rows: np.ndarray, like: Any) -> Any:
    """Return numpy rows as an index of ``like``'s backend and device."""
    if is_torch(like):
        import torch

        return torch.as_tensor(rows, device=like.device)
    return rows


def _like(values: Any, like: Any) -> Any:
    """Convert ``values`` to ``like``'s backend, dtype and device."""
    if is_torch(like):
        import torch

        return torch.as_tensor(to_numpy(values) if not is_torch(values) else values, dtype=like.dtype,
                               device=like.device)
    return np.asarray(to_numpy(values), dtype=like.dtype)
