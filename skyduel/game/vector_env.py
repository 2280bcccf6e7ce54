"""``MixtureVectorEnv``: one role's training game against an opponent mixture as a Gymnasium vector env.

``OpponentMixtureEnv`` already is a batched single-agent environment; this class gives it the Gymnasium
``VectorEnv`` interface (``num_envs``, ``single_observation_space`` ``Box(-inf, inf, (24,))``,
``single_action_space`` ``Box(-1, 1, (4,))``, numpy arrays), so any Gymnasium-vector learner (CleanRL,
Stable-Baselines3-style code, your own) can train a best response, for example inside a user's oracle.
Games reset themselves in the step that ends them (``metadata["autoreset_mode"]`` is
``AutoresetMode.SAME_STEP``): the returned observation is the next episode's first one, and
``infos["final_obs"]`` holds the ended games' last observation. ``infos["outcome"]`` is the
``skyduel.game.Outcome`` code per game (0 while running).

``mixture_vector_env(role, opponents, mixture, num_envs, game, seed)`` builds one from the opponents an
oracle is handed (``StoredMember`` objects or policies).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from skyduel.dynamics.backend import to_numpy
from skyduel.game.env import ACTION_DIM
from skyduel.game.mixture import OpponentMixtureEnv
from skyduel.game.observation import OBS_DIM
from skyduel.policy import Role, as_policy

__all__ = ["MixtureVectorEnv", "mixture_vector_env"]



class MixtureVectorEnv(VectorEnv):
    """``OpponentMixtureEnv`` with the Gymnasium ``VectorEnv`` interface (numpy, same-step autoreset)."""

    metadata: ClassVar[dict[str, Any]] = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, env: OpponentMixtureEnv) -> None:
        """Wrap ``env`` (its game must run on numpy)."""
        self.env = env
        self.role = env.role
        self.num_envs = env.num_envs
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.num_envs, OBS_DIM), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (self.num_envs, ACTION_DIM), np.float32)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every game; return observations ``(num_envs, 24)`` and infos."""
        obs, info = self.env.reset(seed=seed, options=options)
        return np.asarray(to_numpy(obs), dtype=np.float32), info

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every game with ``actions`` ``(num_envs, 4)`` (clipped to [-1, 1] by the game)."""
        actions = np.asarray(actions, dtype=np.float32)
        if actions.shape != (self.num_envs, ACTION_DIM):
            raise ValueError(f"actions must have shape ({self.num_envs}, {ACTION_DIM}), got {actions.shape}")
        obs, rewards, terminated, truncated, info = self.env.step(actions)
        info = {**info, "final_obs": np.asarray(to_numpy(info["final_obs"]), dtype=np.float32),
                "outcome": np.asarray(to_numpy(info["outcome"]))}
        return (np.asarray(to_numpy(obs), dtype=np.float32), np.asarray(to_numpy(rewards), dtype=np.float32),
                np.asarray(to_numpy(terminated), dtype=bool), np.asarray(to_numpy(truncated), dtype=bool),
                info)

    def close(self, **kwargs: Any) -> None:
        """Close the wrapped game."""
        self.env.close()


def mixture_vector_env(role: Role | str, opponents: Sequence[Any], mixture: Sequence[float], num_envs: int,
                       game: Any | None = None, seed: int = 0,
                       condition: str = "training") -> MixtureVectorEnv:
    """``num_envs`` training games of ``role`` against ``opponents`` drawn per game from ``mixture``.

    ``opponents`` are ``StoredMember`` objects (each builds a fresh policy for the games) or policies;
    ``condition`` ``training`` randomizes spawns and dynamics (paper Table I), ``evaluation`` does not.
    """
    from skyduel.game.env import PursuitEvasionEnv

    policies = [as_policy(member, num_envs, seed + index) for index, member in enumerate(opponents)]
    env = PursuitEvasionEnv(num_envs, game, seed, condition=condition)
    mixture_env = OpponentMixtureEnv(env, Role(role), policies, [float(p) for p in mixture], seed=seed)
    return MixtureVectorEnv(mixture_env)
