"""Learning checks on the real game with the ``cpu`` preset (slow: minutes on 2 cores).

A pursuer trained from scratch against the trajectory evaders must capture hover evaders in >= 90% of 256
evaluation games; an evader trained against FRPN must survive (escape or pursuer out of bounds) >= 80%.
``benchmarks/ppo.py --learning`` runs the same procedure and prints the frames and wall time it took.

Budgets (override with SKYDUEL_PPO_PURSUER_FRAMES / SKYDUEL_PPO_EVADER_FRAMES) come from runs on the shared
2-core machine: the cpu-preset pursuer trained against the trajectory mix (seed 0, this exact setup) first
captured >= 90% of the 256 hover evaluation games after 6.39M frames (100% from then on to 7.1M), so it
gets 8M here (this test then passed: 8.06M frames in 364 s, load average ~2-3). The evader against
FRPN (seed 0, trained in three resumed segments of one agent) first
survived >= 80% of the 256 evaluation games after 10.1M frames and was at 70-96% (mostly >= 83%) in every
evaluation up to 14.2M, about a third of them FRPN leaving the arena, so it gets 14M here; a single
uninterrupted run has not completed here yet: its one attempt hit the 600 s default timeout (the
first 8.6M frames also predate the cascade fix 6c1c068 that changed FRPN's thrust saturation; the last
segment ran after it).

"""

from __future__ import annotations

import dataclasses
import os

import pytest

pytest.importorskip("skyduel.game")

from skyduel.oracles.ppo import PPOOracle, preset

PURSUER_FRAMES = int(os.environ.get("SKYDUEL_PPO_PURSUER_FRAMES", 8_000_000))
EVADER_FRAMES = int(os.environ.get("SKYDUEL_PPO_EVADER_FRAMES", 14_000_000))


def _train(role: str, opponent: str):
    from skyduel.oracles import make_policy

    frames = PURSUER_FRAMES if role == "pursuer" else EVADER_FRAMES
    config = dataclasses.replace(preset("cpu"), frames=frames)
    oracle = PPOOracle(config, progress=False, tensorboard=False)
    return oracle.best_response(role, [make_policy(opponent, config.num_envs, None, 1)], [1.0], seed=0)


@pytest.mark.slow
@pytest.mark.timeout(1800)  # ~6-10 min for 8M frames on 2 shared cores; the suite default is 600 s
def test_pursuer_from_scratch_captures_hover_evaders():
    from skyduel.oracles import make_policy
    from skyduel.oracles.ppo.evaluation import outcome_rates, play_games

    pursuer = _train("pursuer", "trajectories")
    rates = outcome_rates(play_games(pursuer, make_policy("hover", 256, None, 7), 256, seed=7))
    assert rates["capture"] >= 0.9, rates


@pytest.mark.slow
@pytest.mark.timeout(2400)  # 14M frames: ~11-20 min on 2 shared cores
def test_evader_from_scratch_survives_frpn():
    from skyduel.oracles import make_policy
    from skyduel.oracles.ppo.evaluation import outcome_rates, play_games

    evader = _train("evader", "frpn")
    rates = outcome_rates(play_games(make_policy("frpn", 256, None, 7), evader, 256, seed=7))
    assert rates["evader_win"] >= 0.8, rates
