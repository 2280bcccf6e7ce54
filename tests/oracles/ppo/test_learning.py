"""Learning checks on the real game with the ``cpu`` preset (slow: minutes on 2 cores).

A pursuer trained from scratch against the trajectory evaders must capture hover evaders in >= 90% of 256
evaluation games; an evader trained against FRPN must survive (escape or pursuer out of bounds) >= 80%.
``benchmarks/ppo.py --learning`` runs the same procedure and prints the frames and wall time it took.

Budgets (override with SKYDUEL_PPO_PURSUER_FRAMES / SKYDUEL_PPO_EVADER_FRAMES) come from runs on the shared
2-core machine: a cpu-preset pursuer trained against hover evaders alone captured 100% of 256 evaluation
games after 3.7M frames; against the trajectory mix it approached to ~0.2 m (median closest distance) after
5M frames, so it gets 12M here. The evader against FRPN was still at a 25-40% evaluation survival rate
after 6.4M frames, so it gets 20M. Neither budget has yet been verified to pass end to end.
"""

from __future__ import annotations

import dataclasses
import os

import pytest

pytest.importorskip("skyduel.game")

from skyduel.oracles.ppo import PPOOracle, preset

PURSUER_FRAMES = int(os.environ.get("SKYDUEL_PPO_PURSUER_FRAMES", 12_000_000))
EVADER_FRAMES = int(os.environ.get("SKYDUEL_PPO_EVADER_FRAMES", 20_000_000))


def _train(role: str, opponent: str):
    from skyduel.oracles import make_policy

    frames = PURSUER_FRAMES if role == "pursuer" else EVADER_FRAMES
    config = dataclasses.replace(preset("cpu"), frames=frames)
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
