"""The same engagement in the pure simulator: the reference a simulated hardware trial is checked against."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from skyduel.game import GameConfig, Outcome
from skyduel.policy import Policy

__all__ = ["simulate_engagement"]


def simulate_engagement(pursuer: Policy, evader: Policy, start_states: Mapping[str, Any], policy_seed: int,
                        game: GameConfig | None = None) -> tuple[Outcome, int]:
    """Play one evaluation game from ``start_states`` in ``PursuitEvasionEnv``; return (outcome, steps).

    Policies are reset exactly as ``TrialRunner`` resets them (one generator seeded with ``policy_seed``,
    pursuer first), so a stochastic path (a trajectory evader's curve) is the same in both.
    """
    from skyduel.game.env import PursuitEvasionEnv

    game = game or GameConfig()
    env = PursuitEvasionEnv(1, game, condition="evaluation")
    obs, _ = env.reset(options={"states": {role: start_states[role] for role in ("pursuer", "evader")}})
    rng = np.random.default_rng(policy_seed)
    pursuer.reset(None, rng)
    evader.reset(None, rng)
    for step in range(1, game.horizon_steps + 1):
        actions = {"pursuer": pursuer.act(obs["pursuer"]), "evader": evader.act(obs["evader"])}
        obs, _, _, _, info = env.step(actions)
        outcome = int(np.asarray(info["outcome"])[0])
        if outcome != int(Outcome.RUNNING):
            return Outcome(outcome), step
    raise RuntimeError("the game did not end within its horizon")  # pragma: no cover - env always ends
