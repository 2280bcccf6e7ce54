"""Parametric bootstrap of an ``EmpiricalGame``: posterior draws of every matchup, and intervals of what
is derived from the table (Hedge and Nash mixtures, Nash value, NashConv, relative population performance,
the balanced score and the triangularity index).

Each matchup's outcome shares are drawn from their Jeffreys posterior, ``Dirichlet(counts + 1/2)`` over the
scheme's outcomes (a ``Beta(wins + 1/2, losses + 1/2)`` when only wins and losses matter), all matchups
and draws at once from one seeded ``np.random.Generator``. A draw's row-role win rate is the share of the
row role's win outcomes and its payoff is that minus the column role's win share, the definition the
matchup engine records. Every derived quantity is computed on each draw (vectorized: batched Nash via
``meta_solvers.nash_zero_sum_batch``) and reported as the point value on the observed table with the
equal-tailed percentile interval of the draws (``meta_solvers.Estimate``).
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.members import EmpiricalGameError
from skyduel.egta.metrics import generation_win_rates
from skyduel.meta_solvers import (
    Estimate,
    MetaSolverError,
    balanced_score,
    hedge,
    nash_conv,
    nash_zero_sum,
    nash_zero_sum_batch,
    triangularity_index,
)

__all__ = [
    "OutcomeSamples",
    "balanced_score_estimate",
    "dirichlet_shares",
    "hedge_estimate",
    "nash_conv_estimate",
    "nash_estimate",
    "relative_population_performance_estimate",
    "sample_outcomes",
    "triangularity_estimate",
    "uncertainty_summary",
]


@dataclasses.dataclass(frozen=True)
class OutcomeSamples:
    """Posterior draws of every matchup's win shares, row role rows (``win_rate_draws``/``payoff_draws``)."""

    roles: tuple[str, str]
    row_wins: np.ndarray  # (draws, row members, col members) share of the row role's win outcomes
    col_wins: np.ndarray  # (draws, row members, col members) share of the column role's win outcomes

    @property
    def draws(self) -> int:
        """The number of bootstrap draws."""
        return int(self.row_wins.shape[0])

    def _role(self, role: str) -> bool:
        """Return True for the row role, False for the column role; raise for another name."""
        if str(role) not in self.roles:
            raise EmpiricalGameError(f"unknown role {role!r}; the game's roles are {', '.join(self.roles)}")
        return str(role) == self.roles[0]

    def win_rate_draws(self, role: str) -> np.ndarray:
        """Return ``role``'s win-rate draws, shape ``(draws, its members, opponents)``."""
        return self.row_wins if self._role(role) else np.swapaxes(self.col_wins, 1, 2)

    def payoff_draws(self, role: str) -> np.ndarray:
        """Return ``role``'s payoff draws (own win share minus the opponent's), same orientation."""
        payoff = self.row_wins - self.col_wins
        return payoff if self._role(role) else -np.swapaxes(payoff, 1, 2)


def dirichlet_shares(counts: np.ndarray, draws: int, rng: np.random.Generator,
                     prior: float = 0.5) -> np.ndarray:
    """``draws`` samples of the outcome shares of each cell of ``counts`` (..., outcomes) from its
    ``Dirichlet(counts + prior)`` posterior: shape (draws, *counts.shape)."""
    gammas = rng.standard_gamma(np.asarray(counts) + prior, size=(int(draws), *np.shape(counts)))
    return gammas / gammas.sum(axis=-1, keepdims=True)


def sample_outcomes(game: EmpiricalGame, draws: int = 1000, seed: int | np.random.Generator = 0,
                    prior: float = 0.5) -> OutcomeSamples:
    """Draw ``draws`` tables of outcome shares from each matchup's ``Dirichlet(counts + prior)`` posterior.

    ``prior = 0.5`` is the Jeffreys prior. Matchups never evaluated are NaN in every draw.
    """
    if isinstance(draws, bool) or not isinstance(draws, int | np.integer) or draws < 2:
        raise EmpiricalGameError(f"draws must be an integer >= 2, got {draws!r}")
    if not prior > 0:
        raise EmpiricalGameError(f"prior must be > 0, got {prior!r}")
    counts, episodes = game.outcome_count_array()
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    shares = dirichlet_shares(counts, draws, rng, prior)
    shares[:, episodes == 0] = np.nan
    outcomes = list(game.scheme.outcomes)
    row_role, col_role = game.roles
    pick = [[outcomes.index(name) for name in game.scheme.wins_for(role)] for role in (row_role, col_role)]
    if not pick[0] and not pick[1]:
        raise EmpiricalGameError("the outcome scheme defines no wins: nothing to bootstrap")
    return OutcomeSamples(game.roles, shares[..., pick[0]].sum(axis=-1), shares[..., pick[1]].sum(axis=-1))


