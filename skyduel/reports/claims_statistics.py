"""The claims' generic statistics: a hierarchical bootstrap over seeds and games, differences, verdicts.

A *statistic* maps the outcome counts of a run's cells (matchups with counts per outcome) to one value
(``win_share``, ``distinct_profiles``); ``estimate`` takes it over a method's seeds into a ``SeedEstimate``,
``difference`` compares two of them (or one and a constant) into a ``Difference`` with its verdict.
``skyduel.reports.claims`` builds the cells of each claim metric from finished runs and re-exports every
public name of this module.

Intervals come from a two-level (hierarchical) bootstrap: each draw resamples the method's seeds with
replacement, then each chosen seed's games (every cell's outcome shares drawn from their Jeffreys
posterior ``Dirichlet(counts + 1/2)``, the game-level draw of ``skyduel.egta.uncertainty.sample_outcomes``
and ``skyduel.egta.exploit.seed_bootstrap_interval``, so a cell of 0 or 256 wins out of 256 still has
width), and recomputes the mean over seeds; the interval is the equal-tailed percentile interval of the
draws (``numpy.random.Generator``, seeded). With two or three seeds the seed level has only a handful of
distinct resamples, so the interval understates the spread between seeds: read it as a lower bound on
the uncertainty. A difference of two methods combines independent draws of
both means (paired by seed for two quantities of the same runs). Its verdict: "resolved: A > B" when the
interval lies above 0, "resolved: A < B" below 0, else "not resolved at this scale", with the seeds per
method that would resolve it if the half-width shrank as ``sqrt(n_now / n)``; one seed has no spread
over seeds and resolves nothing. A projection past ``MAX_PROJECTED_SEEDS`` is not given: such a difference
is too close to 0 for its sign to be settled by seeds at this scale ("not resolvable").
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from skyduel.egta.uncertainty import dirichlet_shares
from skyduel.errors import ConfigError
from skyduel.game.outcome import OUTCOME_NAMES, WINNING_OUTCOMES
from skyduel.policy import Role

__all__ = [
    "DRAWS",
    "MAX_PROJECTED_SEEDS",
    "OUTCOMES",
    "Difference",
    "SeedEstimate",
    "Statistic",
    "difference",
    "distinct_profiles",
    "estimate",
    "estimates_frame",
    "lower_is_better",
    "seeds_to_resolve",
    "verdict",
    "win_share",
]

OUTCOMES: tuple[str, ...] = tuple(OUTCOME_NAMES.values())
"""The pursuit-evasion outcome columns (``skyduel.game.outcome``: capture, escape, pursuer_oob,
evader_oob), in the order of a cell's counts."""
DRAWS = 2000
"""Bootstrap draws per estimate."""
MAX_PROJECTED_SEEDS = 100
"""The most seeds per method a projection names. The projection holds the point estimate fixed while the
interval shrinks; past ~100 seeds the estimate is within a tenth of the present half-width of 0, where
that assumption says nothing (a difference of -0.00 projected to ~236,244,147 seeds), so such a
difference reads "not resolvable" instead."""
Statistic = Callable[[np.ndarray], np.ndarray]
"""``statistic(counts) -> values``: counts (or outcome shares; only each cell's proportions matter) of shape
``(draws, cells, outcomes)`` to one value per draw."""


def win_share(role: Role | str, weights: Sequence[float], columns: Sequence[str] = OUTCOMES) -> Statistic:
    """Weighted mean over cells of ``role``'s win share (its winning outcomes among ``columns``)."""
    wins = [columns.index(outcome.name.lower()) for outcome in WINNING_OUTCOMES[Role(role)]]
    weight = np.asarray(weights, dtype=np.float64)

    def statistic(counts: np.ndarray) -> np.ndarray:
        share = counts[..., wins].sum(axis=-1) / counts.sum(axis=-1)
        return share @ weight

    return statistic




