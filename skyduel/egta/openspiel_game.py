"""OpenSpiel two-player zero-sum games (e.g. Kuhn poker) for the PSRO loop: exact payoffs, exact best
responses and exact NashConv. Needs the ``openspiel`` extra (``open-spiel``); imported lazily.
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
from skyduel.meta_solvers import check_probabilities

__all__ = ["OpenSpielBestResponse", "OpenSpielGame", "OpenSpielPolicy", "openspiel_available"]


def openspiel_available() -> bool:
    """Return whether ``pyspiel`` (the ``openspiel`` extra) can be imported."""
    try:
        import pyspiel  # noqa: F401
    except ImportError:
        return False
    return True


def _require_openspiel() -> Any:
    """Import pyspiel or raise a message that names the extra to install."""
    try:
        import pyspiel
    except ImportError as error:
        raise EmpiricalGameError("OpenSpiel games need the 'openspiel' extra: "
                                 "pip install 'skyduel[openspiel]'") from error
    return pyspiel


@dataclasses.dataclass(frozen=True)
class OpenSpielPolicy:
    """A named OpenSpiel policy of one player (a ``TabularPolicy`` restricted to that player)."""

    name: str
    player: int
    policy: Any = dataclasses.field(compare=False, repr=False)


class OpenSpielGame:
    """A two-player zero-sum OpenSpiel game; roles are ``player0`` (row) and ``player1``."""

    def __init__(self, game_name: str = "kuhn_poker") -> None:
        """Load ``game_name`` and check that it is a two-player zero-sum game."""
        pyspiel = _require_openspiel()
        self.game = pyspiel.load_game(game_name)
        self.name = game_name
        if self.game.num_players() != 2 or self.game.get_type().utility != pyspiel.GameType.Utility.ZERO_SUM:
            raise EmpiricalGameError(f"{game_name} is not a two-player zero-sum game")
        self._roles = ("player0", "player1")
        self._bounds = (float(self.game.min_utility()), float(self.game.max_utility()))

    @property
    def roles(self) -> tuple[str, str]:
        """The two roles, player 0 first."""
        return self._roles

    def player(self, role: str) -> int:
        """Return the OpenSpiel player id of ``role``."""
        return self._roles.index(str(role))

    def new_empirical_game(self) -> EmpiricalGame:
        """Return an empty empirical game with exact payoffs (no outcome counts)."""
        return EmpiricalGame(roles=self._roles, scheme=None, payoff_bounds=self._bounds)

    def uniform_policy(self, role: str, name: str | None = None) -> OpenSpielPolicy:
        """Return the uniform random policy of ``role``."""
        from open_spiel.python import policy as policy_lib

        player = self.player(role)
        tabular = policy_lib.TabularPolicy(self.game, players=[player])
        return OpenSpielPolicy(name or f"{role}:uniform", player, tabular)

    def value(self, row_policy: OpenSpielPolicy, col_policy: OpenSpielPolicy) -> float:
        """Return player 0's exact expected utility of the two policies."""
        from open_spiel.python.algorithms import expected_game_score

        values = expected_game_score.policy_value(self.game.new_initial_state(),
                                                  [row_policy.policy, col_policy.policy])
        return float(values[0])

    def evaluate(self, empirical: EmpiricalGame, policies: Mapping[str, Any],
                 executor: Executor | None = None) -> None:
        """Record the exact expected payoff of every matchup that has no entry yet."""
        for row, col, _ in empirical.missing(1):
            value = self.value(policies[row], policies[col])
            empirical.record(row, col, episodes=1, payoff_sum=value, payoff_sq_sum=value * value)

    def aggregate(self, role: str, members: Sequence[OpenSpielPolicy], probabilities: Any) -> Any:
        """Return the behaviour policy (a ``TabularPolicy``) equivalent to a mixture of ``members``."""
        from open_spiel.python import policy as policy_lib
        from open_spiel.python.algorithms import policy_aggregator

        player = self.player(role)
        weights = check_probabilities(probabilities, len(members))
        # The aggregator indexes its result by player id, so give the other player a placeholder policy.
        lists: list[list[Any]] = [[policy_lib.UniformRandomPolicy(self.game)] for _ in range(2)]
        weight_lists: list[list[float]] = [[1.0], [1.0]]
        lists[player] = [member.policy for member in members]
        weight_lists[player] = list(weights)
        aggregated = policy_aggregator.PolicyAggregator(self.game).aggregate([0, 1], lists, weight_lists)
        return policy_lib.tabular_policy_from_callable(self.game, aggregated, players=[player])

    def nash_conv(self, profile: Mapping[str, tuple[Sequence[OpenSpielPolicy], Any]]) -> float:
        """Return the exact NashConv of ``profile`` (role -> (members, probabilities)) in the full game."""
        from open_spiel.python import policy as policy_lib
        from open_spiel.python.algorithms import exploitability

        parts = [self.aggregate(role, *profile[role]) for role in self._roles]
        joint = policy_lib.TabularPolicy(self.game)
        for part in parts:
            for state, index in part.state_lookup.items():
                row = part.action_probability_array[index]
                joint.action_probability_array[joint.state_lookup[state]] = row
        return float(exploitability.nash_conv(self.game, joint))

    def oracle(self) -> OpenSpielBestResponse:
        """Return the exact best-response oracle of this game."""
        return OpenSpielBestResponse(self)


class OpenSpielBestResponse:
    """Exact best response (OpenSpiel ``BestResponsePolicy``) to a mixture of opponent policies."""

    def __init__(self, game: OpenSpielGame) -> None:
        """Answer best responses in ``game``."""
        self.game = game

    def best_response(self, role: str, opponents: Sequence[Any], mixture: np.ndarray, *,
                      budget: int | None = None, warm_start: Any | None = None, seed: int = 0,
                      folder: Path | None = None, generation: int = 0) -> OpenSpielPolicy:
        """Return ``role``'s exact best response to the opponents' mixture, as a tabular policy."""
        from open_spiel.python import policy as policy_lib
        from open_spiel.python.algorithms import best_response

        player = self.game.player(role)
        other = self.game.roles[1 - player]
        opponent_policy = self.game.aggregate(other, opponents, mixture)
        response = best_response.BestResponsePolicy(self.game.game, player, opponent_policy)
        tabular = policy_lib.tabular_policy_from_callable(self.game.game, response, players=[player])
        return OpenSpielPolicy(f"{role}:br@{generation}", player, tabular)
