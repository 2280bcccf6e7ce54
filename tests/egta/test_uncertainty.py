"""Parametric bootstrap of an empirical game: calibration, agreement with the point metrics, seeding."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.egta import EmpiricalGame, EmpiricalGameError, Member
from skyduel.egta.metrics import (
    game_nash_conv,
    population_balanced_score,
    relative_population_performance_between,
    triangularity,
)
from skyduel.egta.uncertainty import (
    balanced_score_estimate,
    hedge_estimate,
    nash_conv_estimate,
    nash_estimate,
    relative_population_performance_estimate,
    sample_outcomes,
    triangularity_estimate,
    uncertainty_summary,
)
from skyduel.game import PURSUIT_EVASION
from skyduel.meta_solvers import Estimate, Hedge, Nash, hedge, nash_zero_sum, nash_zero_sum_batch


def _nash_value_coverage(trials: int, draws: int, episodes: int, seed: int) -> float:
    """Fraction of random 10 x 10 games whose true Nash value lies in the bootstrap's 95% interval.

    Each trial draws true pursuer win probabilities uniform in [0.1, 0.9], plays ``episodes`` binomial
    games per matchup, then bootstraps the value from the Beta posterior draws (one batched solve).
    """
    rng = np.random.default_rng(seed)
    truth = rng.uniform(0.1, 0.9, size=(trials, 10, 10))
    true_values = np.array([nash_zero_sum(2.0 * p - 1.0)[2] for p in truth])
    wins = rng.binomial(episodes, truth)
    posterior = rng.beta(wins[:, None] + 0.5, episodes - wins[:, None] + 0.5, size=(trials, draws, 10, 10))
    _, _, values, gaps = nash_zero_sum_batch((2.0 * posterior - 1.0).reshape(-1, 10, 10), tolerance=2e-4)
    assert gaps.max() <= 2e-4
    low, high = np.quantile(values.reshape(trials, draws), [0.025, 0.975], axis=1)
    return float(np.mean((low <= true_values) & (true_values <= high)))


def test_bootstrap_interval_of_the_nash_value_is_calibrated_on_random_games() -> None:
    """100 random 10 x 10 games at the paper's 600 episodes per matchup, 100 draws each.

    The Monte-Carlo standard error of a 95% coverage over 100 games is 2.2 points, so this fast version
    checks the band [0.89, 0.99] (about 2.7 standard errors); the slow test checks +-2 points on 2000.
    """
    coverage = _nash_value_coverage(trials=100, draws=100, episodes=600, seed=7)
    assert 0.89 <= coverage <= 0.99, coverage


@pytest.mark.slow
def test_bootstrap_nash_value_covers_at_the_nominal_rate_within_2_points() -> None:
    """2000 random games, 600 episodes per matchup, 100 draws (standard error about 0.5 points)."""
    coverage = _nash_value_coverage(trials=2000, draws=100, episodes=600, seed=8)
    assert 0.93 <= coverage <= 0.97, coverage


def test_batched_nash_matches_the_linear_program() -> None:
    """RM+ values of random games lie within gap/2 of the LP values, every gap within the tolerance."""
    rng = np.random.default_rng(0)
    games = rng.uniform(-1.0, 1.0, size=(64, 6, 9))
    x, y, values, gaps = nash_zero_sum_batch(games, tolerance=1e-4)
    exact = np.array([nash_zero_sum(game)[2] for game in games])
    assert np.all(gaps <= 1e-4)
    assert np.all(np.abs(values - exact) <= gaps / 2 + 1e-12)
    assert np.allclose(x.sum(axis=1), 1.0) and np.allclose(y.sum(axis=1), 1.0)


def _game(counts: np.ndarray, episodes: int) -> EmpiricalGame:
    """A generation-labelled game with pursuer wins ``counts[i, j]`` out of ``episodes`` (captures)."""
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for role, prefix in (("pursuer", "P"), ("evader", "E")):
        for generation in range(counts.shape[0 if role == "pursuer" else 1]):
            game.add_member(Member(name=f"{prefix}{generation}", role=role, kind="learned",
                                   method="m", generation=generation))
    for (i, j), wins in np.ndenumerate(counts):
        game.record(f"P{i}", f"E{j}", episodes=episodes,
                    outcomes={"capture": int(wins), "escape": episodes - int(wins)})
    return game


WINS = np.array([[50, 20, 10], [90, 50, 30], [95, 80, 60]])


def test_sampling_is_seeded_and_follows_the_jeffreys_posterior() -> None:
    """Same seed, same draws; the draws' mean is (k + 1/2) / (n + 1); unevaluated matchups are NaN."""
    game = _game(WINS, 100)
    first, again = sample_outcomes(game, 4000, seed=3), sample_outcomes(game, 4000, seed=3)
    assert np.array_equal(first.row_wins, again.row_wins)
    assert not np.array_equal(first.row_wins, sample_outcomes(game, 4000, seed=4).row_wins)
    assert np.allclose(first.row_wins.mean(axis=0), (WINS + 0.5) / 101, atol=0.004)
    assert np.allclose(first.win_rate_draws("evader"), 1.0 - np.swapaxes(first.row_wins, 1, 2))
    game.add_member(name="P9", role="pursuer")
    assert np.isnan(sample_outcomes(game, 10).row_wins[:, -1]).all()
    with pytest.raises(EmpiricalGameError, match="draws"):
        sample_outcomes(game, 1)


