"""Two-player zero-sum Nash equilibria by linear programming (scipy ``linprog`` with HiGHS), and the
maximum-entropy mixture among those within a tolerance of the maximin value (scipy ``minimize``)."""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linprog, minimize
from scipy.special import logsumexp, softmax

from skyduel.meta_solvers._validation import MetaSolverError, as_payoff_matrix, check_in_range

__all__ = ["max_entropy_maximin", "maximin_strategy", "nash_zero_sum"]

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


def max_entropy_maximin(payoffs: Any, tolerance: float) -> tuple[np.ndarray, float]:
    """Return the row player's mixture of largest entropy among those whose worst case over the columns is
    at least the maximin value minus ``tolerance`` (> 0), and that worst case.

    The maximin linear program returns a vertex: it drops every row whose worst case is a little below the
    best, however well the row does against the other columns. When the payoffs are estimates (win rates
    over a few hundred games), a worst case is only known up to their noise, and the least committed mixture
    within ``tolerance`` of it spreads over every row that the tolerance allows (in the spirit of the
    maximum-entropy Nash of Balduzzi, Tuyls, Perolat and Graepel, "Re-evaluating Evaluation", NeurIPS
    2018). The problem is strictly concave with linear constraints, so the mixture is unique. It is solved
    in the dual, where x is ``softmax(A @ lam)`` for multipliers ``lam >= 0`` of the columns' constraints
    (L-BFGS-B; the maximin strategy meets every constraint with ``tolerance`` to spare, so the dual optimum
    is finite), then moved towards the maximin strategy as far as the solver's residual needs to meet the
    constraints exactly; a residual above ``1e-6`` is an error, not a repair."""
    A = as_payoff_matrix(payoffs)
    check_in_range("tolerance", tolerance, 0.0, low_open=True)
    maximin, value = maximin_strategy(A)
    floor = value - float(tolerance)

    def dual(multipliers: np.ndarray) -> tuple[float, np.ndarray]:
        """The dual objective logsumexp(A lam) - floor * sum(lam) and its gradient."""
        logits = A @ multipliers
        return float(logsumexp(logits) - floor * multipliers.sum()), A.T @ softmax(logits) - floor

    result = minimize(dual, np.zeros(A.shape[1]), jac=True, method="L-BFGS-B",
                      bounds=[(0.0, None)] * A.shape[1],
                      options={"maxiter": 20_000, "maxfun": 40_000, "ftol": 0.0, "gtol": 1e-12})
    mixture = softmax(A @ result.x)
    short = floor - mixture @ A
    if short.max() > 1e-6:  # pragma: no cover - a finite game with tolerance > 0 has a finite dual optimum
        raise MetaSolverError(f"maximum-entropy maximin: the solver stopped {short.max():.2g} short of a "
                              f"constraint ({result.message})")
    if short.max() > 0.0:  # the least step towards the maximin strategy, which has room in every column
        room = maximin @ A - mixture @ A
        step = float(np.max(np.where(short > 0.0, short / np.maximum(room, 1e-300), 0.0)))
        mixture = (1.0 - min(step, 1.0)) * mixture + min(step, 1.0) * maximin
    mixture = np.clip(mixture, 0.0, None)
    mixture /= mixture.sum()
    return mixture, float(np.min(mixture @ A))