def _samples(game: EmpiricalGame, samples: OutcomeSamples | None, draws: int, seed: int) -> OutcomeSamples:
    """Return ``samples`` or fresh draws of ``game``."""
    return sample_outcomes(game, draws, seed) if samples is None else samples


def hedge_estimate(game: EmpiricalGame, role: str, gamma: float = 0.7, eta: float = 2.0, *,
                   samples: OutcomeSamples | None = None, level: float = 0.95, draws: int = 1000,
                   seed: int = 0) -> Estimate:
    """Return the Hedge mixture of ``role``'s newest member over its opponents, with intervals."""
    rates = game.win_rate_array(role)
    if rates.shape[0] == 0:
        raise EmpiricalGameError(f"hedge: the {role} population is empty")
    samples = _samples(game, samples, draws, seed)
    estimate = hedge(rates[-1], gamma, eta, samples=samples.win_rate_draws(role)[:, -1])
    return Estimate.from_draws(estimate.point, estimate.draws, level)


def nash_estimate(game: EmpiricalGame, *, samples: OutcomeSamples | None = None, level: float = 0.95,
                  draws: int = 1000, seed: int = 0) -> dict[str, Estimate]:
    """Return the Nash mixture of each role and the game value (row payoff, key ``"value"``)."""
    row_role, col_role = game.roles
    samples = _samples(game, samples, draws, seed)
    x, y, value = nash_zero_sum(game.payoff_array(row_role), samples=samples.payoff_draws(row_role))
    return {row_role: Estimate.from_draws(x.point, x.draws, level),
            col_role: Estimate.from_draws(y.point, y.draws, level),
            "value": Estimate.from_draws(value.point, value.draws, level)}


def nash_conv_estimate(game: EmpiricalGame, profile: Mapping[str, np.ndarray], *,
                       samples: OutcomeSamples | None = None, level: float = 0.95, draws: int = 1000,
                       seed: int = 0) -> Estimate:
    """Return NashConv of the fixed ``profile`` (role -> mixture over its population) with its interval."""
    row_role, col_role = game.roles
    samples = _samples(game, samples, draws, seed)
    estimate = nash_conv(game.payoff_array(row_role), profile[row_role], profile[col_role],
                         samples=samples.payoff_draws(row_role))
    return Estimate.from_draws(estimate.point, estimate.draws, level)


def _indices(game: EmpiricalGame, role: str, names: Sequence[str]) -> list[int]:
    """Positions of ``names`` in ``role``'s population, naming unknown members."""
    order = game.names(role)
    unknown = sorted(set(names) - set(order))
    if unknown:
        raise EmpiricalGameError(f"members {unknown} are not {role}s of the game")
    return [order.index(name) for name in names]


def relative_population_performance_estimate(
        game: EmpiricalGame, first: Mapping[str, Sequence[str]], second: Mapping[str, Sequence[str]], *,
        samples: OutcomeSamples | None = None, level: float = 0.95, draws: int = 1000,
        seed: int = 0) -> Estimate:
    """Return ``metrics.relative_population_performance_between(game, first, second)`` with its interval."""
    row_role, col_role = game.roles
    samples = _samples(game, samples, draws, seed)
    payoff, payoff_draws = game.payoff_array(row_role), samples.payoff_draws(row_role)

    def value(rows: Sequence[str], cols: Sequence[str]) -> tuple[float, np.ndarray]:
        i, j = _indices(game, row_role, rows), _indices(game, col_role, cols)
        _, _, point = nash_zero_sum(payoff[np.ix_(i, j)])
        sub = payoff_draws[:, i][:, :, j]
        if not np.all(np.isfinite(sub)):
            raise EmpiricalGameError("relative population performance: some matchups are not evaluated yet")
        return point, nash_zero_sum_batch(sub)[2]

    ahead, ahead_draws = value(first[row_role], second[col_role])
    behind, behind_draws = value(second[row_role], first[col_role])
    return Estimate.from_draws(0.5 * (ahead - behind), 0.5 * (ahead_draws - behind_draws), level)


