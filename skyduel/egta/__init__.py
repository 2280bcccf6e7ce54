"""Empirical game-theoretic analysis: payoff tables over growing populations, evaluation, PSRO, metrics.

The package knows no quadrotor and never imports ``skyduel.game`` or ``skyduel.dynamics``: it imports
numpy, scipy and pandas; games reach it through small protocols (``PSROGame``, a ``MatchupPlayer`` that
plays matchup blocks, an ``OutcomeScheme``), so the quadrotor game (``skyduel.game.pursuit_evasion_player``
and ``skyduel.game.PURSUIT_EVASION``), a matrix game and an OpenSpiel game (``pyspiel`` imported lazily)
run on the same loop.
"""

from skyduel.egta.convergence import nash_conv_by_generation
from skyduel.egta.empirical_game import STAT_PREFIX, EmpiricalGame
from skyduel.egta.evaluation import Matchup, MatchupEvaluator, MatchupPlayer, evaluate_missing, plan_missing
from skyduel.egta.executor import Executor, LocalExecutor, ProcessExecutor
from skyduel.egta.matrix_game import (
    MatrixBestResponse,
    MatrixGame,
    PureStrategy,
    biased_rps,
    random_zero_sum,
    rps,
)
from skyduel.egta.members import KINDS, EmpiricalGameError, Member, OutcomeScheme
from skyduel.egta.metrics import (
    game_nash_conv,
    generation_win_rates,
    population_balanced_score,
    population_value,
    relative_population_performance_between,
    triangularity,
)
from skyduel.egta.openspiel_game import OpenSpielGame, openspiel_available
from skyduel.egta.oracle import BatchOracle, BestResponseRequest, BestResponseResult, LoggingOracle
from skyduel.egta.persistence import GameFileError
from skyduel.egta.psro import PSRO, Oracle, PSROGame, PSROIteration

__all__ = [
    "KINDS",
    "PSRO",
    "STAT_PREFIX",
    "BatchOracle",
    "BestResponseRequest",
    "BestResponseResult",
    "EmpiricalGame",
    "EmpiricalGameError",
    "Executor",
    "GameFileError",
    "LocalExecutor",
    "LoggingOracle",
    "Matchup",
    "MatchupEvaluator",
    "MatchupPlayer",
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
    "biased_rps",
    "evaluate_missing",
    "game_nash_conv",
    "generation_win_rates",
    "nash_conv_by_generation",
    "openspiel_available",
    "plan_missing",
    "population_balanced_score",
    "population_value",
    "random_zero_sum",
    "relative_population_performance_between",
    "rps",
    "triangularity",
]
