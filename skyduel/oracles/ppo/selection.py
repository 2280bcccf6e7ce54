"""Checkpoint selection by win rate: which of a best response's checkpoints is kept as the new member.

PPO maximizes the shaped return of the paper's rewards, but the empirical game scores members by their win
rate (capture or evader out of bounds for the pursuer; escape or pursuer out of bounds for the evader). The
two can disagree: a pursuer can learn gentler, more "rewarding" interceptions (the capture bonus decays
with the closing speed) that win fewer games. When ``PPOConfig.selection_points`` > 0 the oracle trains in
that many equal segments, scores the deterministic actor after each on the same games against the training
mixture (common random numbers; under each of ``selection_conditions``: the training conditions, and, if
listed, the paper's evaluation spawn with nominal dynamics, which is also the hardware trials' spawn, so
that a member is chosen that also wins from there) and keeps the checkpoint with the highest mean win rate,
as an approximate best response in the payoff of the empirical game (the meta-game of PSRO; Lanctot et
al. 2017, "A Unified Game-Theoretic Approach to Multiagent Reinforcement Learning").
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from skyduel.policy import Policy, Role

__all__ = ["Candidate", "mixture_win_rate"]


@dataclasses.dataclass
class Candidate:
    """One scored checkpoint: frames trained so far, its win rate and the agent state to restore."""

    frames: int
    win_rate: float
    state: dict[str, Any]
    iteration: int

    @classmethod
    def of(cls, agent: Any, frames: int, win_rate: float, iteration: int) -> Candidate:
        """Snapshot ``agent`` (a deep copy of its state dict)."""
        return cls(frames, win_rate, copy.deepcopy(agent.state_dict()), iteration)


def mixture_win_rate(policy: Policy, role: Role | str, opponents: Sequence[Policy],
                     probabilities: Sequence[float], games: int, seed: int, game_config: Any = None,
                     condition: str = "training") -> float:
    """Win rate of ``policy`` over the first episode of ``games`` games under ``condition`` against
    opponents drawn from the mixture (the same games for the same ``seed``)."""
    from skyduel.game import OpponentMixtureEnv, PursuitEvasionEnv
    from skyduel.game.outcome import wins

    role = Role(role)
    game = PursuitEvasionEnv(games, game_config, seed, condition=condition)
    env = OpponentMixtureEnv(game, role, list(opponents), list(probabilities), seed=seed)
    obs, _ = env.reset(seed=seed)
    outcome = np.zeros(games, dtype=np.int64)
    for _ in range(game.config.horizon_steps + 1):
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        ended = (np.asarray(terminated) | np.asarray(truncated)) & (outcome == 0)
        outcome[ended] = np.asarray(info["outcome"])[ended]
        if (outcome != 0).all():
            break
    env.close()
    return float(wins(outcome, role).mean())
