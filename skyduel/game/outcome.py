"""Episode outcomes of the pursuit-evasion game and the paper's win definitions.

The paper: "The pursuer win rate is defined as capture or evader out-of-bounds; the evader win rate as
escape or pursuer out-of-bounds." Every finished episode is a win for exactly one side.

Precedence when several events happen in the same policy step (the first that applies is recorded):
``CAPTURE`` > ``PURSUER_OOB`` > ``EVADER_OOB`` > ``ESCAPE``. Capture comes first because it is the
terminal event of the game (the paper treats it as termination and the rest as truncations). A drone
leaving the arena is a more specific event than the clock running out, so a violation in the last step
still counts as a violation. If both drones leave in the same step, the pursuer's violation is recorded
(the evader wins): the pursuer is the one that must act to end the game, so a double violation does not
count as its success. Rewards do not depend on this order: each agent's out-of-bounds penalty follows its
own violation.
"""

from __future__ import annotations

import enum
from typing import Any

import numpy as np

from skyduel.matchup import OutcomeScheme
from skyduel.policy import Role

__all__ = ["OUTCOME_NAMES", "OWN_OUT_OF_BOUNDS", "PURSUIT_EVASION", "WINNING_OUTCOMES", "Outcome",
           "evader_wins", "pursuer_wins", "wins"]


class Outcome(enum.IntEnum):
    """How a game stands after a step; anything but ``RUNNING`` ends the episode."""

    RUNNING = 0
    CAPTURE = 1
    ESCAPE = 2
    PURSUER_OOB = 3
    EVADER_OOB = 4


WINNING_OUTCOMES: dict[Role, tuple[Outcome, Outcome]] = {
    Role.PURSUER: (Outcome.CAPTURE, Outcome.EVADER_OOB),
    Role.EVADER: (Outcome.ESCAPE, Outcome.PURSUER_OOB),
}
"""The paper's win rule: the finished outcomes that are a win for each role (the one place it is written)."""

OWN_OUT_OF_BOUNDS: dict[Role, Outcome] = {Role.PURSUER: Outcome.PURSUER_OOB, Role.EVADER: Outcome.EVADER_OOB}
"""The outcome of each role's own flight out of the arena (a loss for it)."""

OUTCOME_NAMES: dict[int, str] = {int(outcome): outcome.name.lower() for outcome in Outcome
                                 if outcome is not Outcome.RUNNING}
"""Outcome code -> count column name (``capture``, ``escape``, ``pursuer_oob``, ``evader_oob``)."""

PURSUIT_EVASION = OutcomeScheme(
    outcomes=tuple(OUTCOME_NAMES.values()),
    wins=tuple((role.value, tuple(OUTCOME_NAMES[int(code)] for code in codes))
               for role, codes in WINNING_OUTCOMES.items()),
)
"""The pursuit-evasion outcome scheme of an ``EmpiricalGame``: the four outcomes and the win rule above."""


def wins(outcome: Any, role: Role | str) -> Any:
    """True where ``role`` won the finished game(s) ``outcome`` (an int, or numpy or torch codes)."""
    first, second = (int(code) for code in WINNING_OUTCOMES[Role(role)])
    if isinstance(outcome, int | np.integer):
        return int(outcome) in (first, second)
    return (outcome == first) | (outcome == second)


def pursuer_wins(outcome: Any) -> Any:
    """True where the pursuer won: ``CAPTURE`` or ``EVADER_OOB`` (ints, numpy or torch arrays)."""
    return wins(outcome, Role.PURSUER)


def evader_wins(outcome: Any) -> Any:
    """True where the evader won: ``ESCAPE`` or ``PURSUER_OOB`` (ints, numpy or torch arrays)."""
    return wins(outcome, Role.EVADER)
