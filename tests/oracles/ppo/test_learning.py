"""Learning checks on the real game with the ``cpu`` preset (slow: minutes on 2 cores).

A pursuer trained from scratch against the trajectory evaders must capture hover evaders in >= 90% of 256
evaluation games; an evader trained against FRPN must survive (escape or pursuer out of bounds) >= 80%; a
pursuer cloned from FRPN by DAgger must capture the handcrafted evaders close to FRPN itself.
``benchmarks/ppo.py --learning`` runs the same procedure and prints the frames and wall time it took.

Budgets (override with SKYDUEL_PPO_PURSUER_FRAMES / SKYDUEL_PPO_EVADER_FRAMES) come from runs on the shared
2-core machine: the cpu-preset pursuer trained against the trajectory mix (seed 0, this exact setup) first
captured >= 90% of the 256 hover evaluation games after 6.39M frames (100% from then on to 7.1M), so it
gets 8M here (this test then passed: 8.06M frames in 364 s, load average ~2-3). The evader against
FRPN trains on 512 games (see EVADER_ENVS below): 6M frames, one measured run of 5M reached 0.87.

"""

from __future__ import annotations

import dataclasses
import os

import pytest

from skyduel.oracles.ppo import PPOOracle, preset

PURSUER_FRAMES = int(os.environ.get("SKYDUEL_PPO_PURSUER_FRAMES", 8_000_000))
EVADER_FRAMES = int(os.environ.get("SKYDUEL_PPO_EVADER_FRAMES", 6_000_000))
# The evader learns from 512 games (more updates per frame, as the quick default): with the preset's
# 1024 it first survived >= 80% of the 256 evaluation games after 10.1M frames; with 512 games, seed 0,
# 5M frames gave 0.87 (17 captures, 108 escapes, 114 FRPN out of bounds, 17 evader out of bounds).
EVADER_ENVS = 512


def _train(role: str, opponent: str):
    from skyduel.oracles import make_policy

    frames = PURSUER_FRAMES if role == "pursuer" else EVADER_FRAMES
    config = dataclasses.replace(preset("cpu"), frames=frames)
    if role == "evader":
        config = dataclasses.replace(config, num_envs=EVADER_ENVS)
    oracle = PPOOracle(config, progress=False, tensorboard=False)
    return oracle.best_response(role, [make_policy(opponent, config.num_envs, None, 1)], [1.0], seed=0)


@pytest.mark.slow
@pytest.mark.timeout(1800)  # ~6-10 min for 8M frames on 2 shared cores; the suite default is 600 s
def test_pursuer_from_scratch_captures_hover_evaders():
    from skyduel.oracles import make_policy, play_matchup

    pursuer = _train("pursuer", "trajectories")
    result = play_matchup(pursuer, make_policy("hover", 256, None, 7), 256, seed=7)
    assert result.counts["capture"] / result.episodes >= 0.9, result.counts


@pytest.mark.slow
@pytest.mark.timeout(2400)  # 6M frames: ~5-10 min on 2 shared cores
def test_evader_from_scratch_survives_frpn():
    from skyduel.oracles import make_policy, play_matchup

    evader = _train("evader", "frpn")
    result = play_matchup(make_policy("frpn", 256, None, 7), evader, 256, seed=7)
    assert result.evader_win_rate >= 0.8, result.counts


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_pursuer_cloned_from_frpn_captures_every_handcrafted_evader():
    """The quick default's generation-0 pursuer oracle without its PPO part: DAgger of FRPN against the
    trajectory and APF evaders (about 1 minute). Measured here, seed 0 (256 evaluation games each):
    hover 1.00, circle 1.00, lemniscate 1.00, APF 0.84; FRPN itself gets 1.00 / 1.00 / 1.00 / 0.92."""
    from skyduel.oracles import make_policy, play_matchup
    from skyduel.oracles.imitation import ImitationOracle

    opponents = [make_policy(name, 512, None, index) for index, name in enumerate(("trajectories", "apf"))]
    pursuer, _ = ImitationOracle("frpn", ppo_config=preset("cpu")).train("pursuer", opponents,
                                                                                [0.5, 0.5], seed=0)
    bounds = {"hover": 0.95, "circle": 0.95, "lemniscate": 0.9, "apf": 0.7}
    for name, bound in bounds.items():
        result = play_matchup(pursuer, make_policy(name, 256, None, 7), 256, seed=7)
        assert result.pursuer_win_rate >= bound, (name, result.counts)
