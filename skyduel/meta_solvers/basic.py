"""The sampling rules of the paper: uniform (AMSPB), latest (AMSDRL) and Hedge (AMSPBH, eq. (sampling))."""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.meta_solvers._validation import MetaSolverError, check_in_range

__all__ = ["hedge", "latest", "uniform"]


def uniform(size: int) -> np.ndarray:
    """Return the uniform distribution over ``size`` opponents (fictitious-play-style AMSPB)."""
    _check_size(size)
    return np.full(size, 1.0 / size)


def latest(size: int) -> np.ndarray:
    """Return all mass on the newest of ``size`` opponents (AMSDRL's single latest opponent)."""
    _check_size(size)
    probabilities = np.zeros(size)
    probabilities[-1] = 1.0
    return probabilities


def hedge(win_rates: Any, gamma: float, eta: float, samples: Any | None = None) -> Any:
    """Return the paper's Hedge sampling distribution, eq. (sampling), from win rates ``w_j`` in [0, 1].

    ``p_j = gamma / N + (1 - gamma) * c_j**eta / sum_l c_l**eta`` with challenge scores ``c_j = 1 - w_j``;
    when every ``c_j`` is 0 the normalized challenge term is uniform. ``eta = 0`` gives the uniform
    distribution (``0**0 = 1``), the AMSPB special case the paper names. With ``samples`` (win-rate draws
    shaped ``(draws, N)``) the result is an ``Estimate``: the point mixture and a 95% percentile interval
    per opponent (``Estimate.from_draws(est.point, est.draws, level)`` gives other levels).
    """
    check_in_range("gamma", gamma, 0.0, 1.0)
    check_in_range("eta", eta, 0.0)
    rates = np.asarray(win_rates, dtype=np.float64)
    if rates.ndim != 1 or rates.size == 0:
        raise MetaSolverError(f"hedge needs a non-empty 1-D vector of win rates, got shape {rates.shape}")
    _check_rates(rates, "win rates")
    point = _hedge_rows(rates[None, :], gamma, eta)[0]
    if samples is None:
        return point
    from skyduel.meta_solvers.estimate import Estimate, as_draws

    draws = np.clip(as_draws(samples, rates.shape, "hedge samples"), 0.0, 1.0)
    return Estimate.from_draws(point, _hedge_rows(draws, gamma, eta))


def _check_rates(rates: np.ndarray, name: str) -> None:
    """Raise unless every win rate is present and in [0, 1]."""
    if not np.all(np.isfinite(rates)):
        missing = np.flatnonzero(~np.isfinite(rates)).tolist()
        raise MetaSolverError(f"hedge: {name} at opponent positions {missing} are missing (NaN); "
                              "evaluate those matchups first")
    if np.any(rates < 0.0) or np.any(rates > 1.0):
        raise MetaSolverError(f"hedge: {name} must lie in [0, 1], got {rates.tolist()}")


def _hedge_rows(rates: np.ndarray, gamma: float, eta: float) -> np.ndarray:
    """Eq. (sampling) for every row of a ``(draws, N)`` win-rate array at once."""
    size = rates.shape[1]
    challenge = 1.0 - rates
    if eta == 0.0:
        concentrated = np.full(rates.shape, 1.0 / size)
    else:
        # Normalize c**eta in log space so large eta cannot underflow every weight to 0.
        with np.errstate(divide="ignore", invalid="ignore"):
            log_weights = eta * np.log(challenge)
            log_weights -= log_weights.max(axis=1, keepdims=True)
        weights = np.exp(np.nan_to_num(log_weights, nan=0.0, neginf=-np.inf))
        all_zero = np.all(challenge == 0.0, axis=1, keepdims=True)
        weights = np.where(all_zero, 1.0, weights)
        concentrated = weights / weights.sum(axis=1, keepdims=True)
    return gamma / size + (1.0 - gamma) * concentrated


def _check_size(size: int) -> None:
    """Raise unless ``size`` is a positive population size."""
    if isinstance(size, bool) or not isinstance(size, int | np.integer) or size < 1:
        raise MetaSolverError(f"the opponent population must have at least one member, got size {size!r}")
