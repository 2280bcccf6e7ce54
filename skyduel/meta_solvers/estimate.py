"""``Estimate``: a point value with a percentile interval over bootstrap draws, and batched zero-sum solving.

The meta-solvers' ``samples`` path passes an array of payoff or win-rate draws (leading axis = draws,
e.g. from ``skyduel.egta.uncertainty.sample_outcomes``); they return the point value computed on the point
table together with the equal-tailed percentile interval of the same quantity over the draws.
``nash_zero_sum_batch`` solves many zero-sum games at once with alternating regret matching+ and linear
averaging (Tammelin et al. 2015, "Solving large imperfect information games using CFR+"), stopping when
every game's duality gap is below a tolerance, so a bootstrap of the Nash value is one vectorized loop.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from skyduel.meta_solvers._validation import MetaSolverError, check_in_range

__all__ = ["Estimate", "as_draws", "nash_zero_sum_batch"]


@dataclasses.dataclass(frozen=True)
class Estimate:
    """A point value (scalar or vector) with its ``level`` percentile interval over bootstrap draws."""

    point: Any  # float or (k,) array: the quantity on the point table
    low: Any  # same shape: the (1 - level) / 2 quantile of the draws
    high: Any  # same shape: the (1 + level) / 2 quantile of the draws
    level: float  # e.g. 0.95
    draws: np.ndarray  # (draws, *shape) the quantity on every draw

    @classmethod
    def from_draws(cls, point: Any, draws: Any, level: float = 0.95) -> Estimate:
        """Return the estimate of ``point`` with the equal-tailed percentile interval of ``draws``."""
        check_in_range("level", level, 0.0, 1.0, low_open=True)
        if level >= 1.0:
            raise MetaSolverError(f"level must be below 1, got {level}")
        values = np.asarray(draws, dtype=np.float64)
        if values.ndim == 0 or values.shape[0] < 2:
            raise MetaSolverError(f"an interval needs at least 2 bootstrap draws, got shape {values.shape}")
        low, high = np.nanquantile(values, [(1.0 - level) / 2.0, (1.0 + level) / 2.0], axis=0)
        scalar = np.ndim(point) == 0
        as_out = (lambda v: float(v)) if scalar else (lambda v: np.asarray(v, dtype=np.float64))
        return cls(as_out(point), as_out(low), as_out(high), float(level), values)

    def half_width(self) -> Any:
        """Return half the interval's width (scalar or per component)."""
        return (np.asarray(self.high) - np.asarray(self.low)) / 2.0

    def excludes(self, threshold: float) -> Any:
        """Return whether the interval lies entirely on one side of ``threshold`` (a resolved comparison)."""
        return (np.asarray(self.low) > threshold) | (np.asarray(self.high) < threshold)

    def __str__(self) -> str:
        """Format as ``0.82 [0.77, 0.86]`` (scalars) or one such triple per component."""
        if np.ndim(self.point) == 0:
            return f"{self.point:.2f} [{self.low:.2f}, {self.high:.2f}]"
        return ", ".join(f"{p:.2f} [{lo:.2f}, {hi:.2f}]" for p, lo, hi in
                         zip(self.point, self.low, self.high, strict=True))


def as_draws(samples: Any, shape: tuple[int, ...], name: str = "samples") -> np.ndarray:
    """Return ``samples`` as a finite float array shaped ``(draws, *shape)`` or raise naming the problem."""
    array = np.asarray(samples, dtype=np.float64)
    if array.ndim != len(shape) + 1 or array.shape[1:] != tuple(shape):
        raise MetaSolverError(f"{name} must have shape (draws, {', '.join(map(str, shape))}), "
                              f"got {array.shape}")
    if array.shape[0] < 2:
        raise MetaSolverError(f"{name}: an interval needs at least 2 draws, got {array.shape[0]}")
    if not np.all(np.isfinite(array)):
        raise MetaSolverError(f"{name} has missing (NaN) or infinite values; evaluate every matchup first")
    return array


