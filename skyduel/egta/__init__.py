"""Empirical game-theoretic analysis: payoff tables over growing populations, evaluation, PSRO, metrics.

The core (``EmpiricalGame``, ``PSRO``, ``MatrixGame``, executors, the evaluation engine) imports numpy,
scipy and pandas only; the evaluation engine receives its environments from a factory
(``pursuit_evasion_setup`` imports ``skyduel.game`` lazily) and the OpenSpiel adapter imports
``pyspiel`` lazily.
"""

from skyduel.egta.empirical_game import STAT_PREFIX, EmpiricalGame
from skyduel.egta.evaluation import (
    Matchup,
    PursuitEvasionEvaluator,
    evaluate_matchups,
    evaluate_missing,
    plan_missing,
    pursuit_evasion_setup,
)
from skyduel.egta.executor import Executor, LocalExecutor, ProcessExecutor
from skyduel.egta.matrix_game import (
    MatrixBestResponse,
    MatrixGame,
    PureStrategy,
    biased_rps,
    random_zero_sum,
    rps,
)
from skyduel.egta.members import KINDS, PURSUIT_EVASION, EmpiricalGameError, Member, OutcomeScheme
from skyduel.egta.metrics import (
    game_nash_conv,
    generation_win_rates,
    population_balanced_score,
    population_value,
    relative_population_performance_between,
    triangularity,
)
from skyduel.egta.openspiel_game import OpenSpielGame, openspiel_available
from skyduel.egta.persistence import GameFileError
from skyduel.egta.psro import PSRO, Oracle, PSROGame, PSROIteration

__all__ = [
    "KINDS",
    "PSRO",
    "PURSUIT_EVASION",
    "STAT_PREFIX",
    "EmpiricalGame",
    "EmpiricalGameError",
    "Executor",
    "GameFileError",
    "LocalExecutor",
    "Matchup",
    "MatrixBestResponse",
    "MatrixGame",
    "Member",
    "OpenSpielGame",
    "Oracle",
    "OutcomeScheme",
    "PSROGame",
    "PSROIteration",
    "ProcessExecutor",
    "PureStrategy",
    "PursuitEvasionEvaluator",
    "biased_rps",
    "evaluate_matchups",
    "evaluate_missing",
    "game_nash_conv",
    "generation_win_rates",
    "openspiel_available",
    "plan_missing",
    "population_balanced_score",
    "population_value",
    "pursuit_evasion_setup",
    "random_zero_sum",
    "relative_population_performance_between",
    "rps",
    "triangularity",
]
