"""Quick head-to-head evaluation used by the learning test, the benchmark and the CLI summary.

Plays ``num_games`` games of two fixed policies on ``PursuitEvasionEnv`` and records each game's first
outcome (the full evaluation engine with per-matchup statistics lives in ``skyduel.egta``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.policy import Policy

__all__ = ["outcome_rates", "play_games"]


def _numpy(array: Any) -> np.ndarray:
    """A numpy copy of a numpy array or torch tensor."""
    if hasattr(array, "detach"):
        return array.detach().cpu().numpy()
    return np.asarray(array)


def play_games(pursuer: Policy, evader: Policy, num_games: int, game_config: Any = None, seed: int = 0,
               condition: str = "evaluation") -> np.ndarray:
    """Return the outcome codes (num_games,) of the first episode of each of ``num_games`` parallel games."""
    from skyduel.game import GameConfig, PursuitEvasionEnv

    game_config = game_config or GameConfig()
    env = PursuitEvasionEnv(num_games, game_config, seed, condition=condition)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    pursuer.reset(None, rng)
    evader.reset(None, rng)
    outcome = np.zeros(num_games, dtype=np.int64)
    finished = np.zeros(num_games, dtype=bool)
    for _ in range(game_config.horizon_steps + 1):
        actions = {"pursuer": pursuer.act(obs["pursuer"]), "evader": evader.act(obs["evader"])}
        obs, _, terminated, truncated, info = env.step(actions)
        done = _numpy(terminated) | _numpy(truncated)
        first = done & ~finished
        outcome[first] = _numpy(info["outcome"])[first]
        finished |= done
        if finished.all():
            break
        if done.any():
            pursuer.reset(done, rng)
            evader.reset(done, rng)
    return outcome


def outcome_rates(outcome: np.ndarray) -> dict[str, float]:
    """Fractions of capture / escape / pursuer_oob / evader_oob and both sides' win rates."""
    from skyduel.game import Outcome

    total = max(len(outcome), 1)
    rates = {member.name.lower(): float(np.mean(outcome == int(member))) for member in Outcome
             if member is not Outcome.RUNNING}
    rates["pursuer_win"] = rates["capture"] + rates["evader_oob"]
    rates["evader_win"] = rates["escape"] + rates["pursuer_oob"]
    rates["unfinished"] = float(np.sum(outcome == 0)) / total
    return rates
