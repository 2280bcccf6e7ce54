"""Hardening an agent against fresh exploiters (skyduel.egta.hardening) on matrix games."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from skyduel.egta import MatrixGame, rps
from skyduel.egta.exploit import ExploitTarget, exploit, matrix_evaluator
from skyduel.egta.hardening import Hardening, HardeningRound, harden, maximin_mixture
from skyduel.egta.members import EmpiricalGameError

GAMES = 300


def _column_members(game: MatrixGame) -> list:
    """The column player's pure strategies."""
    return [game.strategy("col", index) for index in range(game.num_strategies("col"))]


def _member_rates(game: MatrixGame, row_strategies: list[int]) -> np.ndarray:
    """Each column strategy's win rate against the given row strategies (a tie counts for the column, as
    the exploiter evaluator counts only its strict wins)."""
    utility = game.utility("row")
    return np.array([[0.0 if utility[row, col] > 0 else 1.0 for row in row_strategies]
                     for col in range(game.num_strategies("col"))])


def _exploited(game: MatrixGame, mixture: np.ndarray) -> float:
    """The exact best response's win rate against the column mixture (three seeds, stratified games)."""
    target = ExploitTarget("col", tuple(_column_members(game)), mixture, "agent")
    return exploit(target, game.oracle(), matrix_evaluator(game, "row"), exploiter_role="row", budget=None,
                   seeds=[0, 1, 2], games=GAMES).best_win_rate


def _harden(game: MatrixGame, start: Hardening, rounds: int, **hooks: Any) -> Hardening:
    """Harden the column agent with the exact row oracle."""
    return harden(start, _column_members(game), game.oracle(), matrix_evaluator(game, "row"), rounds=rounds,
                  games=GAMES, budget=None, exploiter_role="row", seed_of_round=lambda k, j: 10 * k + j,
                  **hooks)


def test_rock_paper_scissors_hardens_from_one_opponent_to_the_unexploitable_mixture() -> None:
    """The column agent chosen against rock alone is exploited in every game it plays (margin: >= 0.95);
    three rounds of the double oracle bring it to rock-paper-scissors' Nash (1/3 each, within 0.01), which
    a best response beats only in the third of the games it wins outright (<= 1/3 + 0.01), and each
    round's exploiter is recorded with the mixture it beat."""
    game = rps()
    start = Hardening("col", ("rock", "paper", "scissors"), ("rock",), _member_rates(game, [0]))
    assert _exploited(game, start.mixture()) >= 0.95
    hardened = _harden(game, start, rounds=3)
    assert len(hardened.rounds) == 3 and len(hardened.all_opponents()) == 4
    assert hardened.mixture() == pytest.approx(np.full(3, 1 / 3), abs=0.01)
    assert _exploited(game, hardened.mixture()) <= 1 / 3 + 0.01
    curve = hardened.exploitability_by_round()
    assert curve[0] >= 0.95 and curve[-1] <= 1 / 3 + 0.01
    assert hardened.members == start.members  # the population never changes


def test_hardening_never_leaves_the_least_exploitable_member_behind() -> None:
    """A random win/lose game whose population holds its Nash support: after enough rounds the hardened
    mixture is exploited no more than the game's Nash value allows (margin 0.02 for the stratified games),
    however exploitable the starting agent was."""
    from skyduel.meta_solvers import nash_zero_sum

    payoffs = np.where(np.random.default_rng(3).random((6, 6)) < 0.5, -1.0, 1.0)
    game = MatrixGame(payoffs)
    _, _, value = nash_zero_sum(payoffs)
    start = Hardening("col", tuple(f"c{i}" for i in range(6)), ("r0",), _member_rates(game, [0]))
    hardened = _harden(game, start, rounds=6)
    assert _exploited(game, hardened.mixture()) <= (value + 1.0) / 2.0 + 0.02


def test_rounds_resume_and_are_recorded_once() -> None:
    """A kept round is used as is (no training for it); the later rounds are trained and recorded."""
    game = rps()
    start = Hardening("col", ("rock", "paper", "scissors"), ("rock",), _member_rates(game, [0]))
    first = _harden(game, start, rounds=1)
    recorded, trained = [], []

    class CountingOracle:
        def best_response(self, role, opponents, mixture, **kwargs):
            trained.append(kwargs["seed"])
            return game.oracle().best_response(role, opponents, mixture, **kwargs)

    again = harden(start, _column_members(game), CountingOracle(), matrix_evaluator(game, "row"), rounds=2,
                   games=GAMES, budget=None, exploiter_role="row", seed_of_round=lambda k, j: 10 + k,
                   done=lambda k, j: first.rounds[0] if k == 1 else None, record=recorded.append)
    assert trained == [12] and [r.round for r in recorded] == [2]
    assert again.rounds[0] is first.rounds[0]