def distinct_profiles(members: int, opponents: int) -> Statistic:
    """Distinct rows among ``members`` profiles; cells are member-major, a row's entries the most frequent
    outcome against each of ``opponents`` opponents (ties: the first in ``OUTCOMES``)."""

    def statistic(counts: np.ndarray) -> np.ndarray:
        kinds = counts.shape[-1]
        majority = counts.argmax(axis=-1).reshape(counts.shape[0], members, opponents)
        codes = (majority * kinds ** np.arange(opponents)).sum(axis=-1)
        ordered = np.sort(codes, axis=1)
        return 1.0 + (np.diff(ordered, axis=1) != 0).sum(axis=1)

    return statistic


def _rng(seed: int, *labels: str) -> np.random.Generator:
    """A generator of its own for ``labels`` under the base ``seed`` (independent streams per estimate)."""
    return np.random.default_rng([int(seed), *(zlib.crc32(label.encode()) for label in labels)])


@dataclasses.dataclass(frozen=True, eq=False)
class SeedEstimate:
    """A statistic of one method over its seeds: per-seed values and their game-resampled draws."""

    method: str
    metric: str
    seeds: tuple[int, ...]
    values: np.ndarray  # (S,) the statistic on each seed's observed counts
    game_draws: np.ndarray  # (S, D) the statistic on each seed's posterior draws of its games
    claim: str = ""
    level: float = 0.95
    seed: int = 0
    role: str = ""  # the role measured ("" when both)
    generation: int | None = None  # the generation measured (claim i)

    @property
    def mean(self) -> float:
        """The mean over seeds."""
        return float(np.mean(self.values))

    def draws(self, picks: np.ndarray | None = None) -> np.ndarray:
        """Hierarchical draws of the mean: seeds resampled (``picks``, shape (D, S), or fresh), then games."""
        count, size = self.game_draws.shape
        rng = _rng(self.seed, "draws", self.method, self.metric)
        if picks is None:
            picks = rng.integers(0, count, size=(size, count))
        games = rng.integers(0, size, size=picks.shape)
        return self.game_draws[picks, games].mean(axis=1)

    def interval(self) -> tuple[float, float]:
        """The equal-tailed ``level`` percentile interval of the mean over seeds."""
        tail = (1.0 - self.level) / 2.0
        low, high = np.quantile(self.draws(), [tail, 1.0 - tail])
        return float(low), float(high)


def estimate(method: str, metric: str, cells: Mapping[int, np.ndarray],
             statistic: Statistic | Mapping[int, Statistic], *, claim: str = "", draws: int = DRAWS,
             level: float = 0.95, seed: int = 0, role: str = "",
             generation: int | None = None) -> SeedEstimate:
    """Estimate ``statistic`` (one, or one per seed) of ``method`` from each seed's cell counts (seed ->
    ``(cells, outcomes)``): the mean over seeds and its hierarchical bootstrap draws."""
    if not cells:
        raise ConfigError(f"{method}: no seeds to estimate {metric!r} from")
    seeds = tuple(sorted(cells))
    values, game_draws = [], []
    for run_seed in seeds:
        counts = np.asarray(cells[run_seed], dtype=np.int64)
        totals = counts.sum(axis=-1)
        if counts.ndim != 2 or (totals <= 0).any():
            raise ConfigError(f"{method} seed {run_seed}: {metric!r} needs games in every cell")
        rng = _rng(seed, "games", method, metric, str(run_seed))
        shares = dirichlet_shares(counts, draws, rng)  # the Jeffreys prior, as egta's bootstraps
        function = statistic[run_seed] if isinstance(statistic, Mapping) else statistic
        values.append(float(function(counts[None].astype(np.float64))[0]))
        game_draws.append(function(shares))
    return SeedEstimate(method, metric, seeds, np.asarray(values), np.vstack(game_draws), claim, level, seed,
                        role, generation)


def verdict(low: float, high: float, first: str, second: str, seeds: int) -> str:
    """The verdict on ``A - B``: "resolved: A > B" or "resolved: A < B" when its interval excludes 0."""
    if seeds < 2:
        return "not resolved at this scale (one seed: no spread over seeds)"
    if low > 0:
        return f"resolved: {first} > {second}"
    if high < 0:
        return f"resolved: {first} < {second}"
    return "not resolved at this scale"


