"""Meta-solvers that turn an empirical game into opponent mixtures: uniform, latest, Hedge, Nash, PRD, RM,
alpha-Rank; plus the metrics that say how good a meta-strategy or a population is.

Plain functions (``hedge(win_rates, gamma, eta)``, ``nash_zero_sum(A)``, ...) sit under one interface,
``MetaSolver``: ``solver(game, role)`` returns probabilities over the population opposite to ``role``.
``get(name, **params)`` builds one by name; ``register_meta_solver(name, cls)`` adds a user's own (a
frozen dataclass of its parameters) without touching the package, and an installed package adds one with an
entry point (group ``skyduel.meta_solvers``; ``sources()`` says where each came from). Imports numpy and
scipy only.

Uncertainty: ``hedge``, ``nash_zero_sum``, ``nash_conv``, ``relative_population_performance``,
``balanced_score`` and ``triangularity_index`` take an optional ``samples`` argument (bootstrap draws of
their table, leading axis = draws); with it one call returns an ``Estimate`` (point value + percentile
interval). ``Hedge`` and ``Nash`` accept ``samples=`` (an object with ``win_rate_draws(role)`` /
``payoff_draws(role)``, such as ``skyduel.egta.uncertainty.OutcomeSamples``) the same way.
"""

from skyduel.meta_solvers._validation import MetaSolverError, as_payoff_matrix, check_probabilities
from skyduel.meta_solvers.alpharank import (
    alpharank_single_population,
    alpharank_two_population,
    fixation_probability,
)
from skyduel.meta_solvers.basic import hedge, latest, uniform
from skyduel.meta_solvers.estimate import Estimate, nash_zero_sum_batch
from skyduel.meta_solvers.learning import projected_replicator_dynamics, regret_matching
from skyduel.meta_solvers.metrics import (
    balanced_score,
    exploitability,
    nash_conv,
    relative_population_performance,
    triangularity_index,
)
from skyduel.meta_solvers.nash import max_entropy_maximin, maximin_strategy, nash_zero_sum
from skyduel.meta_solvers.solvers import (
    AlphaRank,
    Hedge,
    Latest,
    MetaGame,
    MetaSolver,
    Nash,
    ProjectedReplicatorDynamics,
    RegretMatching,
    Uniform,
    get,
    meta_solver_class,
    meta_strategy_profile,
    names,
    register_meta_solver,
    sources,
)

__all__ = [
    "AlphaRank",
    "Estimate",
    "Hedge",
    "Latest",
    "MetaGame",
    "MetaSolver",
    "MetaSolverError",
    "Nash",
    "ProjectedReplicatorDynamics",
    "RegretMatching",
    "Uniform",
    "alpharank_single_population",
    "alpharank_two_population",
    "as_payoff_matrix",
    "balanced_score",
    "check_probabilities",
    "exploitability",
    "fixation_probability",
    "get",
    "hedge",
    "latest",
    "max_entropy_maximin",
    "maximin_strategy",
    "meta_solver_class",
    "meta_strategy_profile",
    "names",
    "nash_conv",
    "nash_zero_sum",
    "nash_zero_sum_batch",
    "projected_replicator_dynamics",
    "register_meta_solver",
    "regret_matching",
    "relative_population_performance",
    "sources",
    "triangularity_index",
    "uniform",
]
