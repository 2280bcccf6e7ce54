"""Binomial confidence intervals of win rates and outcome shares from counts (Wilson and Jeffreys).

Both are vectorized over arrays of counts and use scipy's quantile functions (``scipy.stats.norm.ppf``,
``scipy.stats.beta.ppf``). Wilson (1927) inverts the normal score test; Jeffreys is the equal-tailed
interval of the ``Beta(k + 1/2, n - k + 1/2)`` posterior, with the usual boundary convention (lower bound 0
at ``k = 0``, upper bound 1 at ``k = n``) of Brown, Cai and DasGupta (2001), "Interval estimation for a
binomial proportion", Statistical Science 16(2). Where ``n = 0`` both bounds are NaN, never a fake [0, 1].
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import stats

from skyduel.egta.members import EmpiricalGameError

__all__ = ["INTERVAL_METHODS", "binomial_interval", "check_level", "jeffreys_interval", "wilson_interval"]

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
