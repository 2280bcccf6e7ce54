"""A meta-solver's view of part of an empirical game: some members of one role against some opponents.

The PSRO loop solves each role's mixture on the table of that role's trainees (all of its population, or
only its newest member for solvers that read nothing else) against the opponents it trains against.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.meta_solvers import MetaSolver

__all__ = ["SubGame", "reads_newest_row"]


class SubGame:
    """The ``MetaGame`` of some trainee members (rows of ``role``) against some opponents."""

    def __init__(self, empirical: EmpiricalGame, role: str, trainees: Sequence[str],
                 opponents: Sequence[str]) -> None:
        """Copy the ``trainees`` x ``opponents`` block of ``empirical``'s tables."""
        self._roles = (role, empirical.other(role))
        own = {name: index for index, name in enumerate(empirical.names(role))}
        theirs = {name: index for index, name in enumerate(empirical.names(self._roles[1]))}
        rows, cols = [own[name] for name in trainees], [theirs[name] for name in opponents]
        self._win = empirical.win_rate_array(role)[np.ix_(rows, cols)]
        self._payoff = empirical.payoff_array(role)[np.ix_(rows, cols)]

    @property
    def roles(self) -> tuple[str, str]:
        """The trainee role first."""
        return self._roles

    def population_size(self, role: str) -> int:
        """Trainees for the trainee role, opponents for the other."""
        return self._win.shape[0] if role == self._roles[0] else self._win.shape[1]

    def win_rate_array(self, role: str) -> np.ndarray:
        """``role``'s win rates, shaped (its members here, the other role's members here)."""
        return self._win if role == self._roles[0] else 1.0 - self._win.T

    def payoff_array(self, role: str) -> np.ndarray:
        """``role``'s mean payoff (zero-sum), same shape as ``win_rate_array(role)``."""
        return self._payoff if role == self._roles[0] else -self._payoff.T


def reads_newest_row(meta_solver: MetaSolver) -> bool:
    """True when ``meta_solver`` reads only the newest member's row (Hedge, uniform, latest)."""
    return bool(getattr(meta_solver, "reads_newest_row", False))
