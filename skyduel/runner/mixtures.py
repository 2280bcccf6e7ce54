"""Turning measured win rates into an opponent mixture with a registered meta-solver (paper, eq. 2).

The runner hands ``skyduel.meta_solvers`` a small two-population table (``TableGame``, the ``MetaGame``
protocol): the trainee role's population (current policy last) against the opponents. Row-based solvers
(``uniform``, ``latest``, ``hedge``) need only the current policy's row; matrix solvers (``nash``, ``prd``,
``rm``, ``alpharank``) read the whole table.
"""

from __future__ import annotations

import numpy as np

from skyduel.meta_solvers import MetaSolver
from skyduel.policy import Role, opposite

__all__ = ["ROW_SOLVERS", "TableGame", "solve_mixture"]

ROW_SOLVERS = ("uniform", "latest", "hedge")
"""Meta-solvers that need only the current policy's row of win rates."""


class TableGame:
    """``MetaGame`` over one win-rate table: ``trainee`` role members (rows) x opponents (columns)."""

    def __init__(self, trainee: Role, win_rates: np.ndarray) -> None:
        """``win_rates[i, j]``: win rate of trainee member i against opponent j."""
        self.trainee = Role(trainee)
        self.table = np.asarray(win_rates, dtype=np.float64)

    @property
    def roles(self) -> tuple[str, str]:
        """The trainee role first."""
        return self.trainee.value, opposite(self.trainee).value

    def population_size(self, role: str) -> int:
        """Rows for the trainee role, columns for the other."""
        return self.table.shape[0] if role == self.trainee.value else self.table.shape[1]

    def win_rate_array(self, role: str) -> np.ndarray:
        """``role``'s win rates, shaped (role members, other members)."""
        return self.table if role == self.trainee.value else 1.0 - self.table.T

    def payoff_array(self, role: str) -> np.ndarray:
        """Zero-sum payoff per episode: wins minus losses = 2 w - 1."""
        return 2.0 * self.win_rate_array(role) - 1.0


def solve_mixture(solver: MetaSolver, trainee: Role, win_rates: np.ndarray) -> np.ndarray:
    """Return the mixture over the opponents (columns) that the trainee role trains against.

    ``solver``: the run's meta-solver (``RunConfig.method.meta_solver``, already validated). ``win_rates``
    (M, N): the trainee population's win rates against the N opponents, current policy in the last row.
    """
    probabilities = np.asarray(solver(TableGame(trainee, win_rates), Role(trainee).value), dtype=np.float64)
    probabilities = np.clip(probabilities, 0.0, None)
    return probabilities / probabilities.sum()
