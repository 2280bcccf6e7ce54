"""The claims' statistics: hierarchical bootstrap over seeds and games, differences, verdicts."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.errors import ConfigError
from skyduel.game.outcome import OUTCOME_NAMES, wins
from skyduel.policy import Role
from skyduel.reports.claims import (
    OUTCOMES,
    difference,
    distinct_profiles,
    estimate,
    estimates_frame,
    seeds_to_resolve,
    verdict,
    win_share,
)


def _cells(rates: list[float], games: int = 200) -> dict[int, np.ndarray]:
    """One cell per seed: the pursuer captures ``rate`` of ``games``, the evader escapes the rest."""
    cells = {}
    for seed, rate in enumerate(rates):
        capture = round(rate * games)
        cells[seed] = np.array([[capture, games - capture, 0, 0]])
    return cells


def test_estimate_is_the_mean_over_seeds_and_its_interval_shrinks_with_seeds() -> None:
    statistic = win_share(Role.PURSUER, [1.0])
    few = estimate("amspbh", "P vs APF", _cells([0.6, 0.8]), statistic, draws=1000)
    many = estimate("amspbh", "P vs APF", _cells([0.6, 0.8] * 4), statistic, draws=1000)
    assert few.mean == pytest.approx(0.7) and many.mean == pytest.approx(0.7)
    (low_few, high_few), (low_many, high_many) = few.interval(), many.interval()
    assert low_few <= 0.7 <= high_few and low_many <= 0.7 <= high_many
    assert high_many - low_many < 0.75 * (high_few - low_few)
    again = estimate("amspbh", "P vs APF", _cells([0.6, 0.8]), statistic, draws=1000)
    assert again.interval() == few.interval()  # seeded


def test_win_share_counts_the_paper_win_rule() -> None:
    counts = np.array([[[10.0, 20.0, 30.0, 40.0]]])  # capture, escape, pursuer_oob, evader_oob
    # a cell whose games all end in one outcome: its win share is the game's win rule for that outcome code
    for code, name in OUTCOME_NAMES.items():
        single = np.zeros((1, 1, len(OUTCOMES)))
        single[0, 0, OUTCOMES.index(name)] = 7.0
        for role in Role:
            assert win_share(role, [1.0])(single)[0] == float(wins(code, role)), (name, role)
    assert win_share(Role.PURSUER, [1.0])(counts)[0] == pytest.approx(0.5)  # capture + evader OOB
    assert win_share(Role.EVADER, [1.0])(counts)[0] == pytest.approx(0.5)  # escape + pursuer OOB
    assert win_share("pursuer", [0.5, 0.5])(np.array([[[1.0, 0, 0, 0], [0, 1.0, 0, 0]]]))[0] == 0.5


def test_distinct_profiles_counts_members_with_different_majority_outcomes() -> None:
    # 3 members x 2 opponents: members 0 and 2 capture then escape, member 1 escapes twice.
    counts = np.array([[[9, 1, 0, 0], [1, 9, 0, 0]],
                       [[1, 9, 0, 0], [0, 9, 1, 0]],
                       [[8, 2, 0, 0], [2, 8, 0, 0]]], dtype=np.float64).reshape(1, 6, 4)
    assert distinct_profiles(3, 2)(counts)[0] == 2
    assert distinct_profiles(3, 2)(np.repeat(counts, 5, axis=0)).tolist() == [2] * 5


@pytest.mark.parametrize(("shift", "expected"), [(0.3, "resolved: amspbh > amsdrl"),
                                                 (0.02, "not resolved at this scale"),
                                                 (-0.3, "resolved: amspbh < amsdrl")])
def test_a_difference_verdict_flips_as_its_interval_crosses_zero(shift: float, expected: str) -> None:
    statistic = win_share(Role.PURSUER, [1.0])
    base = [0.45, 0.5, 0.55]
    first = estimate("amspbh", "P vs APF", _cells([r + shift for r in base]), statistic, draws=1000)
    second = estimate("amsdrl", "P vs APF", _cells(base), statistic, draws=1000)
    result = difference(first, second)
    assert result.point == pytest.approx(shift, abs=1e-9)
    assert result.low <= result.point <= result.high
    assert result.verdict == expected
    if expected.startswith("resolved"):
        assert result.seeds_needed is None
    else:  # ~3 * (half-width / 0.02)^2 seeds per method
        half = (result.high - result.low) / 2
        assert result.seeds_needed == pytest.approx(3 * (half / 0.02) ** 2, abs=1)


def test_verdict_rule_and_seeds_to_resolve() -> None:
    assert verdict(0.01, 0.2, "A", "B", 3) == "resolved: A > B"
    assert verdict(-0.2, -0.01, "A", "B", 3) == "resolved: A < B"
    assert verdict(-0.1, 0.2, "A", "B", 3) == "not resolved at this scale"
    assert verdict(0.1, 0.2, "A", "B", 1).startswith("not resolved at this scale (one seed")
    # half-width 0.2 around 0.1 on 3 seeds: (0.2 / 0.1)^2 * 3 = 12 seeds bring it to 0.1
    assert seeds_to_resolve(0.1, -0.1, 0.3, 3) == 12
    assert seeds_to_resolve(0.0, -0.1, 0.1, 3) is None
    assert seeds_to_resolve(0.1, -0.1, 0.3, 1) is None
    assert seeds_to_resolve(0.3, 0.29, 0.31, 3) == 4  # never fewer than one more seed
    # RESULTS.md once printed ~236244147 for -0.00 [-0.26, +0.33]: past the cap no count is given
    assert seeds_to_resolve(-0.0001, -0.26, 0.33, 3) is None
    assert seeds_to_resolve(0.05, -0.5, 0.6, 3) is None  # 3 * 11^2 = 363 > MAX_PROJECTED_SEEDS
    assert seeds_to_resolve(0.1, -0.45, 0.65, 3) == 91  # ceil(3 * 5.5^2), under the cap


def test_an_unresolvable_difference_reads_so_in_the_markdown() -> None:
    from skyduel.reports.claims_markdown import _seeds_text
    from skyduel.reports.claims_statistics import MAX_PROJECTED_SEEDS, Difference

    tiny = Difference("E agent vs held-out", "amspbh", "amsdrl", -0.0001, -0.26, 0.33, 3)
    assert tiny.seeds_needed is None
    assert _seeds_text(tiny).startswith("not resolvable") and str(MAX_PROJECTED_SEEDS) in _seeds_text(tiny)
    near = Difference("P vs APF", "amspbh", "amsdrl", 0.1, -0.1, 0.3, 3)
    assert _seeds_text(near) == "~12"
    assert _seeds_text(Difference("P vs APF", "a", "b", 0.1, -0.1, 0.3, 1)) == "none: one seed"
    assert _seeds_text(Difference("P vs APF", "a", "b", 0.3, 0.1, 0.5, 3)) == ""


def test_paired_difference_of_the_same_runs_and_against_a_constant() -> None:
    statistic = win_share(Role.PURSUER, [1.0])
    late = estimate("amspbh", "late", _cells([0.2, 0.6, 0.4]), statistic, draws=1000)
    early = estimate("amspbh", "early", _cells([0.3, 0.7, 0.5]), statistic, draws=1000)
    paired = difference(late, early, paired=True)
    unpaired = difference(late, early)
    assert paired.point == pytest.approx(-0.1)
    assert paired.high - paired.low < unpaired.high - unpaired.low  # the seed spread cancels
    assert paired.verdict == "resolved: amspbh < amspbh"
    assert difference(late, 0.5).second == "0.5"
    other = estimate("amspbh", "other", {0: np.array([[1, 1, 0, 0]])}, statistic, draws=1000)
    with pytest.raises(ConfigError, match="same seeds"):
        difference(late, other, paired=True)


def test_estimate_refuses_empty_cells_naming_the_seed() -> None:
    with pytest.raises(ConfigError, match="seed 1: 'P vs APF' needs games"):
        estimate("amspbh", "P vs APF", {0: np.array([[1, 1, 0, 0]]), 1: np.array([[0, 0, 0, 0]])},
                 win_share(Role.PURSUER, [1.0]))


def test_a_cell_won_every_game_still_has_an_interval() -> None:
    cells = {seed: np.array([[256, 0, 0, 0]]) for seed in range(3)}  # Jeffreys posterior, not a 0-width draw
    low, high = estimate("amspbh", "P vs APF", cells, win_share(Role.PURSUER, [1.0]), draws=1000).interval()
    assert 0.98 < low < 1.0 and high == pytest.approx(1.0, abs=1e-3)


def test_the_worst_seed_follows_the_metric_direction() -> None:
    cells = _cells([0.2, 0.6, 0.4])
    rate = estimate("amspbh", "P vs APF", cells, win_share(Role.PURSUER, [1.0]), draws=200)
    exploited = estimate("amspbh", "P exploited, gen 2 agent (4M frames)", cells,
                         win_share(Role.PURSUER, [1.0]), draws=200)  # exploiter win rate: lower is better
    frame = estimates_frame([rate, exploited]).set_index("metric")
    assert frame.loc["P vs APF", ["min", "worst"]].tolist() == pytest.approx([0.2, 0.2])
    assert frame.loc["P exploited, gen 2 agent (4M frames)", ["min", "worst"]].tolist() == pytest.approx(
        [0.2, 0.6])