def test_estimates_carry_the_point_metrics_and_narrow_with_more_episodes() -> None:
    """Each estimate's point equals the point metric; 100x the episodes shrinks every interval."""
    small, large = _game(WINS, 100), _game(WINS * 100, 10_000)
    nash = nash_estimate(small, draws=400)
    assert nash["value"].point == pytest.approx(nash_zero_sum(small.payoff_array("pursuer"))[2])
    assert nash["value"].low <= nash["value"].point <= nash["value"].high
    profile = {"pursuer": nash["pursuer"].point, "evader": nash["evader"].point}
    assert nash_conv_estimate(small, profile, draws=200).point == pytest.approx(
        game_nash_conv(small, profile), abs=1e-9)
    first = {"pursuer": ["P2"], "evader": ["E2"]}
    second = {"pursuer": ["P0", "P1"], "evader": ["E0", "E1"]}
    rpp = relative_population_performance_estimate(small, first, second, draws=200)
    assert rpp.point == pytest.approx(relative_population_performance_between(small, first, second))
    balanced = balanced_score_estimate(small, ["P2"], ["E2"], ["P0", "P1"], ["E0", "E1"], draws=200)
    assert balanced.point == pytest.approx(population_balanced_score(small, ["P2"], ["E2"], ["P0", "P1"],
                                                                     ["E0", "E1"]))
    assert triangularity_estimate(small, draws=200).point == pytest.approx(triangularity(small))
    hedge_small = hedge_estimate(small, "pursuer", draws=400)
    assert np.allclose(hedge_small.point, hedge(small.win_rate_array("pursuer")[-1], 0.7, 2.0))
    hedge_large = hedge_estimate(large, "pursuer", draws=400)
    assert np.all(hedge_large.half_width() < hedge_small.half_width())
    wide = nash_estimate(small, draws=400)["value"]
    assert nash_estimate(large, draws=400)["value"].half_width() < wide.half_width() / 3


def test_meta_solver_classes_take_samples() -> None:
    """``Hedge()(game, role, samples=...)`` and ``Nash()`` return point + interval in one call."""
    game = _game(WINS, 100)
    samples = sample_outcomes(game, 300, seed=0)
    estimate = Hedge()(game, "evader", samples=samples)
    assert isinstance(estimate, Estimate)
    assert np.allclose(estimate.point, Hedge()(game, "evader"))
    assert np.all((estimate.low <= estimate.point + 1e-12) & (estimate.point <= estimate.high + 1e-12))
    nash = Nash()(game, "pursuer", samples=samples)
    assert np.allclose(nash.point, Nash()(game, "pursuer")) and nash.draws.shape == (300, 3)
    assert str(Estimate.from_draws(0.82, np.linspace(0.77, 0.87, 101))).startswith("0.82 [0.77, 0.87]")


def test_summary_lists_every_quantity() -> None:
    """One call gives the Hedge and Nash mixtures, the value, NashConv and the triangularity index."""
    summary = uncertainty_summary(_game(WINS, 100), draws=200)
    assert {"hedge.pursuer", "hedge.evader", "nash.pursuer", "nash.evader", "nash.value",
            "nash_conv.hedge", "triangularity"} <= set(summary["metric"])
    assert (summary["low"] <= summary["high"]).all()
