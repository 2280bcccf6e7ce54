"""Learning checks on the real game with the ``cpu`` preset (slow: minutes on 2 cores).

A pursuer trained from scratch against the trajectory evaders must capture hover evaders in >= 90% of 256
evaluation games; an evader trained against FRPN must survive (escape or pursuer out of bounds) >= 80%.
``benchmarks/ppo.py --learning`` runs the same procedure and prints the frames and wall time it took.
"""

from __future__ import annotations

import dataclasses
import os

import pytest

pytest.importorskip("skyduel.game")

from skyduel.oracles.ppo import PPOOracle, preset

FRAMES = int(os.environ.get("SKYDUEL_PPO_LEARNING_FRAMES", 6_000_000))


def _train(role: str, opponent: str):
    from skyduel.oracles import make_policy

    config = dataclasses.replace(preset("cpu"), frames=FRAMES)
    oracle = PPOOracle(config, progress=False, tensorboard=False)
    return oracle.best_response(role, [make_policy(opponent, config.num_envs, None, 1)], [1.0], seed=0)


@pytest.mark.slow
def test_pursuer_from_scratch_captures_hover_evaders():
    from skyduel.oracles import make_policy
    from skyduel.oracles.ppo.evaluation import outcome_rates, play_games

    pursuer = _train("pursuer", "trajectories")
    rates = outcome_rates(play_games(pursuer, make_policy("hover", 256, None, 7), 256, seed=7))
    assert rates["capture"] >= 0.9, rates


@pytest.mark.slow
def test_evader_from_scratch_survives_frpn():
    from skyduel.oracles import make_policy
    from skyduel.oracles.ppo.evaluation import outcome_rates, play_games

    evader = _train("evader", "frpn")
    rates = outcome_rates(play_games(make_policy("frpn", 256, None, 7), evader, 256, seed=7))
    assert rates["evader_win"] >= 0.8, rates
