"""Both scoring conditions in one batched game: every game's outcome and opponent equal the
one-condition-at-a-time scoring's (handcrafted policies, so nothing depends on a trained network)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from skyduel.oracles import make_policy
from skyduel.oracles.ppo import PPOConfig, PPOOracle
from skyduel.oracles.ppo.selection import (
    _first_outcomes,
    condition_outcomes,
    mixture_win_rate,
    opponent_win_rates,
)
from skyduel.policy import Role

CONDITIONS = ("training", "evaluation")
CASES = [("pursuer", ("frpn", 0), (("hover", 4), ("circle", 5), ("lemniscate", 6), ("apf", 7))),
         ("evader", ("apf", 1), (("frpn", 3),))]


def _policies(me: tuple[str, int], judges: tuple[tuple[str, int], ...], games: int) -> tuple:
    """Fresh handcrafted policies (stateful ones start clean)."""
    opponents = [make_policy(name, games, None, seed) for name, seed in judges]
    return make_policy(me[0], games, None, me[1]), opponents


@pytest.mark.parametrize(("role", "me", "judges"), CASES)
def test_batched_conditions_play_the_same_games(role: str, me: tuple, judges: tuple) -> None:
    """Game by game, the batched scoring's outcomes and drawn opponents equal each condition played alone;
    the opponents are reused for a second batched scoring, as the oracle reuses them for every checkpoint."""
    games, seed = 40, 11
    policy, opponents = _policies(me, judges, games)
    probabilities = np.full(len(opponents), 1.0 / len(opponents))
    batched = condition_outcomes(policy, role, opponents, probabilities, games, seed, None, CONDITIONS)
    again = condition_outcomes(_policies(me, judges, games)[0], role, opponents, probabilities, games, seed,
                               None, CONDITIONS)
    for index, condition in enumerate(CONDITIONS):
        alone_policy, alone_opponents = _policies(me, judges, games)
        outcome, opponent = _first_outcomes(alone_policy, role, alone_opponents, probabilities, games, seed,
                                            None, condition)
        np.testing.assert_array_equal(batched[index][0], outcome)
        np.testing.assert_array_equal(batched[index][1], opponent)
        np.testing.assert_array_equal(again[index][0], outcome)
        assert (outcome != 0).all()  # every first episode ended


@pytest.mark.parametrize("rule", ["mixture", "mixture_then_worst"])
def test_oracle_score_equals_the_two_separate_scorings(rule: str) -> None:
    """The oracle's checkpoint score (one batched call) equals the mean of the two conditions scored one
    after the other, for both selection rules."""
    config = dataclasses.replace(PPOConfig.cpu(), selection_conditions=CONDITIONS, selection_rule=rule,
                                 selection_games=32)
    oracle = PPOOracle(config, progress=False, tensorboard=False)
    judges = [make_policy("hover", 32, None, 4), make_policy("circle", 32, None, 5)]
    actor = make_policy("frpn", 32, None, 0)
    record = oracle._score(actor, Role.PURSUER, judges, [0.3, 0.7], seed=2)
    if rule == "mixture":
        separate = [mixture_win_rate(make_policy("frpn", 32, None, 0), "pursuer", judges, [0.3, 0.7], 32, 2,
                                     None, condition) for condition in CONDITIONS]
        assert record["win_rate"] == pytest.approx(np.mean(separate), abs=1e-12)
        return
    separate = np.array([opponent_win_rates(make_policy("frpn", 32, None, 0), "pursuer", judges, 32, 2, None,
                                            condition)[0] for condition in CONDITIONS])
    rates = np.nanmean(separate, axis=0)
    assert list(record["opponents"].values()) == pytest.approx(list(rates), abs=1e-12)
    assert record["worst_win_rate"] == pytest.approx(float(np.min(rates)), abs=1e-12)
    assert record["win_rate"] == pytest.approx(float(np.dot([0.3, 0.7], rates)), abs=1e-12)


def test_network_actors_play_the_same_games_batched() -> None:
    """Untrained network actors (the learner and a learned opponent beside a handcrafted one) give the same
    outcomes batched as alone: the actors' row results do not depend on the batch they are in."""
    from skyduel.oracles.ppo import PPO, NeuralPolicy
    from skyduel.oracles.ppo.networks import DeterministicActor

    config = PPOConfig.cpu()

    def actor(role: str, seed: int) -> NeuralPolicy:
        return NeuralPolicy(DeterministicActor(PPO(24, 4, config, seed=seed).model), role, f"net{seed}")

    def policies() -> tuple:
        return actor("pursuer", 1), [make_policy("trajectories", 64, None, 4), actor("evader", 2)]

    policy, opponents = policies()
    batched = condition_outcomes(policy, "pursuer", opponents, [0.5, 0.5], 64, 7, None, CONDITIONS)
    for index, condition in enumerate(CONDITIONS):
        alone_policy, alone_opponents = policies()
        outcome, opponent = _first_outcomes(alone_policy, "pursuer", alone_opponents, [0.5, 0.5], 64, 7, None,
                                            condition)
        np.testing.assert_array_equal(batched[index][0], outcome)
        np.testing.assert_array_equal(batched[index][1], opponent)


