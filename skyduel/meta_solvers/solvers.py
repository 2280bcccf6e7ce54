"""The ``MetaSolver`` interface, ``(game, role) -> probabilities over the opposite population``, its solvers
and the registry ``get(name, **params)``.

A solver reads a game through the small ``MetaGame`` protocol (``skyduel.egta.EmpiricalGame`` implements
it; so can any two-population table), so this module knows nothing about quadrotors.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from skyduel.errors import ConfigError, UnknownNameError
from skyduel.meta_solvers._validation import MetaSolverError, check_in_range
from skyduel.meta_solvers.alpharank import alpharank_two_population
from skyduel.meta_solvers.basic import hedge, latest, uniform
from skyduel.meta_solvers.learning import projected_replicator_dynamics, regret_matching
from skyduel.meta_solvers.nash import nash_zero_sum

__all__ = [
    "AlphaRank",
    "Hedge",
    "Latest",
    "MetaGame",
    "MetaSolver",
    "Nash",
    "ProjectedReplicatorDynamics",
    "RegretMatching",
    "Uniform",
    "get",
    "meta_strategy_profile",
    "names",
]


@runtime_checkable
class MetaGame(Protocol):
    """What a meta-solver reads: two populations and the payoff / win-rate tables between them."""

    @property
    def roles(self) -> tuple[str, str]:
        """The two roles, row role first."""
        ...

    def population_size(self, role: str) -> int:
        """Number of members of ``role``'s population."""
        ...

    def payoff_array(self, role: str) -> np.ndarray:
        """``role``'s mean utility, shape ``(members of role, members of the other role)``; NaN if missing."""
        ...

    def win_rate_array(self, role: str) -> np.ndarray:
        """``role``'s win rate in [0, 1], same shape as ``payoff_array(role)``; NaN if missing."""
        ...


@runtime_checkable
class MetaSolver(Protocol):
    """Turns a game into the probabilities with which ``role`` meets each member of the other population."""

    name: ClassVar[str]

    def __call__(self, game: MetaGame, role: str) -> np.ndarray:
        """Return a probability vector over the population opposite to ``role``."""
        ...


def _other(game: MetaGame, role: str) -> str:
    """Return the role opposite to ``role`` in ``game``."""
    roles = tuple(str(r) for r in game.roles)
    role = str(role)
    if role not in roles:
        raise MetaSolverError(f"unknown role {role!r}; the game's roles are {', '.join(roles)}")
    return roles[1] if role == roles[0] else roles[0]


