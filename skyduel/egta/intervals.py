"""Binomial confidence intervals of win rates and outcome shares from counts (Wilson and Jeffreys).

Both are vectorized over arrays of counts and use scipy's quantile functions (``scipy.stats.norm.ppf``,
``scipy.stats.beta.ppf``). Wilson (1927) inverts the normal score test; Jeffreys is the equal-tailed
interval of the ``Beta(k + 1/2, n - k + 1/2)`` posterior, with the usual boundary convention (lower bound 0
at ``k = 0``, upper bound 1 at ``k = n``) of Brown, Cai and DasGupta (2001), "Interval estimation for a
binomial proportion", Statistical Science 16(2). Where ``n = 0`` both bounds are NaN, never a fake [0, 1].
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from scipy import stats

from skyduel.egta.members import EmpiricalGameError

if TYPE_CHECKING:
    from skyduel.egta.empirical_game import EmpiricalGame

__all__ = ["INTERVAL_METHODS", "binomial_interval", "check_level", "jeffreys_interval", "matchup_intervals",
           "wilson_interval"]

INTERVAL_METHODS = ("wilson", "jeffreys")


def check_level(level: float) -> float:
    """Return ``level`` as a float, or raise unless it is a confidence level strictly inside (0, 1)."""
    if isinstance(level, bool) or not isinstance(level, int | float | np.floating) or not 0.0 < level < 1.0:
        raise EmpiricalGameError(f"confidence level must lie strictly between 0 and 1, got {level!r}")
    return float(level)


def _counts(successes: Any, trials: Any) -> tuple[np.ndarray, np.ndarray]:
    """Validate and broadcast success and trial counts to float arrays (NaN trials count as 0)."""
    k = np.asarray(successes, dtype=np.float64)
    n = np.asarray(trials, dtype=np.float64)
    k, n = np.broadcast_arrays(k, n)
    n = np.where(np.isfinite(n), n, 0.0)
    k = np.where(np.isfinite(k), k, 0.0)
    if np.any(n < 0) or np.any(k < 0) or np.any(k > n):
        raise EmpiricalGameError("binomial counts need 0 <= successes <= trials")
    return k, n


def wilson_interval(successes: Any, trials: Any, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Return the Wilson score interval ``(low, high)`` of ``successes / trials`` at ``level``.

    Inputs broadcast; scalars give numpy scalars, arrays give arrays of their broadcast shape.
    """
    z = float(stats.norm.ppf(0.5 + check_level(level) / 2.0))
    k, n = _counts(successes, trials)
    safe = np.where(n > 0, n, 1.0)
    p = k / safe
    denominator = 1.0 + z * z / safe
    center = (p + z * z / (2.0 * safe)) / denominator
    half = z * np.sqrt(p * (1.0 - p) / safe + z * z / (4.0 * safe * safe)) / denominator
    low = np.where(k > 0, np.clip(center - half, 0.0, 1.0), 0.0)  # exact 0 / 1 at the edges, not 1 - 1e-16
    high = np.where(k < n, np.clip(center + half, 0.0, 1.0), 1.0)
    low, high = np.where(n > 0, low, np.nan), np.where(n > 0, high, np.nan)
    return low[()], high[()]


def jeffreys_interval(successes: Any, trials: Any, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Return the Jeffreys interval ``(low, high)``: quantiles of ``Beta(k + 1/2, n - k + 1/2)``."""
    alpha = 1.0 - check_level(level)
    k, n = _counts(successes, trials)
    a, b = k + 0.5, n - k + 0.5
    low = np.where(k > 0, stats.beta.ppf(alpha / 2.0, a, b), 0.0)
    high = np.where(k < n, stats.beta.ppf(1.0 - alpha / 2.0, a, b), 1.0)
    return np.where(n > 0, low, np.nan)[()], np.where(n > 0, high, np.nan)[()]


def binomial_interval(successes: Any, trials: Any, level: float = 0.95,
                      method: str = "wilson") -> tuple[np.ndarray, np.ndarray]:
    """Return the ``method`` ("wilson" or "jeffreys") interval of ``successes / trials`` at ``level``."""
    if method == "wilson":
        return wilson_interval(successes, trials, level)
    if method == "jeffreys":
        return jeffreys_interval(successes, trials, level)
    raise EmpiricalGameError(f"unknown interval method {method!r}; known: {', '.join(INTERVAL_METHODS)}")


def matchup_intervals(game: EmpiricalGame, level: float = 0.95, method: str = "wilson") -> pd.DataFrame:
    """One row per evaluated matchup of ``game`` and quantity: the rate with its binomial interval.

    Columns: the two role names, ``episodes``, ``quantity`` (``win_rate.<role>`` for each role with wins,
    then each outcome name), ``count``, ``rate``, ``low``, ``high``, ``level``, ``method``.
    """
    check_level(level)
    row_role, col_role = game.roles
    rows, cols = game.names(row_role), game.names(col_role)
    quantities: list[tuple[str, np.ndarray]] = []
    episodes = None
    for role in game.roles:
        if game.scheme.wins_for(role):
            wins, episodes = game.win_count_array(role)
            quantities.append((f"win_rate.{role}", wins if role == row_role else wins.T))
            episodes = episodes if role == row_role else episodes.T
    if game.scheme.outcomes:
        counts, episodes = game.outcome_count_array()
        quantities += [(name, counts[..., k]) for k, name in enumerate(game.scheme.outcomes)]
    if episodes is None:
        raise EmpiricalGameError("this game counts no outcomes (payoff-only scheme): no intervals")
    evaluated = np.argwhere(episodes > 0)
    frames = []
    for quantity, counts in quantities:
        k, n = counts[evaluated[:, 0], evaluated[:, 1]], episodes[evaluated[:, 0], evaluated[:, 1]]
        low, high = binomial_interval(k, n, level, method)
        frames.append(pd.DataFrame({
            row_role: [rows[i] for i in evaluated[:, 0]], col_role: [cols[j] for j in evaluated[:, 1]],
            "episodes": n.astype(np.int64), "quantity": quantity, "count": k.astype(np.int64),
            "rate": k / n, "low": low, "high": high}))
    frame = pd.concat(frames, ignore_index=True)
    return frame.assign(level=float(level), method=method)
