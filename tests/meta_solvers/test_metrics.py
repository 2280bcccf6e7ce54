"""NashConv, exploitability, relative population performance, balanced score, triangularity."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.meta_solvers import (
    MetaSolverError,
    balanced_score,
    exploitability,
    nash_conv,
    relative_population_performance,
    triangularity_index,
)
from tests.meta_solvers.conftest import RPS


def test_nash_conv_of_pure_rock_in_rps() -> None:
    rock = [1.0, 0.0, 0.0]
    # Both play rock: each gains 1 by switching to paper.
    assert nash_conv(RPS, rock, rock) == pytest.approx(2.0)
    assert exploitability(RPS, rock, rock) == pytest.approx(1.0)
    assert nash_conv(RPS, np.full(3, 1 / 3), np.full(3, 1 / 3)) == pytest.approx(0.0)


def test_nash_conv_general_sum() -> None:
    row = np.array([[3.0, 0.0], [5.0, 1.0]])  # prisoner's dilemma
    assert nash_conv(row, [0, 1], [0, 1], row.T) == pytest.approx(0.0)
    assert nash_conv(row, [1, 0], [1, 0], row.T) == pytest.approx(4.0)


def test_probability_vectors_are_checked() -> None:
    with pytest.raises(MetaSolverError, match=r"sums to 0\.9"):
        nash_conv(RPS, [0.5, 0.3, 0.1], np.full(3, 1 / 3))
    with pytest.raises(MetaSolverError, match="3 entries but the population has 2"):
        nash_conv(np.eye(2), np.full(3, 1 / 3), [0.5, 0.5])


def test_relative_population_performance() -> None:
    # P = {paper, scissors} vs Q = {rock}: paper beats rock, so P's value is +1.
    assert relative_population_performance(RPS[[1, 2]][:, [0]]) == pytest.approx(1.0)
    assert relative_population_performance(RPS) == pytest.approx(0.0, abs=1e-9)


def test_balanced_score_is_per_seed_minimum() -> None:
    np.testing.assert_allclose(balanced_score([0.8, 0.4, 0.6], [0.5, 0.7, 0.6]), [0.5, 0.4, 0.6])
    assert balanced_score(0.9, 0.3) == pytest.approx(0.3)


def test_triangularity_index() -> None:
    n = 5
    later = np.subtract.outer(np.arange(n), np.arange(n))
    perfect = np.where(later > 0, 0.9, np.where(later < 0, 0.1, 0.5))
    assert triangularity_index(perfect) == pytest.approx(1.0)
    assert triangularity_index(1.0 - perfect) == pytest.approx(0.0)
    assert triangularity_index(np.full((n, n), 0.5)) == pytest.approx(0.5)
    flipped = perfect.copy()
    flipped[4, 0] = 0.2  # one of 20 off-diagonal cells goes the wrong way
    flipped[0, 1] = np.nan  # and one is missing
    assert triangularity_index(flipped) == pytest.approx(18 / 19)
