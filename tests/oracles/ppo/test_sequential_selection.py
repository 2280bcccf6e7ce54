"""Sequential checkpoint scoring (successive elimination): a clearly worse checkpoint stops after its first
round, the kept one is full scoring's when the gap is large, and the oracle records the rounds and games
it spent."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from skyduel.egta.intervals import wilson_interval
from skyduel.errors import ConfigError
from skyduel.oracles import make_policy
from skyduel.oracles.ppo import PPOConfig, PPOOracle
from skyduel.oracles.ppo.sequential import SequentialScorer, score_interval

ROUND_GAMES = 64
ROUNDS = 4  # 256 games per condition when a checkpoint is scored in full
TRUE_RATES = (0.55, 0.30, 0.90, 0.62, 0.88)
"""Win rates of five constructed checkpoints against a one-opponent mixture under two conditions."""


def _rounds(rate: float, checkpoint: int):
    """``play_round`` of a constructed checkpoint: binomial games of its true rate in two conditions (the
    same draws whatever the scorer, so full and sequential scoring see the same games)."""
    def play_round(index: int) -> tuple[np.ndarray, np.ndarray]:
        rng = np.random.default_rng([checkpoint, index])
        wins = rng.binomial(ROUND_GAMES, rate, size=(2, 1)).astype(np.float64)
        return wins, np.full((2, 1), float(ROUND_GAMES))
    return play_round


def _score_all(tolerance: float) -> tuple[SequentialScorer, list[dict]]:
    """Each constructed checkpoint plays its first round when saved, then the open ones race."""
    scorer = SequentialScorer(ROUNDS, [1.0], tolerance)
    for checkpoint, rate in enumerate(TRUE_RATES):
        scorer.add(_rounds(rate, checkpoint)(0))
    scorer.race(lambda checkpoint, index: _rounds(TRUE_RATES[checkpoint], checkpoint)(index))
    return scorer, [scorer.record(checkpoint) for checkpoint in range(len(TRUE_RATES))]


def test_clearly_worse_checkpoints_stop_early_and_the_choice_is_full_scorings() -> None:
    """The 0.30, 0.55 and 0.62 checkpoints (0.25 or more below the 0.90 one) play one round, the two
    near the best every round. Full scoring (a tolerance of 1 never resolves anyone worse) keeps the same
    checkpoint, on more games."""
    sequential, records = _score_all(tolerance=0.05)
    full, full_records = _score_all(tolerance=1.0)
    assert [record["rounds"] for record in records] == [1, 1, ROUNDS, 1, ROUNDS]
    assert [record["resolved_worse"] for record in records] == [True, True, False, True, False]
    assert all(record["rounds"] == ROUNDS for record in full_records)
    chosen = int(np.argmax([record["score"] for record in records]))
    assert chosen == int(np.argmax([record["score"] for record in full_records])) == 2
    assert full.games == 5 * ROUNDS * 2 * ROUND_GAMES  # 2,560 games
    assert sequential.games == (2 * ROUNDS + 3) * 2 * ROUND_GAMES  # 1,408 games: 45% fewer
    for record, whole in zip(records, full_records, strict=True):  # the same games while both play
        assert (record["wins"] <= whole["wins"]).all()
        if record["rounds"] == ROUNDS:
            np.testing.assert_array_equal(record["wins"], whole["wins"])


def test_a_dropped_checkpoint_is_never_one_the_rules_keep() -> None:
    """A checkpoint resolved worse scores more than the tolerance below the best one left open."""
    _, records = _score_all(tolerance=0.05)
    best = max(record["score"] for record in records if not record["resolved_worse"])
    assert all(record["score"] < best - 0.05 for record in records if record["resolved_worse"])


def test_interval_of_a_pooled_score_is_the_wilson_interval_of_the_pooled_games() -> None:
    """Equal games per condition, one opponent: the score is the pooled rate, the interval Wilson's on
    the pooled counts; with opponent weights the effective games shrink (a wider interval)."""
    wins, games = np.array([[50.0], [40.0]]), np.array([[64.0], [64.0]])
    score, low, high = score_interval(wins, games, [1.0])
    expected = wilson_interval(90, 128)
    assert score == pytest.approx(90 / 128) and (low, high) == pytest.approx(expected)
    split_wins, split_games = np.array([[30.0, 20.0], [25.0, 15.0]]), np.array([[32.0, 32.0], [32.0, 32.0]])
    weighted, low_w, high_w = score_interval(split_wins, split_games, [0.9, 0.1])
    rates = split_wins / split_games
    assert weighted == pytest.approx(float(np.mean(rates @ np.array([0.9, 0.1]))))
    assert high_w - low_w > high - low


def test_sequential_fields_are_checked_and_default_off() -> None:
    """Off by default (the quick default's selection unchanged); round games and confidence are bounded."""
    config = PPOConfig.cpu()
    assert config.selection_sequential is False
    with pytest.raises(ConfigError, match="selection_round_games"):
        dataclasses.replace(config, selection_round_games=0)
    with pytest.raises(ConfigError, match="selection_confidence"):
        dataclasses.replace(config, selection_confidence=1.0)


@pytest.mark.parametrize("rule", ["mixture", "mixture_then_worst"])
def test_oracle_records_rounds_and_games_spent(rule: str) -> None:
    """With sequential scoring the selection record counts every checkpoint's rounds, and the games spent
    are exactly those rounds (two conditions, 16 games each); the kept checkpoint was never dropped, and
    every checkpoint still open played all its rounds."""
    config = dataclasses.replace(PPOConfig.cpu(), actor_hidden=(16,), critic_hidden=(16,), num_envs=16,
                                 rollout_steps=8, num_mini_batches=2, selection_points=3, selection_games=32,
                                 selection_round_games=16, selection_sequential=True, selection_rule=rule,
                                 selection_conditions=("training", "evaluation"))
    oracle = PPOOracle(config, progress=False, tensorboard=False)
    judges = [make_policy("hover", 32, None, 4), make_policy("circle", 32, None, 5)]
    opponents = [make_policy("hover", 16, None, 1), make_policy("circle", 16, None, 2)]
    policy = oracle.train("pursuer", opponents, [0.3, 0.7], frames=3 * 128, seed=2,
                          selection_opponents=judges)
    selection = policy.agent_state["metadata"]["selection"]
    candidates = selection["candidates"]
    assert selection["sequential"] is True and len(candidates) == 3
    assert all(candidate["rounds"] in (1, 2) for candidate in candidates)
    assert selection["games"] == sum(candidate["rounds"] for candidate in candidates) * 16 * 2
    kept = next(candidate for candidate in candidates if candidate["frames"] == selection["frames"])
    assert not kept["resolved_worse"]
    assert all(candidate["rounds"] == 2 for candidate in candidates if not candidate["resolved_worse"])


def test_the_batched_race_plays_the_same_rounds_as_the_one_by_one_race() -> None:
    """``race_batched`` asks for each round once, for exactly the checkpoints the one-by-one race plays,
    and ends with the same records; a wrong number of results is refused."""
    one_by_one, records = _score_all(tolerance=0.05)
    batched = SequentialScorer(ROUNDS, [1.0], 0.05)
    for checkpoint, rate in enumerate(TRUE_RATES):
        batched.add(_rounds(rate, checkpoint)(0))
    calls: list[tuple[list[int], int]] = []

    def play_rounds(indices: list[int], round_index: int) -> list:
        calls.append((list(indices), round_index))
        return [_rounds(TRUE_RATES[index], index)(round_index) for index in indices]

    batched.race_batched(play_rounds)
    assert [round_index for _, round_index in calls] == list(range(1, ROUNDS))
    assert calls[0][0] == [2, 4]  # the three resolved worse after round 0 play no more
    for index, record in enumerate(records):
        again = batched.record(index)
        assert again["rounds"] == record["rounds"] and again["resolved_worse"] == record["resolved_worse"]
        np.testing.assert_array_equal(again["wins"], record["wins"])
    assert batched.games == one_by_one.games
    with pytest.raises(ValueError, match="returned 1 results for 2 checkpoints"):
        fresh = SequentialScorer(ROUNDS, [1.0], 0.05)
        for checkpoint, rate in enumerate(TRUE_RATES):
            fresh.add(_rounds(rate, checkpoint)(0))
        fresh.race_batched(lambda indices, round_index: [_rounds(0.9, 0)(round_index)])