def test_several_policies_in_one_game_play_what_each_plays_alone() -> None:
    """``batched_condition_outcomes``: two learners (handcrafted and an untrained network) on the same
    games in one env get, game by game, the outcomes and opponents each gets alone."""
    from skyduel.oracles.ppo import PPO, NeuralPolicy
    from skyduel.oracles.ppo.networks import DeterministicActor
    from skyduel.oracles.ppo.selection import batched_condition_outcomes

    config = PPOConfig.cpu()

    def learners() -> list:
        net = NeuralPolicy(DeterministicActor(PPO(24, 4, config, seed=1).model), "pursuer", "net1")
        return [make_policy("frpn", 32, None, 0), net]

    def judges() -> list:
        return [make_policy("trajectories", 32, None, 4), make_policy("apf", 32, None, 5)]

    opponents = judges()
    batched = batched_condition_outcomes(learners(), "pursuer", opponents, [0.4, 0.6], 32, 9, None,
                                         CONDITIONS)
    assert len(batched) == 2 and all(len(per_condition) == 2 for per_condition in batched)
    for learner, per_condition in zip(learners(), batched, strict=True):
        alone = condition_outcomes(learner, "pursuer", judges(), [0.4, 0.6], 32, 9, None, CONDITIONS)
        for (outcome, opponent), (alone_outcome, alone_opponent) in zip(per_condition, alone, strict=True):
            np.testing.assert_array_equal(outcome, alone_outcome)
            np.testing.assert_array_equal(opponent, alone_opponent)
    assert not np.array_equal(batched[0][0][0], batched[1][0][0])  # two learners, not one copy


@pytest.mark.parametrize("rule", ["mixture", "mixture_then_worst"])
def test_a_sequential_round_of_several_checkpoints_equals_their_rounds_one_by_one(rule: str) -> None:
    """The oracle's batched round (the race after training) gives each checkpoint the counts of its round
    played alone, for both rules."""
    config = dataclasses.replace(PPOConfig.cpu(), selection_conditions=CONDITIONS, selection_rule=rule,
                                 selection_sequential=True, selection_round_games=16)
    oracle = PPOOracle(config, progress=False, tensorboard=False)

    def actors() -> list:
        return [make_policy("frpn", 16, None, 0), make_policy("pure_pursuit", 16, None, 1)]

    judges = [make_policy("hover", 16, None, 4), make_policy("circle", 16, None, 5)]
    batched = oracle._play_rounds(actors(), Role.PURSUER, judges, [0.3, 0.7], seed=2, index=1)
    for actor, (wins, games) in zip(actors(), batched, strict=True):
        alone_wins, alone_games = oracle._play_round(actor, Role.PURSUER, judges, [0.3, 0.7], seed=2, index=1)
        np.testing.assert_array_equal(wins, alone_wins)
        np.testing.assert_array_equal(games, alone_games)
