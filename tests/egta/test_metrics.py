"""Game-level metrics: NashConv of a profile, relative population performance, balanced score."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.egta import EmpiricalGame, EmpiricalGameError
from skyduel.egta.metrics import (
    game_nash_conv,
    generation_win_rates,
    population_balanced_score,
    population_value,
    relative_population_performance_between,
    triangularity,
)
from skyduel.game import PURSUIT_EVASION


def _game(win: np.ndarray, methods: tuple[str, ...] = ("a",)) -> EmpiricalGame:
    """A game whose pursuer k beats evader j with rate win[k, j] (10 episodes, no out-of-bounds)."""
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for role, count in (("pursuer", win.shape[0]), ("evader", win.shape[1])):
        for k in range(count):
            game.add_member(name=f"{role[0]}{k}", role=role, generation=k // len(methods),
                            method=methods[k % len(methods)])
    for i in range(win.shape[0]):
        for j in range(win.shape[1]):
            captures = int(np.rint(10 * win[i, j]))
            game.record(f"p{i}", f"e{j}", episodes=10,
                        outcomes={"capture": captures, "escape": 10 - captures})
    return game


def test_game_nash_conv_matches_matrix_nash_conv() -> None:
    game = _game(np.array([[0.5, 1.0, 0.0], [0.0, 0.5, 1.0], [1.0, 0.0, 0.5]]))  # RPS in win rates
    uniform = np.full(3, 1 / 3)
    assert game_nash_conv(game, {"pursuer": uniform, "evader": uniform}) == pytest.approx(0.0, abs=1e-12)
    rock = np.array([1.0, 0, 0])
    assert game_nash_conv(game, {"pursuer": rock, "evader": rock}) == pytest.approx(2.0)


def test_triangularity_of_a_perfect_generation_pattern() -> None:
    n = 4
    later = np.subtract.outer(np.arange(n), np.arange(n))
    game = _game(np.where(later > 0, 0.9, np.where(later < 0, 0.1, 0.5)))
    assert triangularity(game) == pytest.approx(1.0)
    assert list(generation_win_rates(game).index) == ["p0", "p1", "p2", "p3"]


def test_method_populations_value_rpp_and_balanced_score() -> None:
    # Members alternate methods a, b; a's pursuers always win, b's never; evaders: a's win 0.8.
    win = np.array([[0.2, 0.9, 0.2, 0.9], [0.0, 0.1, 0.0, 0.1], [0.2, 0.9, 0.2, 0.9], [0.0, 0.1, 0.0, 0.1]])
    game = _game(win, methods=("a", "b"))
    first = {"pursuer": ["p0", "p2"], "evader": ["e0", "e2"]}
    second = {"pursuer": ["p1", "p3"], "evader": ["e1", "e3"]}
    assert population_value(game, first["pursuer"], second["evader"]) == pytest.approx(0.8)
    assert population_value(game, second["pursuer"], first["evader"]) == pytest.approx(-1.0)
    assert relative_population_performance_between(game, first, second) == pytest.approx(0.9)
    score = population_balanced_score(game, first["pursuer"], first["evader"], second["pursuer"],
                                      second["evader"])
    assert score == pytest.approx(min(0.9, 1.0))
    with pytest.raises(EmpiricalGameError, match="share generations"):
        generation_win_rates(game)
    assert generation_win_rates(game, "b").shape == (2, 2)