def test_bad_tables_and_rounds_are_refused() -> None:
    """Shapes that do not fit, missing games and out-of-order rounds name the problem."""
    with pytest.raises(EmpiricalGameError, match="do not fit"):
        Hardening("col", ("a", "b"), ("x",), np.ones((3, 1)))
    with pytest.raises(EmpiricalGameError, match="NaN"):
        maximin_mixture(np.array([[0.5, np.nan]]))
    with pytest.raises(EmpiricalGameError, match="0 <= wins <= games"):
        HardeningRound(1, "x", np.array([1.0]), np.array([5]), np.array([4]))
    start = Hardening("col", ("a",), ("x",), np.ones((1, 1)))
    with pytest.raises(EmpiricalGameError, match="round 2 after 0"):
        start.add(HardeningRound(2, "x", np.array([1.0]), np.array([1]), np.array([4])))


def test_several_exploiters_per_round_answer_the_same_mixture() -> None:
    """Two exploiters per round: both train against the round's mixture with their own seeds and join the
    opponents before the next solve; a round's first exploiter is the one-exploiter hardening's, and the
    round's exploitability is the better of the two."""
    game = rps()
    start = Hardening("col", ("rock", "paper", "scissors"), ("rock",), _member_rates(game, [0]))
    seeds = []

    class SeedRecordingOracle:
        def best_response(self, role, opponents, mixture, **kwargs):
            seeds.append(kwargs["seed"])
            return game.oracle().best_response(role, opponents, mixture, **kwargs)

    two = harden(start, _column_members(game), SeedRecordingOracle(), matrix_evaluator(game, "row"), rounds=2,
                 games=GAMES, budget=None, exploiter_role="row", seed_of_round=lambda k, j: 10 * k + j,
                 exploiters_per_round=2)
    one = _harden(game, start, rounds=1)
    assert seeds == [10, 11, 20, 21]
    assert [r.round for r in two.rounds] == [1, 1, 2, 2] and two.rounds_played == 2
    assert np.array_equal(two.rounds[0].mixture, two.rounds[1].mixture)
    assert np.array_equal(two.rounds[0].wins, one.rounds[0].wins)
    assert len(two.all_opponents()) == 5 and len(two.exploitability_by_round()) == 2
    assert two.exploitability_by_round()[1] == max(r.exploiter_win_rate for r in two.rounds[2:])


def test_an_exploiter_of_the_same_round_must_answer_that_rounds_mixture() -> None:
    """A second exploiter of round 1 trained against another mixture is refused, naming it."""
    start = Hardening("col", ("a", "b"), ("x",), np.ones((2, 1)))
    first = start.add(HardeningRound(1, "x1", np.array([1.0, 0.0]), np.array([1, 1]), np.array([4, 4])))
    with pytest.raises(EmpiricalGameError, match="x2 of round 1 trained against another mixture"):
        first.add(HardeningRound(1, "x2", np.array([0.5, 0.5]), np.array([1, 1]), np.array([4, 4])))
    with pytest.raises(EmpiricalGameError, match="exploiters per round >= 1"):
        harden(start, ["a", "b"], None, None, rounds=1, games=4, budget=None, exploiter_role="row",
               seed_of_round=lambda k, j: 0, exploiters_per_round=0)


def test_the_deployed_mixture_may_give_up_a_tolerance_of_its_worst_case() -> None:
    """A member a little worse against the worst opponent gets weight under a tolerance, which the agent's
    worst case pays for (at most the tolerance); without one the agent is ``mixture()``, the exploiters'
    target."""
    start = Hardening("pursuer", ("P-gen02", "frpn"), ("E0", "E1"), np.array([[0.30, 0.95], [0.25, 0.99]]))
    exact, exact_value, exact_worst = start.agent()
    assert np.allclose(exact, start.mixture()) and (exact_value, exact_worst) == (start.value()[0], "E0")
    tolerant, value, worst = start.agent(0.05)
    assert tolerant[1] > 0.4 and exact_value - 0.05 - 1e-9 <= value < exact_value and worst == "E0"
    with pytest.raises(EmpiricalGameError, match="tolerance"):
        start.agent(-0.1)
