"""The ``MetaSolver`` interface, ``(game, role) -> probabilities over the opposite population``, its solvers
and their registry (``get(name, **params)``, ``register_meta_solver(name, cls)``).

A solver reads a game through the small ``MetaGame`` protocol (``skyduel.egta.EmpiricalGame`` implements
it; so can any two-population table), so this module knows nothing about quadrotors. Every registered
solver is a frozen dataclass whose fields are its parameters, each with one name, one default and its
accepted range declared once (``skyduel.config``); a run config holds the instance itself
(``MethodConfig.meta_solver``, TOML ``[method.meta_solver]`` ``name = "hedge"`` ``gamma = 0.7``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from skyduel import plugins
from skyduel.config import Checked, bounded, non_negative
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.meta_solvers._validation import MetaSolverError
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
    "meta_solver_class",
    "meta_strategy_profile",
    "names",
    "register_meta_solver",
    "sources",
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
class Hedge(Checked):
    """The paper's Hedge sampler, eq. (sampling), from the win rates of ``role``'s newest member."""

    gamma: float = bounded(0.7, 0.0, 1.0)
    """Mixing weight gamma_h between the Hedge weights and uniform (paper: nominal AMSPBH 0.7)."""
    eta: float = bounded(2.0, 0.0)
    """Temperature eta_h of the Hedge weights on the win rates (paper: nominal 2; 0 is uniform)."""
    name: ClassVar[str] = "hedge"
    reads_newest_row: ClassVar[bool] = True  # only the newest member's row matters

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
class ProjectedReplicatorDynamics(Checked):
    """Projected replicator dynamics (PSRO's PRD), averaged iterates."""

    iterations: int = bounded(20_000, 1)
    """Replicator steps."""
    dt: float = bounded(1e-2, 0.0, low_open=True)
    """Step size."""
    gamma: float = bounded(1e-6, 0.0, 1.0)
    """Exploration floor of the projection."""
    average_last: int | None = None
    """Average only the last N iterates (None: all)."""
    name: ClassVar[str] = "prd"

    def __post_init__(self) -> None:
        """Check the declared ranges, then that the averaged tail fits inside the iterations."""
        super().__post_init__()
        if self.average_last is not None and not 1 <= self.average_last <= self.iterations:
            raise ConfigError.at("average_last", f"must be >= 1 and <= iterations ({self.iterations}), "
                                 f"got {self.average_last!r}")

    def __call__(self, game: MetaGame, role: str) -> np.ndarray:
        """Return the opponent population's PRD strategy."""
        _other(game, role)

        def solve(own: np.ndarray, theirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return projected_replicator_dynamics(own, theirs, iterations=self.iterations, dt=self.dt,
                                                 gamma=self.gamma, average_last=self.average_last)

        return _profile_solver(solve, game, role, (self.name, self.iterations, self.dt, self.gamma,
                                                   self.average_last))


@dataclasses.dataclass(frozen=True)
class RegretMatching(Checked):
    """Regret matching (RM+ by default), average strategies."""

    iterations: int = bounded(20_000, 1)
    """Regret-matching iterations."""
    plus: bool = True
    """RM+ (regrets floored at 0) instead of plain regret matching."""
    name: ClassVar[str] = "rm"

    def __post_init__(self) -> None:
        """Check the declared ranges and the flag."""
        super().__post_init__()
        if not isinstance(self.plus, bool):
            raise ConfigError.at("plus", f"expected true or false, got {self.plus!r}")

    def __call__(self, game: MetaGame, role: str) -> np.ndarray:
        """Return the opponent population's regret-matching strategy."""
        _other(game, role)

        def solve(own: np.ndarray, theirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return regret_matching(own, theirs, iterations=self.iterations, plus=self.plus)

        return _profile_solver(solve, game, role, (self.name, self.iterations, self.plus))


@dataclasses.dataclass(frozen=True)
class AlphaRank(Checked):
    """Two-population alpha-Rank; returns the opponent population's stationary marginal."""

    alpha: float = non_negative(10.0)
    """Selection intensity."""
    population_size: int = bounded(50, 2)
    """Size m of the Moran process's populations."""
    name: ClassVar[str] = "alpharank"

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
_SOURCES: dict[str, str] = dict.fromkeys(_REGISTRY, "built-in")


def _load_plugins() -> None:
    """The installed meta-solvers (entry-point group ``skyduel.meta_solvers``), once per process."""
    plugins.load_entry_points("meta_solvers", register_meta_solver, _REGISTRY.__contains__)


def register_meta_solver(name: str, cls: type) -> type:
    """Register the meta-solver dataclass ``cls`` under ``name`` (run configs then choose it by name).

    ``cls`` is a frozen dataclass whose fields are its parameters (declare their ranges with
    ``skyduel.config.bounded`` and inherit ``skyduel.config.Checked`` to have them checked) and whose
    instances are called as ``solver(game, role)``, returning probabilities over the population opposite
    to ``role``. Its ``name`` class attribute is set to ``name``. Returns ``cls``, so it also works as a
    decorator's body. Registering another class under a taken name raises ``ConfigError``. An installed
    package registers one with an entry point (group ``skyduel.meta_solvers``, ``skyduel.plugins``).
    Example::

        import dataclasses
        import numpy as np
        from skyduel.config import Checked, bounded
        from skyduel.meta_solvers import register_meta_solver

        @dataclasses.dataclass(frozen=True)
        class Softmax(Checked):
            temperature: float = bounded(1.0, 0.0, low_open=True)

            def __call__(self, game, role):
                other = next(r for r in game.roles if r != role)
                mean = np.nanmean(game.win_rate_array(other), axis=1)  # opponents' win rates
                weights = np.exp(mean / self.temperature)
                return weights / weights.sum()

        register_meta_solver("softmax", Softmax)
        # run config TOML:  [method.meta_solver]  name = "softmax"  temperature = 0.5
    """
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise ConfigError(f"meta-solver {name!r}: expected a dataclass class, got {cls!r}")
    if not any("__call__" in vars(base) for base in cls.__mro__[:-1]):
        raise ConfigError(f"meta-solver {name!r}: {cls.__name__} has no __call__(game, role)")
    taken = _REGISTRY.get(str(name))
    if taken is not None and taken is not cls and (taken.__module__, taken.__qualname__) != (
            cls.__module__, cls.__qualname__):
        raise ConfigError(f"meta-solver {name!r} is already registered ({taken.__name__})")
    cls.name = str(name)
    _REGISTRY[str(name)] = cls
    _SOURCES[str(name)] = plugins.describe_source(cls)
    return cls


def names() -> list[str]:
    """Return the registered meta-solver names."""
    _load_plugins()
    return sorted(_REGISTRY)


def sources() -> dict[str, str]:
    """Where each registered meta-solver came from (``built-in``, an entry point, a plugin module)."""
    _load_plugins()
    return dict(sorted(_SOURCES.items()))


def meta_solver_class(name: str) -> type:
    """Return the dataclass registered as ``name``; an unknown name lists the known ones and their sources."""
    _load_plugins()
    try:
        return _REGISTRY[str(name)]
    except KeyError:
        known = ", ".join(f"{known} ({source})" for known, source in sources().items())
        raise UnknownNameError(f"unknown meta-solver {name!r}; known: {known}") from None


def get(name: str, **params: Any) -> MetaSolver:
    """Return the meta-solver ``name`` built with its explicit, validated parameters ``params``."""
    cls = meta_solver_class(name)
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
