"""Iterative meta-solvers on two-player matrix games: projected replicator dynamics and regret matching.

Both work on a bimatrix ``(row_payoffs, col_payoffs)`` of shape ``(n, m)`` (each player's own utility,
``col_payoffs = -row_payoffs`` when omitted: zero-sum) and return the two players' average strategies.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.meta_solvers._validation import as_payoff_matrix, check_in_range

__all__ = ["projected_replicator_dynamics", "regret_matching"]


def _bimatrix(row_payoffs: Any, col_payoffs: Any | None) -> tuple[np.ndarray, np.ndarray]:
    """Validate a bimatrix game; the column payoffs default to the zero-sum negation."""
    A = as_payoff_matrix(row_payoffs, "row payoffs")
    B = -A if col_payoffs is None else as_payoff_matrix(col_payoffs, "column payoffs")
    if B.shape != A.shape:
        raise ValueError(f"row payoffs {A.shape} and column payoffs {B.shape} differ in shape")
    return A, B


def _project(strategy: np.ndarray, floor: float) -> np.ndarray:
    """Project onto the simplex with every probability at least ``floor`` (clip, then renormalize)."""
    clipped = np.maximum(strategy, floor)
    return clipped / clipped.sum()


def projected_replicator_dynamics(row_payoffs: Any, col_payoffs: Any | None = None, *,
                                  iterations: int = 20_000, dt: float = 1e-2, gamma: float = 1e-6,
                                  average_last: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Return average strategies of projected replicator dynamics (Lanctot et al. 2017, PSRO's PRD).

    Each step moves ``x += dt * x * (A y - x.A y)`` (likewise ``y``), then projects onto the simplex with
    every probability at least ``gamma / n``. The returned strategies average the last ``average_last``
    iterates (all of them when None), which is what converges on cyclic games such as RPS.
    """
    A, B = _bimatrix(row_payoffs, col_payoffs)
    check_in_range("iterations", iterations, 1, integer=True)
    check_in_range("dt", dt, 0.0, low_open=True)
    check_in_range("gamma", gamma, 0.0, 1.0)
    if average_last is not None:
        check_in_range("average_last", average_last, 1, iterations, integer=True)
    rows, cols = A.shape
    x = np.full(rows, 1.0 / rows)
    y = np.full(cols, 1.0 / cols)
    window = iterations if average_last is None else average_last
    x_sum = np.zeros(rows)
    y_sum = np.zeros(cols)
    for step in range(iterations):
        row_fitness = A @ y
        col_fitness = x @ B
        x_next = _project(x + dt * x * (row_fitness - x @ row_fitness), gamma / rows)
        y = _project(y + dt * y * (col_fitness - col_fitness @ y), gamma / cols)
        x = x_next
        if step >= iterations - window:
            x_sum += x
            y_sum += y
    return x_sum / x_sum.sum(), y_sum / y_sum.sum()


def regret_matching(row_payoffs: Any, col_payoffs: Any | None = None, *, iterations: int = 20_000,
                    plus: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Return the average strategies of simultaneous regret matching (Hart and Mas-Colell 2000).

    Each player plays in proportion to its positive cumulative regrets (uniform when none is positive).
    ``plus=True`` is regret matching+ (regrets floored at 0, iterates weighted linearly), which converges
    much faster on zero-sum games; its average still converges to a Nash equilibrium there.
    """
    A, B = _bimatrix(row_payoffs, col_payoffs)
    check_in_range("iterations", iterations, 1, integer=True)
    rows, cols = A.shape
    row_regret = np.zeros(rows)
    col_regret = np.zeros(cols)
    x_sum = np.zeros(rows)
    y_sum = np.zeros(cols)
    for step in range(1, iterations + 1):
        x = _regret_strategy(row_regret)
        y = _regret_strategy(col_regret)
        weight = float(step) if plus else 1.0
        x_sum += weight * x
        y_sum += weight * y
        row_values = A @ y
        col_values = x @ B
        row_regret += row_values - x @ row_values
        col_regret += col_values - col_values @ y
        if plus:
            np.maximum(row_regret, 0.0, out=row_regret)
            np.maximum(col_regret, 0.0, out=col_regret)
    return x_sum / x_sum.sum(), y_sum / y_sum.sum()


def _regret_strategy(regret: np.ndarray) -> np.ndarray:
    """Play in proportion to positive regrets; uniform when none is positive."""
    positive = np.maximum(regret, 0.0)
    total = positive.sum()
    return positive / total if total > 0.0 else np.full(regret.size, 1.0 / regret.size)
