"""OpponentMixtureEnv: opponent draws follow the mixture, one batched call per opponent per step."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chisquare

from skyduel.game import OpponentMixtureEnv, Outcome, PursuitEvasionEnv
from tests.game.helpers import HOVER_THRUST, ConstantPolicy, hover_actions


def _build_mixture(num: int, probabilities: list[float], seed: int = 0
                   ) -> tuple[OpponentMixtureEnv, list[ConstantPolicy]]:
    opponents = [ConstantPolicy(f"evader-{k}", "evader", [0.1 * k, 0.0, 0.0, HOVER_THRUST])
                 for k in range(len(probabilities))]
    env = PursuitEvasionEnv(num, seed=seed, condition="training")
    return OpponentMixtureEnv(env, "pursuer", opponents, probabilities, seed=seed), opponents


def test_draws_follow_the_probabilities() -> None:
    probabilities = [0.5, 0.3, 0.2]
    mixture, _ = _build_mixture(500, probabilities)
    counts = np.zeros(3)
    for seed in range(8):  # 8 full resets of 500 games: 4000 draws
        _, info = mixture.reset(seed=seed)
        counts += np.bincount(info["opponent"], minlength=3)
    result = chisquare(counts, np.array(probabilities) * counts.sum())
    assert result.pvalue > 1e-3, (counts, result)
    # Autoresets draw too: the opponents of the games that restarted follow the same mixture.
    redrawn = np.zeros(3)
    actions = hover_actions(500)
    for _ in range(150):
        _, _, _, _, info = mixture.step(actions)
        done = info["outcome"] != Outcome.RUNNING
        redrawn += np.bincount(mixture.assignment[done], minlength=3)
        np.testing.assert_array_equal(info["episode"]["opponent"], info["opponent"][info["episode"]["index"]])
    assert redrawn.sum() > 300
    assert chisquare(redrawn, np.array(probabilities) * redrawn.sum()).pvalue > 1e-3


def test_each_opponent_is_called_once_per_step_on_its_games() -> None:
    mixture, opponents = _build_mixture(64, [0.25, 0.25, 0.5], seed=1)
    mixture.reset()
    for k, opponent in enumerate(opponents):
        assert sum(int(mask.sum()) for mask in opponent.reset_calls) == int((mixture.assignment == k).sum())
        opponent.act_calls.clear()
    actions = hover_actions(64)
    for step in range(1, 41):
        assigned = mixture.assignment.copy()
        _, _, _, _, info = mixture.step(actions)
        for k, opponent in enumerate(opponents):
            assert len(opponent.act_calls) == step
            np.testing.assert_array_equal(opponent.act_calls[-1], np.flatnonzero(assigned == k))
        np.testing.assert_array_equal(info["opponent"], assigned)


def test_bad_mixtures_are_rejected() -> None:
    env = PursuitEvasionEnv(4, seed=0)
    evader = ConstantPolicy("e", "evader", [0, 0, 0, 0])
    with pytest.raises(ValueError, match="sum to 1"):
        OpponentMixtureEnv(env, "pursuer", [evader, evader], [0.5, 0.6])
    with pytest.raises(ValueError, match="one entry per opponent"):
        OpponentMixtureEnv(env, "pursuer", [evader], [0.5, 0.5])
    with pytest.raises(ValueError, match=">= 0"):
        OpponentMixtureEnv(env, "pursuer", [evader, evader], [1.5, -0.5])
    with pytest.raises(ValueError, match="needs evader opponents"):
        OpponentMixtureEnv(env, "pursuer", [ConstantPolicy("p", "pursuer", [0, 0, 0, 0])], [1.0])
    with pytest.raises(RuntimeError, match="before reset"):
        OpponentMixtureEnv(env, "pursuer", [evader], [1.0]).step(hover_actions(4))
