"""How good a population or a meta-strategy is: NashConv, exploitability, relative population performance,
the paper's balanced score and a triangularity index of a generation-by-generation win-rate matrix."""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.meta_solvers._validation import MetaSolverError, as_payoff_matrix, check_probabilities
from skyduel.meta_solvers.nash import nash_zero_sum

__all__ = [
    "balanced_score",
    "exploitability",
    "nash_conv",
    "relative_population_performance",
    "triangularity_index",
]


def nash_conv(row_payoffs: Any, row_strategy: Any, col_strategy: Any,
              col_payoffs: Any | None = None) -> float:
    """Return NashConv: the sum over both players of what a best response gains over the profile.

    ``row_payoffs``/``col_payoffs`` are each player's utility (``col_payoffs = -row_payoffs`` when omitted,
    zero-sum); then NashConv is ``max_i (A y)_i - min_j (x A)_j``. It is 0 exactly at a Nash equilibrium.
    """
    A = as_payoff_matrix(row_payoffs, "row payoffs")
    B = -A if col_payoffs is None else as_payoff_matrix(col_payoffs, "column payoffs")
    x = check_probabilities(row_strategy, A.shape[0], "row strategy")
    y = check_probabilities(col_strategy, A.shape[1], "column strategy")
    row_gain = float(np.max(A @ y) - x @ A @ y)
    col_gain = float(np.max(x @ B) - x @ B @ y)
    return max(row_gain, 0.0) + max(col_gain, 0.0)


def exploitability(row_payoffs: Any, row_strategy: Any, col_strategy: Any,
                   col_payoffs: Any | None = None) -> float:
    """Return exploitability, NashConv divided by the number of players (OpenSpiel's convention)."""
    return nash_conv(row_payoffs, row_strategy, col_strategy, col_payoffs) / 2.0


def relative_population_performance(payoffs: Any) -> float:
    """Return the relative population performance of population P over Q (Balduzzi et al. 2019, def. 3).

    ``payoffs[i, j]`` is P's member ``i``'s utility against Q's member ``j``; the result is the value
    ``p^T A q`` of that zero-sum game at a Nash equilibrium ``(p, q)``: positive when P beats Q as a whole.
    """
    _, _, value = nash_zero_sum(payoffs)
    return value


def balanced_score(pursuer_score: Any, evader_score: Any) -> Any:
    """Return the paper's balanced score: the (per-seed) minimum of the pursuer and evader scores."""
    pursuer = np.asarray(pursuer_score, dtype=np.float64)
    evader = np.asarray(evader_score, dtype=np.float64)
    if pursuer.shape != evader.shape:
        raise MetaSolverError(f"pursuer scores {pursuer.shape} and evader scores {evader.shape} "
                              "differ in shape")
    result = np.minimum(pursuer, evader)
    return float(result) if result.ndim == 0 else result


def triangularity_index(win_rates: Any) -> float:
    """Return how often the later generation wins in a generation-by-generation pursuer win-rate matrix.

    ``win_rates[i, j]`` is the win rate of pursuer generation ``i`` against evader generation ``j``. Over
    every cell off the diagonal the later side should win: the pursuer (``w > 0.5``) below it, the evader
    (``w < 0.5``) above it. The index is the fraction of such cells (ties ``w = 0.5`` count half; missing
    cells are skipped): 1 is a perfect triangular pattern, about 0.5 no pattern, 0 the reverse.
    """
    W = np.asarray(win_rates, dtype=np.float64)
    if W.ndim != 2 or W.shape[0] != W.shape[1] or W.shape[0] < 2:
        raise MetaSolverError(f"triangularity needs a square generation matrix of size >= 2, got {W.shape}")
    later = np.subtract.outer(np.arange(W.shape[0]), np.arange(W.shape[1]))  # > 0: pursuer is later
    margin = np.sign(later) * (W - 0.5)
    cells = (later != 0) & np.isfinite(W)
    if not cells.any():
        raise MetaSolverError("triangularity: every off-diagonal win rate is missing (NaN)")
    scores = np.where(margin[cells] > 0, 1.0, np.where(margin[cells] < 0, 0.0, 0.5))
    return float(scores.mean())