def _bimatrix(game: MetaGame, role: str) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(role's utility, opponent's utility)``, both shaped ``(role members, opponent members)``."""
    return game.payoff_array(role), game.payoff_array(_other(game, role)).T


def _profile_solver(solve: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
                    game: MetaGame, role: str, key: tuple[Any, ...]) -> np.ndarray:
    """Solve the whole game once in the row role's orientation and return ``role``'s opponent's strategy.

    The two roles' calls on an unchanged table share one solve (cached by the payoff bytes), so
    computing a full meta-strategy profile costs one run of an iterative solver, not two.
    """
    row_role = str(game.roles[0])
    own, theirs = _bimatrix(game, row_role)
    cache_key = (key, own.shape, own.tobytes(), theirs.tobytes())
    cached = _PROFILE_CACHE.get(cache_key)
    if cached is None:
        cached = solve(own, theirs)
        _PROFILE_CACHE.clear()  # keep only the latest table
        _PROFILE_CACHE[cache_key] = cached
    row_strategy, col_strategy = cached
    return col_strategy.copy() if str(role) == row_role else row_strategy.copy()


_PROFILE_CACHE: dict[tuple[Any, ...], tuple[np.ndarray, np.ndarray]] = {}


@dataclasses.dataclass(frozen=True)
class Uniform:
    """Uniform over the opponent population (AMSPB, fictitious-play style)."""

    name: ClassVar[str] = "uniform"
    reads_newest_row: ClassVar[bool] = True  # only the newest member's row matters

    def __call__(self, game: MetaGame, role: str) -> np.ndarray:
        """Return uniform probabilities over the opponents of ``role``."""
        return uniform(game.population_size(_other(game, role)))


@dataclasses.dataclass(frozen=True)
class Latest:
    """All mass on the newest opponent (AMSDRL)."""

    name: ClassVar[str] = "latest"
    reads_newest_row: ClassVar[bool] = True  # only the newest member's row matters

    def __call__(self, game: MetaGame, role: str) -> np.ndarray:
        """Return a one-hot vector on the last member of the opposite population."""
        return latest(game.population_size(_other(game, role)))


@dataclasses.dataclass(frozen=True)
class Hedge:
    """The paper's Hedge sampler, eq. (sampling), from the win rates of ``role``'s newest member."""

    gamma: float = 0.7  # paper: nominal AMSPBH gamma_h = 0.7
    eta: float = 2.0  # paper: nominal AMSPBH eta_h = 2
    name: ClassVar[str] = "hedge"
    reads_newest_row: ClassVar[bool] = True  # only the newest member's row matters

    def __post_init__(self) -> None:
        """Validate gamma in [0, 1] and eta >= 0."""
        check_in_range("gamma", self.gamma, 0.0, 1.0)
        check_in_range("eta", self.eta, 0.0)

    def __call__(self, game: MetaGame, role: str, samples: Any | None = None) -> Any:
        """Return eq. (sampling) over the opponents, from the newest ``role`` member's win rates.

        With ``samples`` (``win_rate_draws(role)`` -> ``(draws, members, opponents)``, e.g.
        ``skyduel.egta.uncertainty.OutcomeSamples``) return an ``Estimate`` with a 95% interval instead.
        """
        _other(game, role)
        rates = game.win_rate_array(role)
        if rates.shape[0] == 0:
            raise MetaSolverError(f"hedge: the {role} population is empty")
        draws = None if samples is None else samples.win_rate_draws(role)[:, -1]
        return hedge(rates[-1], self.gamma, self.eta, samples=draws)


@dataclasses.dataclass(frozen=True)
class Nash:
    """A Nash equilibrium of the zero-sum empirical game (linear programming, HiGHS)."""

    name: ClassVar[str] = "nash"

    def __call__(self, game: MetaGame, role: str, samples: Any | None = None) -> Any:
        """Return the opponent population's equilibrium strategy.

        With ``samples`` (``payoff_draws(role)`` -> ``(draws, members, opponents)``) return an
        ``Estimate`` of that strategy with a 95% percentile interval per opponent.
        """
        _other(game, role)
        draws = None if samples is None else samples.payoff_draws(role)
        _, opponent_strategy, _ = nash_zero_sum(game.payoff_array(role), samples=draws)
        return opponent_strategy


@dataclasses.dataclass(frozen=True)
class ProjectedReplicatorDynamics:
    """Projected replicator dynamics (PSRO's PRD), averaged iterates."""

    iterations: int = 20_000
    dt: float = 1e-2
    gamma: float = 1e-6
    average_last: int | None = None
    name: ClassVar[str] = "prd"

    def __post_init__(self) -> None:
        """Validate the iteration count, step size and exploration floor."""
        check_in_range("iterations", self.iterations, 1, integer=True)
        check_in_range("dt", self.dt, 0.0, low_open=True)
        check_in_range("gamma", self.gamma, 0.0, 1.0)
        if self.average_last is not None:
            check_in_range("average_last", self.average_last, 1, self.iterations, integer=True)

    def __call__(self, game: MetaGame, role: str) -> np.ndarray:
        """Return the opponent population's PRD strategy."""
        _other(game, role)

        def solve(own: np.ndarray, theirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return projected_replicator_dynamics(own, theirs, iterations=self.iterations, dt=self.dt,
                                                 gamma=self.gamma, average_last=self.average_last)

        return _profile_solver(solve, game, role, (self.name, self.iterations, self.dt, self.gamma,
                                                   self.average_last))


@dataclasses.dataclass(frozen=True)
class RegretMatching:
    """Regret matching (RM+ by default), average strategies."""

    iterations: int = 20_000
    plus: bool = True
    name: ClassVar[str] = "rm"

    def __post_init__(self) -> None:
        """Validate the iteration count and flag."""
        check_in_range("iterations", self.iterations, 1, integer=True)
        if not isinstance(self.plus, bool):
            raise ConfigError(f"plus: expected true or false, got {self.plus!r}")

    def __call__(self, game: MetaGame, role: str) -> np.ndarray:
        """Return the opponent population's regret-matching strategy."""
        _other(game, role)

        def solve(own: np.ndarray, theirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return regret_matching(own, theirs, iterations=self.iterations, plus=self.plus)

        return _profile_solver(solve, game, role, (self.name, self.iterations, self.plus))


@dataclasses.dataclass(frozen=True)
class AlphaRank:
    """Two-population alpha-Rank; returns the opponent population's stationary marginal."""

    alpha: float = 10.0
    population_size: int = 50
    name: ClassVar[str] = "alpharank"

    def __post_init__(self) -> None:
        """Validate alpha >= 0 and a population size of at least 2."""
        check_in_range("alpha", self.alpha, 0.0)
        check_in_range("population_size", self.population_size, 2, integer=True)

    def __call__(self, game: MetaGame, role: str) -> np.ndarray:
        """Return the opponent population's alpha-Rank marginal."""
        _other(game, role)

        def solve(own: np.ndarray, theirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            row, col, _ = alpharank_two_population(own, theirs, alpha=self.alpha,
                                                   population_size=self.population_size)
            return row, col

        return _profile_solver(solve, game, role, (self.name, self.alpha, self.population_size))


_REGISTRY: dict[str, type] = {cls.name: cls for cls in (
    Uniform, Latest, Hedge, Nash, ProjectedReplicatorDynamics, RegretMatching, AlphaRank)}


def names() -> list[str]:
    """Return the registered meta-solver names."""
    return sorted(_REGISTRY)


def get(name: str, **params: Any) -> MetaSolver:
    """Return the meta-solver ``name`` built with its explicit, validated parameters ``params``."""
    try:
        cls = _REGISTRY[str(name)]
    except KeyError:
        raise UnknownNameError(f"unknown meta-solver {name!r}; known: {', '.join(names())}") from None
    accepted = [field.name for field in dataclasses.fields(cls)]
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        listed = ", ".join(accepted) if accepted else "none"
        raise ConfigError(f"meta-solver {name!r} has no parameter {', '.join(unknown)}; accepted: {listed}")
    return cls(**params)


def meta_strategy_profile(solver: MetaSolver, game: MetaGame) -> dict[str, np.ndarray]:
    """Return each population's mixture: the probabilities the opposite role's oracle trains against."""
    roles: Sequence[str] = tuple(str(r) for r in game.roles)
    return {role: solver(game, _other(game, role)) for role in roles}
