"""Binomial intervals: coverage on simulated matchups, exactness under merging, persistence."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from skyduel.egta import EmpiricalGame, EmpiricalGameError
from skyduel.egta.intervals import binomial_interval, jeffreys_interval, wilson_interval
from skyduel.egta.persistence import GameFileError, load_intervals
from skyduel.game import PURSUIT_EVASION


@pytest.mark.parametrize("method", ["wilson", "jeffreys"])
@pytest.mark.parametrize("episodes", [256, 600])
@pytest.mark.parametrize("rate", [0.1, 0.3, 0.5, 0.7, 0.85])
def test_95_percent_intervals_cover_the_true_rate_in_94_to_96_percent_of_10000_trials(
        method: str, episodes: int, rate: float) -> None:
    """10,000 simulated matchups of ``episodes`` games at a known rate: coverage within [0.94, 0.96]."""
    rng = np.random.default_rng(12_345)
    wins = rng.binomial(episodes, rate, size=10_000)
    low, high = binomial_interval(wins, episodes, 0.95, method)
    coverage = float(np.mean((low <= rate) & (rate <= high)))
    assert 0.94 <= coverage <= 0.96, f"{method} n={episodes} p={rate}: coverage {coverage:.4f}"


def test_jeffreys_is_the_beta_posterior_quantile_and_wilson_matches_the_closed_form() -> None:
    """Jeffreys = Beta(k+1/2, n-k+1/2) quantiles; Wilson = the textbook score interval; edges at 0/1."""
    low, high = jeffreys_interval([7, 0, 10], [10, 10, 10], 0.9)
    assert low[0] == pytest.approx(stats.beta.ppf(0.05, 7.5, 3.5))
    assert high[0] == pytest.approx(stats.beta.ppf(0.95, 7.5, 3.5))
    assert low[1] == 0.0 and high[2] == 1.0
    k, n, z = 82, 100, stats.norm.ppf(0.975)
    p = k / n
    center = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z / (1 + z**2 / n) * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2))
    assert np.allclose(wilson_interval(k, n), (center - half, center + half))


def test_no_episodes_gives_nan_and_bad_input_is_named() -> None:
    """n = 0 has no interval (NaN, not [0, 1]); bad levels, counts and methods raise clearly."""
    low, high = wilson_interval(0, 0)
    assert np.isnan(low) and np.isnan(high)
    with pytest.raises(EmpiricalGameError, match="confidence level"):
        wilson_interval(1, 2, level=95)
    with pytest.raises(EmpiricalGameError, match="successes <= trials"):
        jeffreys_interval(3, 2)
    with pytest.raises(EmpiricalGameError, match="unknown interval method"):
        binomial_interval(1, 2, method="wald")


def _game() -> EmpiricalGame:
    """Two pursuers x one evader."""
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for name, role in (("p0", "pursuer"), ("p1", "pursuer"), ("e0", "evader")):
        game.add_member(name=name, role=role)
    return game


def test_game_intervals_come_from_merged_counts_exactly() -> None:
    """Two halves merged give the interval of the pooled counts; missing matchups stay NaN."""
    first, second, pooled = _game(), _game(), _game()
    first.record("p0", "e0", episodes=60, outcomes={"capture": 40, "escape": 15, "evader_oob": 5})
    second.record("p0", "e0", episodes=40, outcomes={"capture": 20, "escape": 18, "pursuer_oob": 2})
    pooled.record("p0", "e0", episodes=100, outcomes={"capture": 60, "escape": 33, "evader_oob": 5,
                                                       "pursuer_oob": 2})
    first.merge(second)
    for method in ("wilson", "jeffreys"):
        low, high = first.win_rate_interval(level=0.9, method=method)
        expected = binomial_interval(65, 100, 0.9, method)
        assert (low.loc["p0", "e0"], high.loc["p0", "e0"]) == pytest.approx(expected)
        assert np.isnan(low.loc["p1", "e0"])
        evader_low, _ = first.win_rate_interval("evader", 0.9, method)
        assert evader_low.loc["e0", "p0"] == pytest.approx(binomial_interval(35, 100, 0.9, method)[0])
        share_low, share_high = first.outcome_interval("capture", 0.9, method)
        expected = binomial_interval(60, 100, 0.9, method)
        assert (share_low.loc["p0", "e0"], share_high.loc["p0", "e0"]) == pytest.approx(expected)
        assert first.intervals(0.9, method).equals(pooled.intervals(0.9, method))
    frame = first.intervals()
    row = frame[frame["quantity"] == "win_rate.pursuer"].iloc[0]
    assert (row["count"], row["episodes"], row["rate"]) == (65, 100, 0.65)
    assert set(frame["quantity"]) == {"win_rate.pursuer", "win_rate.evader", "capture", "escape",
                                      "pursuer_oob", "evader_oob"}


def test_intervals_are_saved_with_the_game(tmp_path) -> None:
    """``save`` writes both methods' intervals; a damaged intervals file is named on reading."""
    game = _game()
    game.record("p1", "e0", episodes=50, outcomes={"capture": 41, "escape": 9})
    game.save(tmp_path / "game", interval_level=0.9)
    saved = load_intervals(tmp_path / "game")
    assert set(saved["method"]) == {"wilson", "jeffreys"} and set(saved["level"]) == {0.9}
    wilson = saved[saved["method"] == "wilson"].reset_index(drop=True)
    assert wilson.equals(EmpiricalGame.load(tmp_path / "game").intervals(0.9, "wilson"))
    game.record("p1", "e0", episodes=50, outcomes={"capture": 25, "escape": 25})
    game.save(tmp_path / "game")
    assert len(list((tmp_path / "game").glob("intervals-*.parquet"))) == 1
    path = next((tmp_path / "game").glob("intervals-*.parquet"))
    path.write_bytes(path.read_bytes()[:-3] + b"xyz")
    with pytest.raises(GameFileError, match="damaged"):
        load_intervals(tmp_path / "game")


def test_payoff_only_games_have_no_binomial_intervals() -> None:
    """A payoff-only table says why it has no intervals."""
    game = EmpiricalGame(scheme=None)
    game.add_member(name="a", role="pursuer")
    game.add_member(name="b", role="evader")
    game.record("a", "b", episodes=4, payoff_sum=1.0)
    with pytest.raises(EmpiricalGameError, match="no wins"):
        game.win_rate_interval()
    with pytest.raises(EmpiricalGameError, match="no outcomes"):
        game.intervals()
