"""PRD, regret matching and alpha-Rank reach their stated targets on games with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.meta_solvers import (
    alpharank_single_population,
    alpharank_two_population,
    fixation_probability,
    nash_conv,
    projected_replicator_dynamics,
    regret_matching,
)
from tests.meta_solvers.conftest import BIASED_RPS, RPS

NASH_CONV_THRESHOLD = 0.02  # stated target for 20k-iteration PRD / RM on 3x3 games
GAMES = [RPS, BIASED_RPS, BIASED_RPS[:, [2, 0, 1]]]
GAME_IDS = ["rps", "biased", "permuted"]


@pytest.mark.parametrize("game", GAMES, ids=GAME_IDS)
def test_prd_reaches_threshold(game: np.ndarray) -> None:
    x, y = projected_replicator_dynamics(game, iterations=20_000, dt=1e-2)
    assert nash_conv(game, x, y) < NASH_CONV_THRESHOLD


@pytest.mark.parametrize("plus", [True, False])
@pytest.mark.parametrize("game", GAMES, ids=GAME_IDS)
def test_regret_matching_reaches_threshold(game: np.ndarray, plus: bool) -> None:
    x, y = regret_matching(game, iterations=20_000, plus=plus)
    assert nash_conv(game, x, y) < NASH_CONV_THRESHOLD


def test_regret_matching_on_random_rectangular_game() -> None:
    A = np.random.default_rng(3).normal(size=(6, 9))
    x, y = regret_matching(A, iterations=20_000)
    assert nash_conv(A, x, y) < NASH_CONV_THRESHOLD


def test_alpharank_rps_is_uniform() -> None:
    # Omidshafiei et al. 2019: rock-paper-scissors' alpha-Rank distribution is uniform (a 3-cycle).
    np.testing.assert_allclose(alpharank_single_population(RPS, alpha=50.0, population_size=50),
                               np.full(3, 1 / 3), atol=1e-12)
    row, col, joint = alpharank_two_population(RPS, alpha=50.0, population_size=50)
    np.testing.assert_allclose(row, np.full(3, 1 / 3), atol=1e-9)
    np.testing.assert_allclose(col, np.full(3, 1 / 3), atol=1e-9)
    assert joint.sum() == pytest.approx(1.0)


def test_alpharank_han_2013_published_example() -> None:
    # The 5-strategy commitment game of Han et al. (2013) with m = 20, alpha = 0.1, as used by
    # OpenSpiel's alpha-Rank test; published stationary distribution below.
    r, t, p, s, delta, eps = 1.0, 2.0, 0.0, -1.0, 4.0, 0.25
    A = np.array([[r - eps / 2, r - eps, 0, s + delta - eps, r - eps], [r, r, s, s, s], [0, t, p, p, p],
                  [t - delta, t, p, p, p], [r, t, p, p, p]])
    expected = [0.40966787, 0.07959841, 0.20506998, 0.08505983, 0.2206039]
    np.testing.assert_allclose(alpharank_single_population(A, alpha=0.1, population_size=20), expected,
                               atol=1e-6)


def test_alpharank_prisoners_dilemma_sink() -> None:
    # Two-population PD: (defect, defect) is the only sink, so large alpha concentrates all mass there.
    row = np.array([[3.0, 0.0], [5.0, 1.0]])
    _, _, joint = alpharank_two_population(row, row.T, alpha=100.0, population_size=50)
    assert joint[1, 1] > 0.999


def test_fixation_probability_limits() -> None:
    rho = fixation_probability(np.array([0.0, 1e3, -1e3, 0.5]), alpha=1.0, population_size=10)
    assert rho[0] == pytest.approx(0.1)
    assert rho[1] == pytest.approx(1.0)
    assert 0.0 <= rho[2] < 1e-300 or rho[2] == 0.0
    assert rho[3] == pytest.approx((1 - np.exp(-0.5)) / (1 - np.exp(-5.0)))


def test_alpharank_matches_openspiel_when_installed() -> None:
    alpharank = pytest.importorskip("open_spiel.python.egt.alpharank")
    rng = np.random.default_rng(1)
    A, B = rng.normal(size=(3, 4)), rng.normal(size=(3, 4))
    for alpha in (0.5, 5.0):
        _, _, pi, _, _ = alpharank.compute([A, B], m=20, alpha=alpha)
        _, _, joint = alpharank_two_population(A, B, alpha=alpha, population_size=20)
        np.testing.assert_allclose(joint.ravel(), pi, atol=1e-9)
