"""A two-player zero-sum matrix game for the PSRO loop, with exact payoffs and an exact best-response oracle.

Members are ``PureStrategy`` objects (an index into the matrix); a population's mixture is a mixed
strategy of the full game, so the loop's true NashConv is exact (``MatrixGame.nash_conv``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.executor import Executor
from skyduel.egta.members import EmpiricalGameError
from skyduel.meta_solvers import as_payoff_matrix, check_probabilities, nash_conv

__all__ = ["MatrixBestResponse", "MatrixGame", "PureStrategy", "biased_rps", "random_zero_sum", "rps"]


@dataclasses.dataclass(frozen=True)
class PureStrategy:
    """One pure strategy of a matrix game, as a population member."""

    name: str
    index: int


class MatrixGame:
    """A zero-sum matrix game, ``payoffs[i, j]`` = the row role's utility (the column role gets minus)."""

    def __init__(self, payoffs: Any, roles: Sequence[str] = ("row", "col"),
                 labels: Mapping[str, Sequence[str]] | None = None, name: str = "matrix") -> None:
        """Wrap a finite payoff matrix; ``labels`` name each role's strategies (default s0, s1, ...)."""
        self.payoffs = as_payoff_matrix(payoffs)
        self._roles = (str(roles[0]), str(roles[1]))
        self.name = name
        sizes = dict(zip(self._roles, self.payoffs.shape, strict=True))
        given = dict(labels or {})
        self.labels = {role: list(given.get(role, [f"s{i}" for i in range(sizes[role])]))
                       for role in self._roles}
        for role in self._roles:
            if len(self.labels[role]) != sizes[role]:
                raise EmpiricalGameError(f"{role} has {sizes[role]} strategies but "
                                         f"{len(self.labels[role])} labels")

    @property
    def roles(self) -> tuple[str, str]:
        """The two roles, row role first."""
        return self._roles

    def num_strategies(self, role: str) -> int:
        """Return the number of pure strategies of ``role``."""
        return self.payoffs.shape[self._roles.index(str(role))]

    def utility(self, role: str) -> np.ndarray:
        """Return ``role``'s utility matrix, shape (its strategies, opponent strategies)."""
        return self.payoffs if str(role) == self._roles[0] else -self.payoffs.T

    def new_empirical_game(self) -> EmpiricalGame:
        """Return an empty empirical game over this game's roles (payoffs recorded exactly, no outcomes)."""
        low, high = float(self.payoffs.min()), float(self.payoffs.max())
        if low == high:
            low, high = low - 1.0, high + 1.0
        return EmpiricalGame(roles=self._roles, scheme=None, payoff_bounds=(low, high))

    def strategy(self, role: str, index: int, generation: int = 0) -> PureStrategy:
        """Return pure strategy ``index`` of ``role`` as a member named after its label and generation."""
        return PureStrategy(f"{role}:{self.labels[str(role)][index]}@{generation}", int(index))

    def evaluate(self, empirical: EmpiricalGame, policies: Mapping[str, Any],
                 executor: Executor | None = None) -> None:
        """Record the exact payoff of every matchup that has no entry yet (one 'episode' each)."""
        for row, col, _ in empirical.missing(1):
            value = float(self.payoffs[policies[row].index, policies[col].index])
            empirical.record(row, col, episodes=1, payoff_sum=value, payoff_sq_sum=value * value)

    def mixed_strategy(self, role: str, members: Sequence[PureStrategy], probabilities: Any) -> np.ndarray:
        """Return the full-game mixed strategy of ``role`` that a mixture over ``members`` plays."""
        weights = check_probabilities(probabilities, len(members))
        mixed = np.zeros(self.num_strategies(role))
        np.add.at(mixed, [member.index for member in members], weights)
        return mixed

    def nash_conv(self, profile: Mapping[str, tuple[Sequence[PureStrategy], Any]]) -> float:
        """Return the exact NashConv in the full game of ``profile``: role -> (members, probabilities)."""
        row, col = self._roles
        x = self.mixed_strategy(row, *profile[row])
        y = self.mixed_strategy(col, *profile[col])
        return nash_conv(self.payoffs, x, y)

    def oracle(self) -> MatrixBestResponse:
        """Return the exact best-response oracle of this game."""
        return MatrixBestResponse(self)


class MatrixBestResponse:
    """Exact best response in a matrix game (ties go to the lowest strategy index)."""

    def __init__(self, game: MatrixGame) -> None:
        """Answer best responses in ``game``."""
        self.game = game

    def best_response(self, role: str, opponents: Sequence[Any], mixture: np.ndarray, *,
                      budget: int | None = None, warm_start: Any | None = None, seed: int = 0,
                      folder: Path | None = None, generation: int = 0) -> PureStrategy:
        """Return the pure strategy of ``role`` with the highest expected utility against the mixture."""
        other = self.game.roles[1] if str(role) == self.game.roles[0] else self.game.roles[0]
        opponent_mix = self.game.mixed_strategy(other, opponents, mixture)
        values = self.game.utility(role) @ opponent_mix
        best = int(np.flatnonzero(values >= values.max() - 1e-12)[0])
        return self.game.strategy(role, best, generation)


def rps() -> MatrixGame:
    """Return rock-paper-scissors."""
    labels = ["rock", "paper", "scissors"]
    payoffs = np.array([[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]])
    return MatrixGame(payoffs, labels={"row": labels, "col": labels}, name="rps")


def biased_rps() -> MatrixGame:
    """Return the biased rock-paper-scissors of the PSRO literature (Nash (1/16, 10/16, 5/16))."""
    labels = ["rock", "paper", "scissors"]
    payoffs = np.array([[0.0, -0.5, 1.0], [0.5, 0.0, -0.1], [-1.0, 0.1, 0.0]])
    return MatrixGame(payoffs, labels={"row": labels, "col": labels}, name="biased_rps")


def random_zero_sum(size: int, seed: int = 0) -> MatrixGame:
    """Return a ``size`` x ``size`` zero-sum game with standard normal payoffs (seeded)."""
    payoffs = np.random.default_rng(seed).normal(size=(size, size))
    return MatrixGame(payoffs, name=f"random{size}_seed{seed}")
