"""A PettingZoo ``ParallelEnv`` for ONE pursuit-evasion game (needs the ``pettingzoo`` extra).

Agents ``["pursuer", "evader"]``; observation spaces ``Box(-inf, inf, (24,), float32)`` (eq. (obs)), action
spaces ``Box(-1, 1, (4,), float32)``. Both agents leave together when the game ends: the last step returns
the final observations, and ``infos[agent]`` then holds ``"outcome"`` (an ``Outcome``) and ``"episode"``
(the statistics of ``PursuitEvasionEnv``, as Python scalars; a statistic that is undefined for this game,
such as ``capture_closing_speed`` without a capture, is ``None`` rather than NaN, so that two identically
seeded games compare equal as PettingZoo's ``parallel_seed_test`` requires). Call ``reset`` to play again.
``reset`` passes the ``"states"`` and ``"multipliers"`` options on and ignores other keys, as PettingZoo
expects.
This module imports pettingzoo and gymnasium; ``skyduel.game`` loads it only on first use.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from skyduel.game.config import GameConfig
from skyduel.game.env import ACTION_DIM, PursuitEvasionEnv
from skyduel.game.observation import OBS_DIM
from skyduel.game.outcome import Outcome
from skyduel.game.spawn import Condition

__all__ = ["PursuitEvasionParallelEnv"]


def _python_scalar(value: Any) -> Any:
    """The first element of a batched statistic as a Python scalar; NaN (undefined) becomes None."""
    scalar = np.asarray(value).reshape(-1)[0].item()
    if isinstance(scalar, float) and math.isnan(scalar):
        return None
    return scalar


class PursuitEvasionParallelEnv(ParallelEnv):
    """One 1v1 pursuit-evasion game behind the PettingZoo parallel API."""

    metadata: ClassVar[dict[str, Any]] = {"name": "skyduel_pursuit_evasion_v0", "render_modes": [],
                                          "is_parallelizable": True}

    def __init__(self, config: GameConfig | None = None, seed: int | None = None,
                 condition: Condition | str = "training", render_mode: str | None = None) -> None:
        """Build the game (numpy backend); ``render_mode`` must be None (no rendering)."""
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported (no rendering)")
        self.render_mode = render_mode
        self.game = PursuitEvasionEnv(1, config, seed, condition=condition)
        self.possible_agents = list(self.game.possible_agents)
        self.agents: list[str] = []
        # One space object per agent, returned every time (PettingZoo seeds and compares them by identity).
        self.observation_spaces = {agent: spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
                                   for agent in self.possible_agents}
        self.action_spaces = {agent: spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)
                              for agent in self.possible_agents}

    def observation_space(self, agent: str) -> spaces.Box:
        """The eq. (obs) observation space of ``agent``."""
        self._check_agent(agent)
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        """Normalized body rates and collective thrust in [-1, 1]^4."""
        self._check_agent(agent)
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Start a new game; returns per-agent observations (24,) and empty infos."""
        passed = {key: value for key, value in (options or {}).items() if key in ("states", "multipliers")}
        obs, _ = self.game.reset(seed=seed, options=passed)
        self.agents = list(self.possible_agents)
        return {agent: obs[agent][0].copy() for agent in self.agents}, {agent: {} for agent in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Advance the game one policy step with both agents' actions (4,)."""
        if not self.agents:
            raise RuntimeError("the game is over (or was never started): call reset() first")
        missing = [agent for agent in self.agents if agent not in actions]
        if missing:
            raise ValueError(f"step needs an action for every live agent; missing {missing}")
        batched = {agent: np.asarray(actions[agent], dtype=np.float32).reshape(1, -1)
                   for agent in self.agents}
        _, rewards, terminated, truncated, info = self.game.step(batched)
        outcome = Outcome(int(info["outcome"][0]))
        final = info["final_obs"]
        obs = {agent: final[agent][0].copy() for agent in self.agents}
        reward = {agent: float(rewards[agent][0]) for agent in self.agents}
        terminations = {agent: bool(terminated[0]) for agent in self.agents}
        truncations = {agent: bool(truncated[0]) for agent in self.agents}
        infos: dict[str, dict[str, Any]] = {agent: {} for agent in self.agents}
        if outcome is not Outcome.RUNNING:
            episode = {key: _python_scalar(value) for key, value in info["episode"].items()}
            infos = {agent: {"outcome": outcome, "episode": episode} for agent in self.agents}
            self.agents = []
        return obs, reward, terminations, truncations, infos

    def render(self) -> None:
        """No rendering."""

    def close(self) -> None:
        """Close the underlying game."""
        self.game.close()

    def _check_agent(self, agent: str) -> None:
        """Raise ``KeyError`` for an unknown agent name."""
        if agent not in self.possible_agents:
            raise KeyError(f"unknown agent {agent!r}; agents are {self.possible_agents}")
