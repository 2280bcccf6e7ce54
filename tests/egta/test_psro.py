"""The generic PSRO loop reproduces known results on matrix games and (when installed) Kuhn poker."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.egta import EmpiricalGameError
from skyduel.egta.executor import LocalExecutor, ProcessExecutor
from skyduel.egta.matrix_game import MatrixGame, PureStrategy, biased_rps, random_zero_sum, rps
from skyduel.egta.openspiel_game import openspiel_available
from skyduel.egta.psro import PSRO
from skyduel.meta_solvers import get, nash_zero_sum


def _run(game, solver_name: str, iterations: int, **params) -> tuple[PSRO, list[float]]:
    """Run PSRO from each role's first strategy; return the loop and the exact NashConv per iteration."""
    oracle = game.oracle()
    psro = PSRO(game, dict.fromkeys(game.roles, oracle), get(solver_name, **params),
                {role: [game.strategy(role, 0)] for role in game.roles}, method=solver_name)
    convs: list[float] = []

    def measure(loop: PSRO, _record) -> None:
        profile = loop.meta_strategy_profile()
        convs.append(game.nash_conv({role: (loop.population(role), profile[role]) for role in game.roles}))

    psro.run(iterations, measure)
    return psro, convs


def test_psro_nash_on_rps_converges_to_uniform() -> None:
    game = rps()
    psro, convs = _run(game, "nash", 5)
    profile = psro.meta_strategy_profile()
    mixed = game.mixed_strategy("row", psro.population("row"), profile["row"])
    np.testing.assert_allclose(mixed, np.full(3, 1 / 3), atol=1e-8)
    assert convs[-1] == pytest.approx(0.0, abs=1e-9)


def test_psro_nash_on_biased_rps_finds_the_equilibrium() -> None:
    game = biased_rps()
    psro, convs = _run(game, "nash", 6)
    profile = psro.meta_strategy_profile()
    mixed = game.mixed_strategy("col", psro.population("col"), profile["col"])
    np.testing.assert_allclose(mixed, np.array([1, 10, 5]) / 16, atol=1e-8)
    assert convs[-1] <= 1e-9


def test_psro_nash_on_random_game_reaches_the_game_value() -> None:
    game = random_zero_sum(8, seed=4)
    psro, convs = _run(game, "nash", 20)
    assert convs[-1] <= 1e-8  # at most 8 + 8 distinct strategies: PSRO-Nash must be exact by then
    _, _, value = nash_zero_sum(game.payoffs)
    _, _, empirical_value = nash_zero_sum(psro.empirical.payoff_array("row"))
    assert empirical_value == pytest.approx(value, abs=1e-8)


def test_uniform_psro_is_fictitious_play_and_slower() -> None:
    _, nash_convs = _run(biased_rps(), "nash", 10)
    _, uniform_convs = _run(biased_rps(), "uniform", 10)
    assert nash_convs[-1] < 1e-9 < 0.05 < uniform_convs[-1]
    assert uniform_convs[-1] < uniform_convs[0]


def test_loop_records_generations_and_mixtures() -> None:
    psro, _ = _run(rps(), "hedge", 3, gamma=0.5, eta=2.0)
    assert [record.generation for record in psro.history] == [1, 2, 3]
    assert psro.empirical.population_size("row") == 4
    assert [member.generation for member in psro.empirical.members("col")] == [0, 1, 2, 3]
    assert all(member.method == "hedge" for member in psro.empirical.members("row"))
    first = psro.history[0]
    assert first.mixtures["row"].shape == (1,) and first.added["row"] == "row:paper@1"
    assert psro.empirical.missing() == []


def test_psro_rejects_missing_oracle_and_unnamed_policies() -> None:
    game = rps()
    with pytest.raises(EmpiricalGameError, match="missing for col"):
        PSRO(game, {"row": game.oracle()}, get("nash"),
             {role: [game.strategy(role, 0)] for role in game.roles})
    with pytest.raises(EmpiricalGameError, match="non-empty string 'name'"):
        PSRO(game, {r: game.oracle() for r in game.roles}, get("nash"),
             {"row": [PureStrategy("", 0)], "col": [game.strategy("col", 0)]})


def _square(value: int) -> int:
    return value * value


def test_executors_keep_job_order() -> None:
    assert LocalExecutor().map(_square, [3, 1, 2]) == [9, 1, 4]
    # fork keeps the test fast; the default "spawn" is what torch-using callers need.
    with ProcessExecutor(max_workers=2, mp_context="fork") as executor:
        assert executor.map(_square, list(range(6))) == [0, 1, 4, 9, 16, 25]


def test_matrix_game_labels_are_checked() -> None:
    with pytest.raises(EmpiricalGameError, match="3 strategies but 2 labels"):
        MatrixGame(np.eye(3), labels={"row": ["a", "b"]})


@pytest.mark.skipif(not openspiel_available(), reason="needs the openspiel extra")
def test_kuhn_poker_psro_nash_beats_uniform() -> None:
    from skyduel.egta.openspiel_game import OpenSpielGame

    game = OpenSpielGame("kuhn_poker")

    def run(solver: str) -> list[float]:
        oracle = game.oracle()
        psro = PSRO(game, dict.fromkeys(game.roles, oracle), get(solver),
                    {role: [game.uniform_policy(role)] for role in game.roles})
        convs: list[float] = []
        for _ in range(10):
            psro.iteration()
            profile = psro.meta_strategy_profile()
            members = {role: (psro.population(role), profile[role]) for role in game.roles}
            convs.append(game.nash_conv(members))
        return convs

    nash_convs, uniform_convs = run("nash"), run("uniform")
    assert nash_convs[-1] < 1e-6  # exact payoffs + exact best responses: NashConv ~0 within 10 iterations
    assert uniform_convs[-1] > 0.1  # fictitious-play-style PSRO is still far from 0
    # The uniform random policy profile of Kuhn poker has NashConv 11/12 (= 0.9167), a known value.
    uniform = {role: ([game.uniform_policy(role)], [1.0]) for role in game.roles}
    assert game.nash_conv(uniform) == pytest.approx(11 / 12, abs=1e-9)
