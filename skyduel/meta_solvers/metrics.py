"""How good a population or a meta-strategy is: NashConv, exploitability, relative population performance,
the paper's balanced score and a triangularity index of a generation-by-generation win-rate matrix."""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.meta_solvers._validation import MetaSolverError, as_payoff_matrix, check_probabilities
from skyduel.meta_solvers.estimate import Estimate, as_draws
from skyduel.meta_solvers.nash import nash_zero_sum

__all__ = [
    "balanced_score",
    "exploitability",
    "nash_conv",
    "relative_population_performance",
    "triangularity_index",
]


def nash_conv(row_payoffs: Any, row_strategy: Any, col_strategy: Any,
              col_payoffs: Any | None = None, samples: Any | None = None) -> Any:
    """Return NashConv: the sum over both players of what a best response gains over the profile.

    ``row_payoffs``/``col_payoffs`` are each player's utility (``col_payoffs = -row_payoffs`` when omitted,
    zero-sum); then NashConv is ``max_i (A y)_i - min_j (x A)_j``. It is 0 exactly at a Nash equilibrium.
    With ``samples`` (zero-sum row-payoff draws ``(draws, n, m)``) the result is an ``Estimate`` of the
    profile's NashConv: the point value and its 95% percentile interval over the draws.
    """
    A = as_payoff_matrix(row_payoffs, "row payoffs")
    B = -A if col_payoffs is None else as_payoff_matrix(col_payoffs, "column payoffs")
    x = check_probabilities(row_strategy, A.shape[0], "row strategy")
    y = check_probabilities(col_strategy, A.shape[1], "column strategy")
    row_gain = float(np.max(A @ y) - x @ A @ y)
    col_gain = float(np.max(x @ B) - x @ B @ y)
    point = max(row_gain, 0.0) + max(col_gain, 0.0)
    if samples is None:
        return point
    if col_payoffs is not None:
        raise MetaSolverError("nash_conv samples are zero-sum row-payoff draws; omit col_payoffs")
    draws = as_draws(samples, A.shape, "payoff samples")
    against_y, against_x = draws @ y, np.einsum("i,sij->sj", x, draws)
    profile_value = against_y @ x
    gains = (np.maximum(against_y.max(axis=1) - profile_value, 0.0)
             + np.maximum(profile_value - against_x.min(axis=1), 0.0))
    return Estimate.from_draws(point, gains)


def exploitability(row_payoffs: Any, row_strategy: Any, col_strategy: Any,
                   col_payoffs: Any | None = None) -> float:
    """Return exploitability, NashConv divided by the number of players (OpenSpiel's convention)."""
    return nash_conv(row_payoffs, row_strategy, col_strategy, col_payoffs) / 2.0


def relative_population_performance(payoffs: Any, samples: Any | None = None) -> Any:
    """Return the relative population performance of population P over Q (Balduzzi et al. 2019, def. 3).

    ``payoffs[i, j]`` is P's member ``i``'s utility against Q's member ``j``; the result is the value
    ``p^T A q`` of that zero-sum game at a Nash equilibrium ``(p, q)``: positive when P beats Q as a whole.
    With ``samples`` (payoff draws ``(draws, n, m)``) the result is an ``Estimate`` (95% interval).
    """
    if samples is None:
        _, _, value = nash_zero_sum(payoffs)
        return value
    _, _, value = nash_zero_sum(payoffs, samples=samples)
    return value


def balanced_score(pursuer_score: Any, evader_score: Any, samples: Any | None = None) -> Any:
    """Return the paper's balanced score: the (per-seed) minimum of the pursuer and evader scores.

    With ``samples = (pursuer draws, evader draws)``, each shaped ``(draws, *score shape)``, the result is
    an ``Estimate`` of the minimum with its 95% percentile interval.
    """
    pursuer = np.asarray(pursuer_score, dtype=np.float64)
    evader = np.asarray(evader_score, dtype=np.float64)
    if pursuer.shape != evader.shape:
        raise MetaSolverError(f"pursuer scores {pursuer.shape} and evader scores {evader.shape} "
                              "differ in shape")
    result = np.minimum(pursuer, evader)
    point = float(result) if result.ndim == 0 else result
    if samples is None:
        return point
    if not isinstance(samples, tuple | list) or len(samples) != 2:
        raise MetaSolverError("balanced_score samples must be a pair (pursuer draws, evader draws)")
    pursuer_draws = as_draws(samples[0], pursuer.shape, "pursuer score samples")
    evader_draws = as_draws(samples[1], evader.shape, "evader score samples")
    if pursuer_draws.shape[0] != evader_draws.shape[0]:
        raise MetaSolverError("pursuer and evader score samples have different numbers of draws")
    return Estimate.from_draws(point, np.minimum(pursuer_draws, evader_draws))


def triangularity_index(win_rates: Any, samples: Any | None = None) -> Any:
    """Return how often the later generation wins in a generation-by-generation pursuer win-rate matrix.

    ``win_rates[i, j]`` is the win rate of pursuer generation ``i`` against evader generation ``j``. Over
    every cell off the diagonal the later side should win: the pursuer (``w > 0.5``) below it, the evader
    (``w < 0.5``) above it. The index is the fraction of such cells (ties ``w = 0.5`` count half; missing
    cells are skipped): 1 is a perfect triangular pattern, about 0.5 no pattern, 0 the reverse. With
    ``samples`` (win-rate draws ``(draws, n, n)``) the result is an ``Estimate`` (95% interval).
    """
    W = np.asarray(win_rates, dtype=np.float64)
    if W.ndim != 2 or W.shape[0] != W.shape[1] or W.shape[0] < 2:
        raise MetaSolverError(f"triangularity needs a square generation matrix of size >= 2, got {W.shape}")
    cells = (_later(W.shape[0]) != 0) & np.isfinite(W)
    if not cells.any():
        raise MetaSolverError("triangularity: every off-diagonal win rate is missing (NaN)")
    point = float(_triangular_scores(W[None], cells)[0])
    if samples is None:
        return point
    draws = np.asarray(samples, dtype=np.float64)
    if draws.ndim != 3 or draws.shape[1:] != W.shape or draws.shape[0] < 2:
        raise MetaSolverError(f"triangularity samples must have shape (draws, {W.shape[0]}, {W.shape[1]}), "
                              f"got {draws.shape}")
    return Estimate.from_draws(point, _triangular_scores(draws, cells))


def _later(size: int) -> np.ndarray:
    """Signed generation difference: > 0 where the pursuer generation is the later one."""
    return np.subtract.outer(np.arange(size), np.arange(size))


def _triangular_scores(draws: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """The triangularity index of every ``(n, n)`` matrix of ``draws`` over the boolean ``cells``."""
    margin = np.sign(_later(draws.shape[1]))[None] * (draws - 0.5)
    scores = np.where(margin > 0, 1.0, np.where(margin < 0, 0.0, 0.5))
    return scores[:, cells].mean(axis=1)
