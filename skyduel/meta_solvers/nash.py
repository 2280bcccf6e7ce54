"""Two-player zero-sum Nash equilibria by linear programming (scipy ``linprog`` with HiGHS)."""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linprog

from skyduel.meta_solvers._validation import MetaSolverError, as_payoff_matrix

__all__ = ["maximin_strategy", "nash_zero_sum"]

# HiGHS tolerances tighter than its 1e-7 defaults, so that NashConv of the result is ~1e-9 or below.
_HIGHS_OPTIONS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


def maximin_strategy(payoffs: Any) -> tuple[np.ndarray, float]:
    """Return the row player's maximin mixed strategy of ``payoffs`` (row utility) and the game value."""
    A = as_payoff_matrix(payoffs)
    rows, cols = A.shape
    # Variables z = [x (rows), v]; maximize v  s.t.  v - (A^T x)_j <= 0 for every column j, sum x = 1, x >= 0.
    cost = np.zeros(rows + 1)
    cost[-1] = -1.0
    upper = np.hstack([-A.T, np.ones((cols, 1))])
    equality = np.hstack([np.ones((1, rows)), np.zeros((1, 1))])
    bounds = [(0.0, None)] * rows + [(None, None)]
    result = linprog(cost, A_ub=upper, b_ub=np.zeros(cols), A_eq=equality, b_eq=[1.0], bounds=bounds,
                     method="highs", options=_HIGHS_OPTIONS)
    if result.status != 0:  # pragma: no cover - a finite matrix game always has a solution
        raise MetaSolverError(f"linear program for the zero-sum Nash equilibrium failed: {result.message}")
    strategy = np.clip(result.x[:rows], 0.0, None)
    strategy /= strategy.sum()
    return strategy, float(result.x[-1])


def nash_zero_sum(payoffs: Any, samples: Any | None = None) -> Any:
    """Return ``(x, y, value)``: a Nash equilibrium of the zero-sum game with row utility ``payoffs``.

    ``x`` maximizes the row player's worst case, ``y`` minimizes the row player's best case; ``value`` is
    ``x @ A @ y`` (the two LP optima agree to solver tolerance). With ``samples`` (payoff draws shaped
    ``(draws, n, m)``) each of the three is an ``Estimate``: the LP solution of ``payoffs`` with the 95%
    percentile interval over the draws, each draw solved by ``nash_zero_sum_batch`` (value within 1e-3).
    """
    A = as_payoff_matrix(payoffs)
    x, _ = maximin_strategy(A)
    y, _ = maximin_strategy(-A.T)
    value = float(x @ A @ y)
    if samples is None:
        return x, y, value
    from skyduel.meta_solvers.estimate import Estimate, as_draws, nash_zero_sum_batch

    xs, ys, values, _ = nash_zero_sum_batch(as_draws(samples, A.shape, "payoff samples"))
    return Estimate.from_draws(x, xs), Estimate.from_draws(y, ys), Estimate.from_draws(value, values)
