"""The deployable-agent rule (skyduel.egta.deployable) on constructed empirical games."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.egta import EmpiricalGame
from skyduel.egta.deployable import DeployableAgent, deployable_agents
from skyduel.egta.members import EmpiricalGameError
from skyduel.game.outcome import PURSUIT_EVASION


def _game(win_rates: np.ndarray, pursuers: list[str], evaders: list[str],
          episodes: int = 100, handcrafted: tuple[str, ...] = ()) -> EmpiricalGame:
    """A pursuit-evasion game whose pursuer wins are captures and losses escapes; the members named in
    ``handcrafted`` are handcrafted, the others learned."""
    game = EmpiricalGame(("pursuer", "evader"), scheme=PURSUIT_EVASION)
    for role, names in (("pursuer", pursuers), ("evader", evaders)):
        for name in names:
            game.add_member(name=name, role=role, kind="handcrafted" if name in handcrafted else "learned")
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


def _trajectory_game() -> EmpiricalGame:
    """The pattern seen in real runs: the final pursuer P1 misses the handcrafted ``trajectories`` evader
    (0.7) more than the learned E1 (0.9), so the restricted game's Nash evader leans on ``trajectories``,
    while FRPN (a handcrafted pursuer) is the pursuers' best answer to E1."""
    rates = np.array([[0.95, 0.2, 0.3],    # frpn vs trajectories, E0, E1
                      [1.0, 0.9, 0.1],     # P0
                      [0.7, 1.0, 0.9]])    # P1
    return _game(rates, ["frpn", "P0", "P1"], ["trajectories", "E0", "E1"], episodes=200,
                 handcrafted=("frpn", "trajectories"))


def test_the_population_rule_may_deploy_handcrafted_members_and_records_their_share() -> None:
    agents = deployable_agents(_trajectory_game())
    evader = agents["evader"]
    assert evader.candidates == "population" and evader.handcrafted == ("trajectories",)
    assert evader.handcrafted_share() == pytest.approx(evader.support().get("trajectories", 0.0))
    assert evader.handcrafted_share() > 0.5
    assert agents["pursuer"].handcrafted == ("frpn",)


def test_the_learned_rule_deploys_learned_members_against_the_whole_opposite_population() -> None:
    """Each role's mixture is its maximin over its learned members; the opponents keep the handcrafted
    members, so the learned evader's guarantee is checked against FRPN too."""
    game = _trajectory_game()
    agents = deployable_agents(game, candidates="learned")
    evader, pursuer = agents["evader"], agents["pursuer"]
    assert evader.members == ("E0", "E1") and pursuer.members == ("P0", "P1")
    assert evader.handcrafted == () and evader.handcrafted_share() == 0.0
    assert evader.opponents == ("frpn", "P0", "P1") and pursuer.opponents == ("trajectories", "E0", "E1")
    rates = 1.0 - game.win_rates("pursuer").loc[["frpn", "P0", "P1"], ["E0", "E1"]].to_numpy().T
    against = np.asarray(evader.probabilities) @ rates
    assert evader.value == pytest.approx(against.min(), abs=1e-6)
    for weight in np.linspace(0.0, 1.0, 21):  # no mixture of E0 and E1 has a better worst case
        assert (np.array([weight, 1 - weight]) @ rates).min() <= evader.value + 1e-6
    assert DeployableAgent.from_dict(evader.to_dict()) == evader


def test_a_role_without_learned_members_keeps_its_population_and_old_records_still_read() -> None:
    game = _game(np.array([[0.6, 0.4]]), ["frpn"], ["E0", "E1"], handcrafted=("frpn",))
    assert deployable_agents(game, candidates="learned")["pursuer"].members == ("frpn",)
    with pytest.raises(EmpiricalGameError, match="candidates must be one of"):
        deployable_agents(game, candidates="trained")
    record = deployable_agents(game)["evader"].to_dict()
    for key in ("handcrafted", "candidates"):  # an agent.json written before these fields
        record.pop(key)
    old = DeployableAgent.from_dict(record)
    assert old.candidates == "population" and old.handcrafted == () and old.handcrafted_share() == 0.0


def test_a_tolerance_keeps_a_member_the_linear_program_drops_and_gives_up_at_most_that_much() -> None:
    """The evader of a run whose last member escapes the strongest pursuer a little more often than an
    earlier one, which escapes FRPN far more often: the maximin deploys the last alone; with a tolerance
    of 0.05 the earlier one gets weight, the worst case falls by at most 0.05, and the record says so."""
    escapes = np.array([[0.20, 0.60], [0.02, 0.97]])  # evaders x pursuers
    game = _game(1.0 - escapes.T, ["P-gen02", "frpn"], ["E-gen02", "E-gen00"], episodes=1000)
    exact = deployable_agents(game)["evader"]
    assert exact.support() == {"E-gen02": pytest.approx(1.0)} and exact.tolerance == 0.0
    tolerant = deployable_agents(game, tolerance=0.05)["evader"]
    assert tolerant.support()["E-gen00"] > 0.2
    assert exact.value - 0.05 - 1e-6 <= tolerant.value < exact.value
    assert tolerant.tolerance == 0.05
    assert DeployableAgent.from_dict(tolerant.to_dict()) == tolerant
    with pytest.raises(EmpiricalGameError, match="tolerance"):
        deployable_agents(game, tolerance=1.0)