def _regret_matching_step(regret: np.ndarray, utility: np.ndarray, strategy: np.ndarray) -> np.ndarray:
    """Add the instantaneous regrets (RM+: clipped at 0) and return the new cumulative regrets."""
    expected = np.sum(strategy * utility, axis=-1, keepdims=True)
    return np.maximum(regret + utility - expected, 0.0)


def _strategy(regret: np.ndarray) -> np.ndarray:
    """Regret-matching strategy: positive regrets normalized, uniform where all are 0."""
    total = regret.sum(axis=-1, keepdims=True)
    uniform = np.full_like(regret, 1.0 / regret.shape[-1])
    return np.where(total > 0, regret / np.where(total > 0, total, 1.0), uniform)


def nash_zero_sum_batch(payoffs: Any, *, tolerance: float = 1e-3, max_iterations: int = 20_000,
                        check_every: int = 50) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(x, y, value, gap)`` of approximate Nash equilibria of a batch of zero-sum games.

    ``payoffs`` has shape ``(draws, n, m)`` (row utility). Alternating RM+ with linearly weighted averages
    runs until each game's duality gap ``max_i (A y)_i - min_j (x A)_j`` is at most ``tolerance`` (or
    ``max_iterations``); ``value`` is the midpoint of the two bounds, so it is within ``gap / 2`` of the
    game's exact value. Each iteration is two batched matrix-vector products (no loop over games).
    """
    A = np.asarray(payoffs, dtype=np.float64)
    if A.ndim != 3 or A.shape[1] == 0 or A.shape[2] == 0 or not np.all(np.isfinite(A)):
        raise MetaSolverError(f"nash_zero_sum_batch needs finite payoffs shaped (draws, n, m), got {A.shape}")
    check_in_range("tolerance", tolerance, 0.0, low_open=True)
    check_in_range("max_iterations", max_iterations, 1, integer=True)
    draws, n, m = A.shape
    x_out, y_out = np.zeros((draws, n)), np.zeros((draws, m))
    lower_out, upper_out = np.full(draws, -np.inf), np.full(draws, np.inf)
    active = np.arange(draws)  # games still iterating; converged ones are frozen and dropped
    games = A
    row_regret, col_regret = np.zeros((draws, n)), np.zeros((draws, m))
    x, y = np.full((draws, n), 1.0 / n), np.full((draws, m), 1.0 / m)
    x_sum, y_sum = np.zeros((draws, n)), np.zeros((draws, m))
    for iteration in range(1, int(max_iterations) + 1):
        transposed = np.swapaxes(games, 1, 2)
        row_regret = _regret_matching_step(row_regret, np.matmul(games, y[..., None])[..., 0], x)
        x = _strategy(row_regret)
        x_sum += iteration * x
        col_regret = _regret_matching_step(col_regret, -np.matmul(transposed, x[..., None])[..., 0], y)
        y = _strategy(col_regret)
        y_sum += iteration * y
        if iteration % check_every and iteration != max_iterations:
            continue
        x_avg = x_sum / x_sum.sum(axis=1, keepdims=True)
        y_avg = y_sum / y_sum.sum(axis=1, keepdims=True)
        lower = np.matmul(transposed, x_avg[..., None])[..., 0].min(axis=1)
        upper = np.matmul(games, y_avg[..., None])[..., 0].max(axis=1)
        x_out[active], y_out[active], lower_out[active], upper_out[active] = x_avg, y_avg, lower, upper
        going = upper - lower > tolerance
        if not going.any():
            break
        if not going.all():
            active, games = active[going], games[going]
            row_regret, col_regret, x, y = row_regret[going], col_regret[going], x[going], y[going]
            x_sum, y_sum = x_sum[going], y_sum[going]
    return x_out, y_out, (lower_out + upper_out) / 2.0, upper_out - lower_out