def balanced_score_estimate(game: EmpiricalGame, pursuers: Sequence[str], evaders: Sequence[str],
                            opponent_pursuers: Sequence[str], opponent_evaders: Sequence[str], *,
                            samples: OutcomeSamples | None = None, level: float = 0.95, draws: int = 1000,
                            seed: int = 0) -> Estimate:
    """Return ``metrics.population_balanced_score`` with its interval (min of the two mean win rates)."""
    row_role, col_role = game.roles
    samples = _samples(game, samples, draws, seed)
    rows, cols = _indices(game, row_role, pursuers), _indices(game, col_role, opponent_evaders)
    evader_rows, pursuer_cols = _indices(game, col_role, evaders), _indices(game, row_role, opponent_pursuers)
    pursuer_rates = game.win_rate_array(row_role)[np.ix_(rows, cols)]
    evader_rates = game.win_rate_array(col_role)[np.ix_(evader_rows, pursuer_cols)]
    if np.isnan(pursuer_rates).any() or np.isnan(evader_rates).any():
        raise EmpiricalGameError("balanced score: some of the matchups are not evaluated yet")
    pursuer_draws = samples.win_rate_draws(row_role)[:, rows][:, :, cols].mean(axis=(1, 2))
    evader_draws = samples.win_rate_draws(col_role)[:, evader_rows][:, :, pursuer_cols].mean(axis=(1, 2))
    estimate = balanced_score(pursuer_rates.mean(), evader_rates.mean(), samples=(pursuer_draws,
                                                                                   evader_draws))
    return Estimate.from_draws(estimate.point, estimate.draws, level)


def triangularity_estimate(game: EmpiricalGame, method: str | None = None, *,
                           samples: OutcomeSamples | None = None, level: float = 0.95, draws: int = 1000,
                           seed: int = 0) -> Estimate:
    """Return ``metrics.triangularity(game, method)`` with its interval."""
    row_role, col_role = game.roles
    matrix = generation_win_rates(game, method)
    samples = _samples(game, samples, draws, seed)
    rows, cols = _indices(game, row_role, list(matrix.index)), _indices(game, col_role, list(matrix.columns))
    rate_draws = samples.win_rate_draws(row_role)[:, rows][:, :, cols]
    estimate = triangularity_index(matrix.to_numpy(), samples=rate_draws)
    return Estimate.from_draws(estimate.point, estimate.draws, level)


def uncertainty_summary(game: EmpiricalGame, *, gamma: float = 0.7, eta: float = 2.0, level: float = 0.95,
                        draws: int = 1000, seed: int = 0) -> pd.DataFrame:
    """Return one row per derived quantity (metric, component, point, low, high) from one set of draws.

    Covers each role's Hedge mixture (of its newest member) and Nash mixture, the Nash value, NashConv of
    the Hedge profile and the triangularity index (when each role has members of distinct generations).
    """
    samples = sample_outcomes(game, draws, seed)
    rows: list[dict[str, object]] = []

    def add(metric: str, estimate: Estimate, labels: Sequence[str] | None = None) -> None:
        if labels is None:
            rows.append({"metric": metric, "component": "", "point": estimate.point, "low": estimate.low,
                         "high": estimate.high})
            return
        for label, point, low, high in zip(labels, estimate.point, estimate.low, estimate.high, strict=True):
            rows.append({"metric": metric, "component": label, "point": point, "low": low, "high": high})

    profile = {}
    for role in game.roles:
        estimate = hedge_estimate(game, role, gamma, eta, samples=samples, level=level)
        add(f"hedge.{role}", estimate, game.names(game.other(role)))
        profile[game.other(role)] = estimate.point
    nash = nash_estimate(game, samples=samples, level=level)
    for role in game.roles:
        add(f"nash.{role}", nash[role], game.names(role))
    add("nash.value", nash["value"])
    add("nash_conv.hedge", nash_conv_estimate(game, profile, samples=samples, level=level))
    # No generation matrix (shared generations, or fewer than two per role): no triangularity index.
    with contextlib.suppress(EmpiricalGameError, MetaSolverError):
        add("triangularity", triangularity_estimate(game, samples=samples, level=level))
    return pd.DataFrame(rows, columns=["metric", "component", "point", "low", "high"]).assign(level=level)
