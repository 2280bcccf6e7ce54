"""Empirical game-theoretic analysis: payoff tables over growing populations, evaluation, PSRO, metrics.

The core (``EmpiricalGame``, ``PSRO``, ``MatrixGame``, executors) imports numpy, scipy and pandas only;
the quadrotor evaluation engine (``skyduel.egta.evaluation``) receives its environments from a factory.
"""

from skyduel.egta.empirical_game import STAT_PREFIX, EmpiricalGame
from skyduel.egta.members import KINDS, PURSUIT_EVASION, EmpiricalGameError, Member, OutcomeScheme
from skyduel.egta.persistence import GameFileError

__all__ = [
    "KINDS",
    "PURSUIT_EVASION",
    "STAT_PREFIX",
    "EmpiricalGame",
    "EmpiricalGameError",
    "GameFileError",
    "Member",
    "OutcomeScheme",
]
