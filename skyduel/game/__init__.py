"""The 1v1 pursuit-evasion Markov game: config, vectorized environment, observations, rewards, outcomes and
the matchup-play engine (``play_first_episodes``, ``play_matchup``, ``pursuit_evasion_player``).

``PursuitEvasionParallelEnv`` (the PettingZoo adapter) is loaded on first access, so the core does not
need pettingzoo or gymnasium.
"""

from typing import Any

from skyduel.game.config import EvaluationSpawn, GameConfig, TrainingSpawn
from skyduel.game.env import ACTION_DIM, PursuitEvasionEnv
from skyduel.game.matchups import (
    MatchupResult,
    given_states,
    play_matchup,
    pursuit_evasion_player,
    pursuit_evasion_setup,
)
from skyduel.game.mixture import OpponentMixtureEnv
from skyduel.game.observation import OBS_DIM, OBS_SLICES, observe, observe_arrays, rotation_matrix_flat
from skyduel.game.outcome import (
    OUTCOME_NAMES,
    PURSUIT_EVASION,
    WINNING_OUTCOMES,
    Outcome,
    evader_wins,
    pursuer_wins,
    wins,
)
from skyduel.game.play import FirstEpisodes, InitialConditions, MatchupPlayer, play_first_episodes
from skyduel.game.rewards import capture_factor, closing_speed, evader_reward, pursuer_reward, regularizer
from skyduel.game.spawn import Condition, quaternion_from_euler, sample_spawn
from skyduel.game.statistics import EPISODE_KEYS
from skyduel.matchup import Matchup, matchup_rng

__all__ = [
    "ACTION_DIM",
    "EPISODE_KEYS",
    "OBS_DIM",
    "OBS_SLICES",
    "OUTCOME_NAMES",
    "PURSUIT_EVASION",
    "WINNING_OUTCOMES",
    "Condition",
    "EvaluationSpawn",
    "FirstEpisodes",
    "GameConfig",
    "InitialConditions",
    "Matchup",
    "MatchupPlayer",
    "MatchupResult",
    "OpponentMixtureEnv",
    "Outcome",
    "PursuitEvasionEnv",
    "PursuitEvasionParallelEnv",
    "TrainingSpawn",
    "capture_factor",
    "closing_speed",
    "evader_reward",
    "evader_wins",
    "given_states",
    "matchup_rng",
    "observe",
    "observe_arrays",
    "play_first_episodes",
    "play_matchup",
    "pursuer_reward",
    "pursuer_wins",
    "pursuit_evasion_player",
    "pursuit_evasion_setup",
    "quaternion_from_euler",
    "regularizer",
    "rotation_matrix_flat",
    "sample_spawn",
    "wins",
]


def __getattr__(name: str) -> Any:
    """Load the PettingZoo adapter lazily."""
    if name == "PursuitEvasionParallelEnv":
        from skyduel.game.pettingzoo_env import PursuitEvasionParallelEnv

        return PursuitEvasionParallelEnv
    raise AttributeError(f"module 'skyduel.game' has no attribute {name!r}")
