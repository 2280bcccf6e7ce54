"""The reference a simulated hardware trial is checked against: the same engagement in the pure simulator.

``simulate_engagement`` plays the trial's start states through the matchup engine
(``skyduel.game.play_first_episodes``) under the evaluation condition, with the trial's own policy
generator in place of the engine's per-matchup one.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from skyduel.game import (
    GameConfig,
    Matchup,
    Outcome,
    given_states,
    play_first_episodes,
    pursuit_evasion_setup,
)
from skyduel.policy import Policy

__all__ = ["simulate_engagement"]


def simulate_engagement(pursuer: Policy, evader: Policy, start_states: Mapping[str, Any], policy_seed: int,
                        game: GameConfig | None = None) -> tuple[Outcome, int]:
    """Play one evaluation game from ``start_states`` in ``PursuitEvasionEnv``; return (outcome, steps).

    Policies are reset as ``TrialRunner`` resets them (one generator seeded with ``policy_seed``, pursuer
    first), so a stochastic path (a trajectory evader's curve) is the same in both.
    """
    game = game or GameConfig()
    factory, _ = pursuit_evasion_setup(game, "evaluation")
    names = ("pursuer", "evader")  # slot names: only the trial's own generator seeds this game
    played = play_first_episodes(factory, dict(zip(names, (pursuer, evader), strict=True)),
                                 [Matchup(*names, 1)], initial_conditions=given_states(start_states),
                                 generators=[np.random.default_rng(policy_seed)],
                                 max_steps=game.horizon_steps)
    return Outcome(int(played.outcome[0])), int(played.statistics["length"][0])
