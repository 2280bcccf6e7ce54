"""The deployable-agent rule (skyduel.egta.deployable) on constructed empirical games."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.egta import EmpiricalGame
from skyduel.egta.deployable import DeployableAgent, deployable_agents
from skyduel.egta.members import EmpiricalGameError
from skyduel.game.outcome import PURSUIT_EVASION


def _game(win_rates: np.ndarray, pursuers: list[str], evaders: list[str],
          episodes: int = 100) -> EmpiricalGame:
    """A pursuit-evasion game whose pursuer wins are captures and losses escapes."""
    game = EmpiricalGame(("pursuer", "evader"), scheme=PURSUIT_EVASION)
    for name in pursuers:
        game.add_member(name=name, role="pursuer", kind="learned")
    for name in evaders:
        game.add_member(name=name, role="evader", kind="learned")
    for i, pursuer in enumerate(pursuers):
        for j, evader in enumerate(evaders):
            wins = round(float(win_rates[i, j]) * episodes)
            outcomes = {"capture": wins, "escape": episodes - wins, "pursuer_oob": 0, "evader_oob": 0}
            game.record(pursuer, evader, episodes=episodes, outcomes=outcomes)
    return game


def test_a_cyclic_population_deploys_its_uniform_nash_mixture_not_its_last_member() -> None:
    """RPS-shaped win rates: each pursuer beats one evader style and loses to another; the Nash mixture is
    uniform with value 0.5 while every single member's worst case is 0 (the last member is exploitable)."""
    rates = np.array([[0.5, 0.0, 1.0], [1.0, 0.5, 0.0], [0.0, 1.0, 0.5]])
    agents = deployable_agents(_game(rates, ["P0", "P1", "P2"], ["E0", "E1", "E2"]))
    pursuer, evader = agents["pursuer"], agents["evader"]
    assert np.allclose(pursuer.probabilities, 1 / 3, atol=1e-3)
    assert pursuer.value == pytest.approx(0.5, abs=1e-3)
    assert evader.value == pytest.approx(0.5, abs=1e-3)
    assert pursuer.best_member_worst_case == 0.0


def test_a_dominated_member_gets_no_weight_and_the_best_worst_case_member_is_named() -> None:
    """P-old is beaten by every evader; P-robust wins 0.6 against the worst evader: it is the best member,
    and the mixture puts (nearly) all its weight on it."""
    rates = np.array([[0.1, 0.2], [0.6, 0.9], [0.95, 0.3]])
    agents = deployable_agents(_game(rates, ["P-old", "P-robust", "P-special"], ["E0", "E1"]))
    pursuer = agents["pursuer"]
    assert pursuer.best_member == "P-robust" and pursuer.best_member_worst_case == pytest.approx(0.6)
    assert pursuer.support().get("P-old", 0.0) < 1e-6
    assert pursuer.value >= 0.6 - 1e-6
    assert agents["evader"].worst_opponent in {"P-robust", "P-special"}


def test_only_the_given_populations_enter_the_choice() -> None:
    """An evaluation-only evader (say, a held-out one) that beats P0 does not change the agent when left
    out of the populations, and it is not named among the opponents."""
    rates = np.array([[0.9, 0.0], [0.5, 0.5]])
    game = _game(rates, ["P0", "P1"], ["E0", "heldout"])
    chosen = deployable_agents(game, {"pursuer": ["P0", "P1"], "evader": ["E0"]})["pursuer"]
    assert chosen.best_member == "P0"
    assert chosen.opponents == ("E0",)
    everyone = deployable_agents(game)["pursuer"]
    assert everyone.best_member == "P1"


def test_round_trip_and_missing_matchups() -> None:
    """``to_dict``/``from_dict`` round-trip; a matchup without games is an error naming it."""
    rates = np.array([[0.7]])
    agent = deployable_agents(_game(rates, ["P0"], ["E0"]))["pursuer"]
    assert DeployableAgent.from_dict(agent.to_dict()) == agent
    game = _game(rates, ["P0"], ["E0"])
    game.add_member(name="E1", role="evader", kind="learned")
    with pytest.raises(EmpiricalGameError, match="P0 vs E1"):
        deployable_agents(game)
    with pytest.raises(EmpiricalGameError, match="lacks"):
        DeployableAgent.from_dict({"role": "pursuer"})


def test_the_agents_expected_win_rate_is_the_mixture_weighted_rate_of_its_members() -> None:
    """Against an evaluation-only opponent the agent's rate is sum_i p_i w_i, inside its interval."""
    from skyduel.egta.deployable import agent_win_rates

    rates = np.array([[0.5, 0.0, 0.9], [1.0, 0.5, 0.3], [0.0, 1.0, 0.6]])
    game = _game(rates, ["P0", "P1", "P2"], ["E0", "E1", "unseen"], episodes=400)
    agent = deployable_agents(game, {"pursuer": ["P0", "P1", "P2"], "evader": ["E0", "E1"]})["pursuer"]
    table = agent_win_rates(game, agent)
    expected = float(np.asarray(agent.probabilities) @ rates[:, 2])
    assert table.loc["unseen", "win_rate"] == pytest.approx(expected)
    assert table.loc["unseen", "low"] < expected < table.loc["unseen", "high"]
    assert set(table.index) == {"E0", "E1", "unseen"}


def test_an_agent_that_never_wins_still_has_an_interval() -> None:
    """A member that lost every game gives a rate of 0 with an upper bound above 0 (smoothed variance)."""
    from skyduel.egta.deployable import agent_win_rates

    game = _game(np.array([[0.0, 0.6]]), ["P0"], ["unseen", "E0"], episodes=256)
    agent = deployable_agents(game, {"pursuer": ["P0"], "evader": ["E0"]})["pursuer"]
    row = agent_win_rates(game, agent).loc["unseen"]
    assert row["win_rate"] == 0.0 and row["low"] == 0.0 and 0.0 < row["high"] < 0.02
