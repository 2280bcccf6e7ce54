"""The generic PSRO loop's run-shaped options on a matrix game: pretraining, AMSDRL's order, evaluation of
only what the meta-solver reads, and resuming from a journal and store after an interruption."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.egta import EmpiricalGameError
from skyduel.egta.anchors import with_anchor_floor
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


FIRST_TWO = {size: np.arange(size) < 2 for size in (2, 3, 4)}  # masks: the first two entries are anchors


def test_the_anchor_floor_scales_the_initial_members_up_and_keeps_the_proportions() -> None:
    floored = with_anchor_floor(np.array([0.1, 0.1, 0.2, 0.6]), FIRST_TWO[4], 0.5)
    np.testing.assert_allclose(floored, [0.25, 0.25, 0.125, 0.375])
    zero = with_anchor_floor(np.array([0.0, 0.0, 1.0]), FIRST_TWO[3], 0.4)
    np.testing.assert_allclose(zero, [0.2, 0.2, 0.6])
    above = np.array([0.5, 0.2, 0.3])
    np.testing.assert_array_equal(with_anchor_floor(above, FIRST_TWO[3], 0.5), above)  # 0.7 >= 0.5: unchanged
    only = with_anchor_floor(np.array([0.3, 0.7]), FIRST_TWO[2], 0.5)
    np.testing.assert_array_equal(only, [0.3, 0.7])  # anchors only
    # anchors need not come first: the mask names them wherever they are
    middle = with_anchor_floor(np.array([0.6, 0.1, 0.3]), np.array([False, True, False]), 0.5)
    np.testing.assert_allclose(middle, [1 / 3, 0.5, 1 / 6])
    with pytest.raises(EmpiricalGameError, match="anchor mask of shape"):
        with_anchor_floor(np.array([0.5, 0.5]), FIRST_TWO[3], 0.5)


def test_an_anchor_weight_keeps_the_initial_members_in_every_later_mixture() -> None:
    game = biased_rps()
    plain = _loop(game, pretrain=True, evaluation="needed")
    anchored = _loop(game, pretrain=True, evaluation="needed", anchor_weight={"row": 0.6})
    plain.run_until(3)
    anchored.run_until(3)
    for generation in (1, 2, 3):
        names, probabilities = anchored.store.mixture(generation, "row")
        assert names[0] == "col:rock@0" and probabilities[0] >= 0.6 - 1e-12
        assert abs(probabilities.sum() - 1.0) < 1e-12
        # the column role has no floor: its mixture is the meta-solver's, as without anchors
        if generation == 1:
            np.testing.assert_allclose(anchored.store.mixture(1, "col")[1], plain.store.mixture(1, "col")[1])
    assert plain.store.mixture(3, "row")[1][0] < 0.6  # the floor changed something


def test_a_bad_anchor_weight_is_refused_by_name() -> None:
    game = rps()
    with pytest.raises(EmpiricalGameError, match="anchor_weight for row must be a number in"):
        _loop(game, anchor_weight=1.5)
    with pytest.raises(EmpiricalGameError, match="anchor_weight: unknown roles pursuer"):
        _loop(game, anchor_weight={"pursuer": 0.5})
