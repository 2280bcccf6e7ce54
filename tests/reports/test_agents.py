"""The report's deployable-agent table (skyduel.reports.agents) on a constructed empirical game."""

from __future__ import annotations

import pytest

from skyduel.egta import EmpiricalGame
from skyduel.egta.deployable import DeployableAgent
from skyduel.game.outcome import PURSUIT_EVASION
from skyduel.reports.agents import agent_table, agent_verdict


def _game() -> EmpiricalGame:
    """Two pursuers against one evader: P0 loses 40 of 100 games by flying out itself, P1 loses 20 by
    escapes; the evader loses 10 of its games against P1 by leaving the arena."""
    game = EmpiricalGame(("pursuer", "evader"), scheme=PURSUIT_EVASION)
    for name, role in (("P0", "pursuer"), ("P1", "pursuer"), ("E0", "evader")):
        game.add_member(name=name, role=role, kind="learned")
    game.record("P0", "E0", episodes=100, outcomes={"capture": 60, "escape": 0, "pursuer_oob": 40,
                                                    "evader_oob": 0})
    game.record("P1", "E0", episodes=100, outcomes={"capture": 70, "escape": 20, "pursuer_oob": 0,
                                                    "evader_oob": 10})
    return game


def _agent(role: str, members: tuple[str, ...], probabilities: tuple[float, ...]) -> DeployableAgent:
    """An agent with the given mixture (value and best member are not what the table reads)."""
    opponents = ("E0",) if role == "pursuer" else ("P0", "P1")
    return DeployableAgent(role, members, probabilities, 0.0, opponents[0], members[0], 0.0, opponents)


def test_the_table_gives_the_mixture_weighted_share_of_games_lost_out_of_bounds() -> None:
    game = _game()
    pursuer = agent_table(game, _agent("pursuer", ("P0", "P1"), (0.25, 0.75)), "P1")
    assert pursuer.loc["E0", "own out of bounds"] == pytest.approx(0.25 * 0.40)
    assert pursuer.loc["E0", "agent"] == pytest.approx(0.25 * 0.60 + 0.75 * 0.80)  # captures + evader oob
    evader = agent_table(game, _agent("evader", ("E0",), (1.0,)), "E0")
    assert evader.loc["P1", "own out of bounds"] == pytest.approx(0.10)
    assert evader.loc["P0", "own out of bounds"] == pytest.approx(0.0)


def test_the_verdict_says_when_the_agent_is_mostly_handcrafted_members() -> None:
    game = _game()
    mostly = DeployableAgent("pursuer", ("P0", "P1"), (0.8, 0.2), 0.6, "E0", "P1", 0.8, ("E0",), ("P0",))
    learned = DeployableAgent("pursuer", ("P0", "P1"), (0.2, 0.8), 0.6, "E0", "P1", 0.8, ("E0",), ("P0",))
    assert "80% of its weight is on handcrafted members the run did not train (P0)" in agent_verdict(
        agent_table(game, mostly, "P1"), mostly)
    assert "handcrafted" not in agent_verdict(agent_table(game, learned, "P1"), learned)


def test_hardening_curve_joins_a_rounds_exploiters_and_counts_rounds() -> None:
    """Two rounds of two exploiters read as two rounds, each with both exploiters' win rates."""
    from skyduel.reports.agents import hardening_curve

    rounds = [{"round": 1, "exploiter_win_rate": 1.0}, {"round": 1, "exploiter_win_rate": 0.97},
              {"round": 2, "exploiter_win_rate": 0.78}, {"round": 2, "exploiter_win_rate": 1.0}]
    assert hardening_curve(rounds) == ("1.00 / 0.97 -> 0.78 / 1.00", 2)
    assert hardening_curve(rounds[::2]) == ("1.00 -> 0.78", 2)