def seeds_to_resolve(point: float, low: float, high: float, seeds: int) -> int | None:
    """Seeds per method at which the interval's half-width, shrinking as ``sqrt(seeds / n)``, falls below
    ``|point|`` (None: one seed, a zero or missing estimate, or past ``MAX_PROJECTED_SEEDS``)."""
    half = (high - low) / 2.0
    if seeds < 2 or not (np.isfinite(point) and np.isfinite(half)) or point == 0:
        return None
    needed = max(math.ceil(seeds * (half / abs(point)) ** 2), seeds + 1)
    return needed if needed <= MAX_PROJECTED_SEEDS else None


@dataclasses.dataclass(frozen=True)
class Difference:
    """``first - second`` of one metric with its interval and verdict."""

    metric: str
    first: str
    second: str
    point: float
    low: float
    high: float
    seeds: int  # the fewer seeds of the two sides
    claim: str = ""

    @property
    def verdict(self) -> str:
        """The verdict sentence (``verdict``)."""
        return verdict(self.low, self.high, self.first, self.second, self.seeds)

    @property
    def seeds_needed(self) -> int | None:
        """Seeds per method that would resolve an unresolved difference (None once resolved)."""
        if self.verdict.startswith("resolved"):
            return None
        return seeds_to_resolve(self.point, self.low, self.high, self.seeds)


def difference(first: SeedEstimate, second: SeedEstimate | float, *, label: str | None = None,
               paired: bool = False, metric: str | None = None) -> Difference:
    """``first - second`` (another estimate, or a constant such as 0.5) with its percentile interval.

    ``paired``: both estimates come from the same runs (same seeds), and each draw resamples them together.
    """
    tail = (1.0 - first.level) / 2.0
    if isinstance(second, SeedEstimate):
        if paired and first.seeds != second.seeds:
            raise ConfigError(f"{first.metric} and {second.metric}: paired estimates need the same seeds "
                              f"({list(first.seeds)} vs {list(second.seeds)})")
        if paired:
            count, size = first.game_draws.shape
            picks = _rng(first.seed, "paired", first.method, first.metric, second.metric).integers(
                0, count, size=(size, count))
            draws = first.draws(picks) - second.draws(picks)
        else:
            draws = first.draws() - second.draws()
        point, seeds, name = first.mean - second.mean, min(len(first.seeds), len(second.seeds)), second.method
    else:
        draws = first.draws() - float(second)
        point, seeds, name = first.mean - float(second), len(first.seeds), f"{float(second):g}"
    low, high = np.quantile(draws, [tail, 1.0 - tail])
    return Difference(metric or first.metric, first.method, label or name, float(point), float(low),
                      float(high), seeds, first.claim)


def lower_is_better(metric: str) -> bool:
    """Whether a smaller value of ``metric`` is the better result: an exploiter's win rate against the
    measured target (``... exploited, ...``); every other claim metric is a win rate or a count of
    distinct profiles of the measured role, where larger is better."""
    return " exploited" in metric


def estimates_frame(estimates: Sequence[SeedEstimate]) -> pd.DataFrame:
    """Rows method x metric: claim, role, generation, mean, low, high, min (the lowest seed's value), worst
    (the worst seed's: the lowest where higher is better, the highest for an ``exploited`` metric, see
    ``lower_is_better``), std and seeds (the columns of ``skyduel.reports.tables.cross_method_summary``,
    so ``cross_method_figure`` draws them)."""
    rows = []
    for item in estimates:
        low, high = item.interval()
        worst = np.max(item.values) if lower_is_better(item.metric) else np.min(item.values)
        rows.append({"method": item.method, "metric": item.metric, "claim": item.claim, "role": item.role,
                     "generation": item.generation, "mean": item.mean,
                     "low": low, "high": high, "min": float(np.min(item.values)), "worst": float(worst),
                     "std": float(np.std(item.values, ddof=1)) if len(item.values) > 1 else 0.0,
                     "seeds": len(item.seeds)})
    return pd.DataFrame(rows, columns=["method", "metric", "claim", "role", "generation", "mean", "low",
                                       "high", "min", "worst", "std", "seeds"])
