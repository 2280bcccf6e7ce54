"""nash_zero_sum against an independent LP formulation and games with known equilibria."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from skyduel.errors import ConfigError
from skyduel.meta_solvers import (
    MetaSolverError,
    max_entropy_maximin,
    maximin_strategy,
    nash_conv,
    nash_zero_sum,
)
from tests.meta_solvers.conftest import BIASED_RPS, MATCHING_PENNIES, RPS


def _independent_value(A: np.ndarray) -> tuple[float, np.ndarray]:
    """The textbook positive-shift LP (min sum u s.t. A'^T u >= 1) solved by interior point: value, x."""
    shift = 1.0 - A.min()
    shifted = A + shift
    result = linprog(np.ones(A.shape[0]), A_ub=-shifted.T, b_ub=-np.ones(A.shape[1]),
                     bounds=[(0, None)] * A.shape[0], method="highs-ipm")
    assert result.status == 0
    total = result.x.sum()
    return 1.0 / total - shift, result.x / total


@pytest.mark.parametrize("shape", [(2, 2), (3, 5), (7, 4), (20, 20), (50, 30), (100, 100)])
def test_random_games_match_independent_lp(shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(shape[0] * 1000 + shape[1])
    for _ in range(3):
        A = rng.normal(size=shape)
        x, y, value = nash_zero_sum(A)
        reference, _ = _independent_value(A)
        assert value == pytest.approx(reference, abs=1e-6)
        assert nash_conv(A, x, y) <= 1e-8
        assert x.sum() == pytest.approx(1.0) and y.sum() == pytest.approx(1.0)
        assert (x >= 0).all() and (y >= 0).all()


@pytest.mark.parametrize(("game", "x_expected", "value_expected"), [
    (RPS, np.full(3, 1 / 3), 0.0),
    (MATCHING_PENNIES, np.full(2, 0.5), 0.0),
    (BIASED_RPS, np.array([1, 10, 5]) / 16, 0.0),
])
def test_known_mixed_equilibria(game: np.ndarray, x_expected: np.ndarray, value_expected: float) -> None:
    x, y, value = nash_zero_sum(game)
    np.testing.assert_allclose(x, x_expected, atol=1e-8)
    np.testing.assert_allclose(y, x_expected, atol=1e-8)  # both games are symmetric
    assert value == pytest.approx(value_expected, abs=1e-9)


def test_pure_equilibrium() -> None:
    # Row 1 dominates; column 0 is the column player's best reply to it: saddle point at (1, 0), value 2.
    A = np.array([[1.0, 4.0, 3.0], [2.0, 5.0, 6.0], [0.0, 1.0, 7.0]])
    x, y, value = nash_zero_sum(A)
    np.testing.assert_allclose(x, [0, 1, 0], atol=1e-9)
    np.testing.assert_allclose(y, [1, 0, 0], atol=1e-9)
    assert value == pytest.approx(2.0)


def test_rectangular_value_of_dominated_game() -> None:
    A = np.array([[3.0, -1.0], [-2.0, 1.0], [-5.0, -5.0]])  # third row is strictly dominated
    x, _, value = nash_zero_sum(A)
    assert x[2] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(x[:2], [3 / 7, 4 / 7], atol=1e-8)
    assert value == pytest.approx(1 / 7)


def test_nan_payoffs_are_rejected_with_position() -> None:
    A = RPS.copy()
    A[1, 2] = np.nan
    with pytest.raises(MetaSolverError, match=r"missing.*\(1, 2\)"):
        nash_zero_sum(A)


def test_empty_game_is_rejected() -> None:
    with pytest.raises(MetaSolverError, match="empty"):
        nash_zero_sum(np.zeros((0, 3)))


def _entropy(mixture: np.ndarray) -> float:
    """Shannon entropy (nats), 0 log 0 = 0."""
    positive = mixture[mixture > 0]
    return float(-(positive * np.log(positive)).sum())


@pytest.mark.parametrize("tolerance", [0.005, 0.02, 0.1])
def test_max_entropy_maximin_keeps_its_guarantee_and_beats_every_feasible_point(tolerance: float) -> None:
    """Random 3-row games: the worst case stays within the tolerance of the maximin value, and neither the
    linear program's maximin nor any mixture of a fine grid of the simplex that keeps that guarantee has a
    larger entropy."""
    rng = np.random.default_rng(3)
    steps = 120
    grid = np.array([(i, j, steps - i - j) for i in range(steps + 1) for j in range(steps + 1 - i)]) / steps
    for _ in range(20):
        game = rng.random((3, int(rng.integers(1, 5))))
        mixture, worst = max_entropy_maximin(game, tolerance)
        value = maximin_strategy(game)[1]
        assert worst >= value - tolerance - 1e-9
        assert worst == pytest.approx(float(np.min(mixture @ game)))
        feasible = [*grid[(grid @ game).min(axis=1) >= value - tolerance], maximin_strategy(game)[0]]
        assert _entropy(mixture) >= max(_entropy(point) for point in feasible) - 1e-6


def test_max_entropy_maximin_spreads_where_the_linear_program_picks_a_vertex() -> None:
    """Two copies of one row: every split between them is maximin, and the maximum-entropy one is the even
    split. A row a little worse in the worst case and much better elsewhere gets weight
    once the tolerance allows it, and a large tolerance gives the uniform mixture."""
    twins, _ = max_entropy_maximin([[0.6, 0.4], [0.6, 0.4]], 1e-3)
    assert np.allclose(twins, 0.5, atol=1e-6)
    game = np.array([[0.20, 0.60], [0.02, 0.97]])
    assert np.allclose(maximin_strategy(game)[0], [1.0, 0.0])
    spread, worst = max_entropy_maximin(game, 0.05)
    assert worst == pytest.approx(0.15, abs=1e-6)  # the constraint binds: weight 0.05 / 0.18 on row two
    assert spread[1] == pytest.approx(0.05 / 0.18, abs=1e-4)
    assert np.allclose(max_entropy_maximin(game, 0.9)[0], 0.5)


def test_max_entropy_maximin_matches_an_independent_primal_solve_on_larger_games() -> None:
    """6 x 5 random games at small tolerances, where the dual is hardest to solve: the entropy equals that
    of scipy's SLSQP on the primal problem (maximize entropy subject to the worst-case constraints)."""
    from scipy.optimize import minimize

    rng = np.random.default_rng(0)
    for _ in range(6):
        game = rng.random((6, 5))
        for tolerance in (0.005, 0.05):
            floor = maximin_strategy(game)[1] - tolerance
            constraints = [{"type": "ineq", "fun": lambda x, g=game[:, j], f=floor: x @ g - f}
                           for j in range(5)]
            constraints.append({"type": "eq", "fun": lambda x: x.sum() - 1.0})
            start = 0.999 * maximin_strategy(game)[0] + 0.001 / 6
            primal = minimize(lambda x: float(np.sum(x * np.log(np.maximum(x, 1e-300)))), start,
                              bounds=[(0.0, 1.0)] * 6, constraints=constraints, method="SLSQP",
                              options={"ftol": 1e-14, "maxiter": 1000}).x
            mixture, worst = max_entropy_maximin(game, tolerance)
            assert worst >= floor - 1e-9
            assert _entropy(mixture) == pytest.approx(_entropy(np.clip(primal, 0.0, None)), abs=1e-5)


def test_max_entropy_maximin_rejects_a_tolerance_that_is_not_positive_and_bad_payoffs() -> None:
    for tolerance in (-0.1, 0.0):
        with pytest.raises(ConfigError, match="tolerance"):
            max_entropy_maximin([[1.0, 0.0]], tolerance)
    with pytest.raises(MetaSolverError, match="NaN"):
        max_entropy_maximin([[np.nan, 0.0]], 0.1)
