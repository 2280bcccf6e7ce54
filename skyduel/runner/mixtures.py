"""Turning the measured win rates of the current policy into an opponent mixture (paper, eq. 2).

Row-based meta-solvers (``uniform``, ``latest``, ``hedge``) need only the current policy's win rates
against each opponent. Matrix meta-solvers (``nash``, ``prd``, ``rm``, ``alpharank``) need the payoff
matrix of the restricted game and come from the registry in ``skyduel.meta_solvers``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.errors import UnknownNameError

__all__ = ["ROW_SOLVERS", "hedge_probabilities", "solve_mixture"]

ROW_SOLVERS = ("uniform", "latest", "hedge")
"""Meta-solvers that need only the current policy's row of win rates."""


def hedge_probabilities(win_rates: np.ndarray, gamma: float, eta: float) -> np.ndarray:
    """Eq. 2: p_j = gamma/N + (1-gamma) c_j^eta / sum c^eta with c_j = 1 - w_j (uniform if all c are 0)."""
    win_rates = np.asarray(win_rates, dtype=np.float64)
    count = win_rates.size
    challenge = np.clip(1.0 - win_rates, 0.0, 1.0)
    powered = np.where(challenge > 0.0, challenge ** eta, 0.0) if eta > 0 else np.ones(count)
    total = powered.sum()
    focused = powered / total if total > 0 else np.full(count, 1.0 / count)
    return gamma / count + (1.0 - gamma) * focused


def _registry_solver(name: str, params: dict[str, Any]) -> Any:
    """Return the registry's solver ``name`` (needs ``skyduel.meta_solvers.get``)."""
    from skyduel import meta_solvers

    getter = getattr(meta_solvers, "get", None)
    if getter is None:
        raise UnknownNameError(f"meta-solver {name!r} needs skyduel.meta_solvers.get, which is not available")
    return getter(name, **params)


def solve_mixture(name: str, params: dict[str, Any], win_rates: np.ndarray,
                  payoff: np.ndarray | None = None) -> np.ndarray:
    """Return the opponent mixture for meta-solver ``name``.

    ``win_rates`` (N,) are the current policy's win rates against the N opponents (in population order,
    newest last). ``payoff`` (M, N) is the trainee population's win-rate matrix against the opponents,
    needed by the matrix meta-solvers; its last row is the current policy.
    """
    count = len(win_rates)
    if count == 0:
        raise ValueError("cannot form a mixture over an empty population")
    if name == "uniform":
        return np.full(count, 1.0 / count)
    if name == "latest":
        probabilities = np.zeros(count)
        probabilities[-1] = 1.0
        return probabilities
    if name == "hedge":
        return hedge_probabilities(win_rates, float(params.get("gamma", 0.7)), float(params.get("eta", 2.0)))
    if payoff is None:
        raise ValueError(f"meta-solver {name!r} needs the payoff matrix")
    solver = _registry_solver(name, params)
    # The registry's plain functions take the row player's payoff matrix and return the column mixture
    # the row player faces: the trainee's opponents mix against the trainee population.
    probabilities = np.asarray(solver(payoff), dtype=np.float64).reshape(-1)
    if probabilities.size != count:
        raise ValueError(f"meta-solver {name!r} returned {probabilities.size} probabilities for {count} "
                         "opponents")
    probabilities = np.clip(probabilities, 0.0, None)
    return probabilities / probabilities.sum()
