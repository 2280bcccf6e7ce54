"""The generic PSRO loop's run-shaped options on a matrix game: pretraining, AMSDRL's order, evaluation of
only what the meta-solver reads, and resuming from a journal and store after an interruption."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.egta import EmpiricalGameError
from skyduel.egta.matrix_game import biased_rps, rps
from skyduel.egta.oracle import MemoryJournal, MemoryStore, OpponentMode
from skyduel.egta.psro import PSRO
from skyduel.meta_solvers import get


def _loop(game, solver: str = "hedge", **options) -> PSRO:
    return PSRO(game, dict.fromkeys(game.roles, game.oracle()), get(solver),
                {role: [game.strategy(role, 0)] for role in game.roles}, **options)


def test_pretraining_trains_generation_zero_uniformly_against_the_initial_members() -> None:
    game = rps()
    loop = _loop(game, pretrain=True, evaluation="needed")
    loop.run_until(2)
    first = loop.store.mixture(0, "row")
    assert first[0] == ["col:rock@0"] and first[1].tolist() == [1.0]
    assert [member.generation for member in loop.empirical.members("col")] == [0, 0, 1, 2]
    # A matrix game has no evaluate_pairs, so "needed" falls back to measuring every missing matchup
    # before each mixture; the newest members (generation 2) have not been measured yet.
    newest = {loop.store.produced(role, 2).name for role in game.roles}
    assert {(row, col) for row, col, _ in loop.empirical.missing()} == {
        (row, col) for row in loop.empirical.names("row") for col in loop.empirical.names("col")
        if row in newest or col in newest}


def test_latest_sequential_trains_the_column_role_against_the_new_row_member() -> None:
    game = biased_rps()
    loop = _loop(game, "latest", opponents=OpponentMode.LATEST_SEQUENTIAL)
    loop.run(2)
    row_new = loop.store.produced("row", 2).name
    names, probabilities = loop.store.mixture(2, "col")
    assert names == [row_new] and probabilities.tolist() == [1.0]
    assert loop.store.mixture(2, "row")[0] == [loop.store.produced("col", 1).name]


class _InterruptError(RuntimeError):
    pass


class _FailingOracle:
    """The matrix oracle, failing on one generation (as a killed run would)."""

    def __init__(self, oracle, fail_at: int) -> None:
        self.oracle, self.fail_at, self.calls = oracle, fail_at, []

    def best_response(self, role, opponents, mixture, **kwargs):
        self.calls.append((role, kwargs["generation"], kwargs["seed"]))
        if kwargs["generation"] == self.fail_at:
            raise _InterruptError(role)
        return self.oracle.best_response(role, opponents, mixture, **kwargs)


def test_a_loop_resumed_from_its_journal_and_store_equals_an_uninterrupted_one() -> None:
    game = biased_rps()
    straight = _loop(game, "nash", evaluation="needed", seed=3)
    straight.run_until(4)
    store = MemoryStore({role: [game.strategy(role, 0)] for role in game.roles})
    journal = MemoryJournal()
    failing = _FailingOracle(game.oracle(), fail_at=3)
    first = PSRO(game, dict.fromkeys(game.roles, failing), get("nash"), store=store, journal=journal,
                 evaluation="needed", seed=3)
    with pytest.raises(_InterruptError):
        first.run_until(4)
    assert journal.done("gen02/col/train") and journal.done("gen03/col/mixture")
    assert not journal.done("gen03/row/train")
    resumed_oracle = _FailingOracle(game.oracle(), fail_at=-1)
    resumed = PSRO(game, dict.fromkeys(game.roles, resumed_oracle), get("nash"), store=store, journal=journal,
                   evaluation="needed", seed=3)
    resumed.run_until(4)
    assert [call[1] for call in resumed_oracle.calls] == [3, 3, 4, 4]  # finished steps are not redone
    for role in game.roles:
        assert [m.name for m in resumed.population(role, 4)] == [m.name for m in straight.population(role, 4)]
        for generation in range(1, 5):
            np.testing.assert_array_equal(resumed.store.mixture(generation, role)[1],
                                          straight.store.mixture(generation, role)[1])
    interrupted = [call for call in failing.calls if call[1] == 3]
    assert interrupted and set(interrupted) <= set(resumed_oracle.calls)  # same step, same seed


def test_bad_options_are_refused() -> None:
    game = rps()
    with pytest.raises(EmpiricalGameError, match="evaluation must be one of full, needed"):
        _loop(game, evaluation="some")
    with pytest.raises(EmpiricalGameError, match="needs initial policies or a store"):
        PSRO(game, dict.fromkeys(game.roles, game.oracle()), get("nash"))
