"""alpha-Rank (Omidshafiei et al. 2019): the stationary distribution of an evolutionary Markov chain.

Two flavours: ``alpharank_single_population`` for a symmetric game (one population of size ``m``, fitness
against the population state, the paper's single-population model) and ``alpharank_two_population`` for
an asymmetric two-player game (one population per player; a mutant's fitness is its payoff against the
other population's resident strategy). Both use the Fermi fixation probabilities with selection
intensity ``alpha``; larger ``alpha`` approaches the paper's infinite-alpha ranking.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.meta_solvers._validation import MetaSolverError, as_payoff_matrix, check_in_range

__all__ = ["alpharank_single_population", "alpharank_two_population", "fixation_probability"]


def fixation_probability(fitness_gain: Any, alpha: float, population_size: int) -> np.ndarray:
    """Return ``(1 - exp(-a d)) / (1 - exp(-m a d))`` for mutant-minus-resident fitness ``d`` (1/m at d = 0).

    Computed in a stable form for large ``|alpha * d|`` (no overflow, tiny values instead of 0/0).
    """
    x = alpha * np.asarray(fitness_gain, dtype=np.float64)
    m = float(population_size)
    result = np.full(x.shape, 1.0 / m)
    positive = x > 1e-12
    negative = x < -1e-12
    result[positive] = np.expm1(-x[positive]) / np.expm1(-m * x[positive])
    y = -x[negative]  # > 0: rho = expm1(y) / expm1(m y), evaluated in log space
    result[negative] = np.exp(_log_expm1(y) - _log_expm1(m * y))
    return result


def _log_expm1(y: np.ndarray) -> np.ndarray:
    """Return ``log(exp(y) - 1)`` for ``y > 0`` without overflow."""
    return y + np.log(-np.expm1(-y))


def _stationary(transitions: np.ndarray) -> np.ndarray:
    """Return the stationary distribution ``pi`` of a row-stochastic matrix (``pi P = pi``, sum 1)."""
    size = transitions.shape[0]
    system = transitions.T - np.eye(size)
    system[-1, :] = 1.0
    rhs = np.zeros(size)
    rhs[-1] = 1.0
    try:
        pi = np.linalg.solve(system, rhs)
    except np.linalg.LinAlgError:
        pi = np.linalg.lstsq(system, rhs, rcond=None)[0]
    pi = np.clip(pi, 0.0, None)
    return pi / pi.sum()


def _check_parameters(alpha: float, population_size: int) -> None:
    """Validate alpha-rank's two parameters."""
    check_in_range("alpha", alpha, 0.0)
    check_in_range("population_size", population_size, 2, integer=True)


def alpharank_single_population(payoffs: Any, *, alpha: float = 10.0,
                                population_size: int = 50) -> np.ndarray:
    """Return alpha-Rank's stationary distribution over the strategies of a symmetric game.

    ``payoffs[s, t]`` is the utility of strategy ``s`` against ``t``. Transitions follow the finite-
    population Moran process with Fermi selection (Omidshafiei et al. 2019, eq. 4-6).
    """
    A = as_payoff_matrix(payoffs)
    if A.shape[0] != A.shape[1]:
        raise MetaSolverError(f"a single-population game needs a square payoff matrix, got {A.shape}")
    _check_parameters(alpha, population_size)
    n, m = A.shape[0], int(population_size)
    if n == 1:
        return np.ones(1)
    k = np.arange(1, m)  # number of mutants
    transitions = np.zeros((n, n))
    for resident in range(n):
        for mutant in range(n):
            if mutant == resident:
                continue
            mutant_fitness = ((k - 1) * A[mutant, mutant] + (m - k) * A[mutant, resident]) / (m - 1)
            resident_fitness = (k * A[resident, mutant] + (m - k - 1) * A[resident, resident]) / (m - 1)
            log_terms = np.cumsum(-alpha * (mutant_fitness - resident_fitness))
            peak = max(0.0, float(log_terms.max()))
            rho = np.exp(-peak) / (np.exp(-peak) + np.exp(log_terms - peak).sum())
            transitions[resident, mutant] = rho / (n - 1)
        transitions[resident, resident] = 1.0 - transitions[resident].sum()
    return _stationary(transitions)


def alpharank_two_population(row_payoffs: Any, col_payoffs: Any | None = None, *, alpha: float = 10.0,
                             population_size: int = 50) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(row_marginal, col_marginal, joint)`` of alpha-Rank on a two-player game.

    ``row_payoffs`` and ``col_payoffs`` (shape ``(n, k)``, each player's own utility; ``-row_payoffs``
    when omitted) define the game; ``joint[i, j]`` is the stationary mass of the profile ``(i, j)``.
    """
    A = as_payoff_matrix(row_payoffs, "row payoffs")
    B = -A if col_payoffs is None else as_payoff_matrix(col_payoffs, "column payoffs")
    if A.shape != B.shape:
        raise MetaSolverError(f"row payoffs {A.shape} and column payoffs {B.shape} differ in shape")
    _check_parameters(alpha, population_size)
    rows, cols = A.shape
    mutations = (rows - 1) + (cols - 1)
    if mutations == 0:
        return np.ones(1), np.ones(1), np.ones((1, 1))
    eta = 1.0 / mutations
    size = rows * cols
    transitions = np.zeros((size, size))
    profile = np.arange(size).reshape(rows, cols)
    for i in range(rows):
        for j in range(cols):
            here = profile[i, j]
            row_gain = A[:, j] - A[i, j]  # a row mutant i' against the resident column strategy j
            row_rho = eta * fixation_probability(row_gain, alpha, population_size)
            row_rho[i] = 0.0
            transitions[here, profile[:, j]] += row_rho
            col_gain = B[i, :] - B[i, j]
            col_rho = eta * fixation_probability(col_gain, alpha, population_size)
            col_rho[j] = 0.0
            transitions[here, profile[i, :]] += col_rho
            transitions[here, here] = 1.0 - transitions[here].sum()
    joint = _stationary(transitions).reshape(rows, cols)
    return joint.sum(axis=1), joint.sum(axis=0), joint
