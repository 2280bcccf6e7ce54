"""Behaviour of the handcrafted policies on the game (evaluation spawn, fixed seeds)."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.game import GameConfig, PursuitEvasionEnv, play_matchup
from skyduel.oracles import PathKind, PurePursuit, TrajectoryEvader, make_policy

GAMES = 256


def test_frpn_captures_hover_evaders() -> None:
    pursuer, evader = make_policy("frpn", GAMES, seed=0), make_policy("hover", GAMES, seed=1)
    result = play_matchup(pursuer, evader, GAMES, seed=0)
    assert result.counts["capture"] >= 0.95 * GAMES, result.counts


def test_frpn_captures_a_majority_of_circle_evaders() -> None:
    pursuer, evader = make_policy("frpn", GAMES, seed=0), make_policy("circle", GAMES, seed=1)
    result = play_matchup(pursuer, evader, GAMES, seed=1)
    assert result.counts["capture"] > 0.5 * GAMES, result.counts


def test_apf_survives_a_slow_pure_pursuit_pursuer() -> None:
    pursuer = PurePursuit(GAMES, max_speed=1.0)
    result = play_matchup(pursuer, make_policy("apf", GAMES, seed=1), GAMES, seed=2)
    assert result.counts["escape"] >= 0.9 * GAMES, result.counts
    assert result.statistics["duration"] == pytest.approx(GameConfig().horizon_s, rel=0.05)


@pytest.mark.parametrize("kind", [PathKind.HOVER, PathKind.CIRCLE, PathKind.LEMNISCATE])
def test_trajectory_evaders_track_within_five_centimetres_and_stay_inside(kind: PathKind) -> None:
    config = GameConfig()
    env = PursuitEvasionEnv(GAMES, config, seed=3, condition="evaluation")
    obs, _ = env.reset(seed=3)
    idle = make_policy("hover", GAMES, config, seed=0)  # a pursuer holding its spawn point
    evader = TrajectoryEvader(GAMES, config, seed=4, kinds=(kind,))
    low, high = np.asarray(config.arena_low), np.asarray(config.arena_high)
    squared = np.zeros(GAMES)
    steps = config.horizon_steps - 1  # the last step ends every game (timeout) and resets it
    for _ in range(steps):
        actions = {"pursuer": idle.act(obs["pursuer"]), "evader": evader.act(obs["evader"])}
        obs, _, terminated, truncated, _ = env.step(actions)
        assert not (terminated | truncated).any(), "a game ended before the timeout"
        position = obs["evader"][:, 15:18]
        assert ((position >= low) & (position <= high)).all(), "an evader left the arena"
        reference = evader.reference()[0]
        squared += ((position - reference) ** 2).sum(axis=1)
    rms = np.sqrt(squared / steps)
    assert rms.max() < 0.05, f"worst RMS tracking error {rms.max():.3f} m"


def test_mpc_pursuer_closes_in_on_hover_evaders() -> None:
    games = 2
    pursuer, evader = make_policy("mpc_pursuer", games, seed=0), make_policy("hover", games, seed=1)
    result = play_matchup(pursuer, evader, games, seed=4)
    assert result.counts["capture"] == games, result.counts


@pytest.mark.slow
def test_mpc_pursuer_captures_hover_evaders() -> None:
    games = 256  # the 256 games: ~2.5 min on one core of this machine (warm-started IPOPT)
    pursuer, evader = make_policy("mpc_pursuer", games, seed=0), make_policy("hover", games, seed=1)
    result = play_matchup(pursuer, evader, games, seed=5)
    assert result.counts["capture"] >= 0.95 * games, result.counts


@pytest.mark.slow
def test_mpc_evader_survives_a_slow_pure_pursuit_pursuer_and_stays_inside() -> None:
    games = 16
    result = play_matchup(PurePursuit(games, max_speed=1.0), make_policy("mpc_evader", games, seed=1), games,
                          seed=6)
    assert result.counts["evader_oob"] <= 0.1 * games, result.counts
    assert result.counts["escape"] >= 0.8 * games, result.counts


def test_frpn_and_trajectory_evaders_stay_inside_under_training_conditions() -> None:
    games = 128  # random spawns near walls and floor, Table I randomization (thrust-to-weight down to ~1.5)
    pursuer, evader = make_policy("frpn", games, seed=0), make_policy("trajectories", games, seed=1)
    result = play_matchup(pursuer, evader, games, seed=2, condition="training")
    assert result.counts["pursuer_oob"] <= 0.05 * games, result.counts
    assert result.counts["evader_oob"] == 0, result.counts
    assert result.counts["capture"] >= 0.9 * games, result.counts
