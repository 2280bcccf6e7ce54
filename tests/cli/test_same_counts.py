"""Same seed, same counts: one matchup through every door that plays it gives identical outcome counts.

The doors: ``skyduel evaluate`` (in-process, on a process pool and on Ray), the runner's evaluation
(``QuadrotorWorld.evaluate``), egta's ``evaluate_missing`` with the quadrotor player, and the engine
itself. Under training conditions (random spawns, Table I randomization) the summed episode lengths differ
for any other draw, so the comparison would catch a door that seeds its games differently even when every
game ends in a capture.
"""

from __future__ import annotations

import json

import pytest

from skyduel.cli import main
from skyduel.egta import EmpiricalGame, evaluate_missing
from skyduel.game import (
    PURSUIT_EVASION,
    Matchup,
    play_first_episodes,
    pursuit_evasion_player,
    pursuit_evasion_setup,
)
from skyduel.oracles import make_policy
from skyduel.policy import Role
from skyduel.runner import Member, RunConfig
from skyduel.runner.quadrotor import QuadrotorWorld

SEED = 4
EPISODES = 5
CONDITION = "training"
PAIRS = (("frpn", "apf"), ("frpn", "circle"))
OUTCOMES = list(PURSUIT_EVASION.outcomes)


def _cli(capsys: pytest.CaptureFixture[str], pursuer: str, evader: str, *extra: str) -> tuple:
    """Counts and summed episode length that ``skyduel evaluate`` prints for one pair."""
    argv = ["evaluate", "--pursuer", pursuer, "--evader", evader, "--episodes", str(EPISODES), "--seed",
            str(SEED), "--condition", CONDITION, "--json", *extra]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    counts = tuple(summary["counts"][name] for name in OUTCOMES)
    return counts, round(summary["statistics"]["length"] * EPISODES)


def _by_pair(frame) -> dict[tuple[str, str], tuple]:
    """Counts and summed episode length per (pursuer, evader) of an entries frame."""
    return {(row["pursuer"], row["evader"]): (tuple(int(row[name]) for name in OUTCOMES),
                                              round(row["stat.length"]))
            for row in frame.to_dict("records")}


@pytest.fixture(scope="module")
def expected() -> dict[tuple[str, str], tuple]:
    """The engine's own counts: both pairs in one vectorized pass."""
    policies = {name: make_policy(name) for name in ("frpn", "apf", "circle")}
    factory, initial = pursuit_evasion_setup(condition=CONDITION)
    played = play_first_episodes(factory, policies, [Matchup(p, e, EPISODES) for p, e in PAIRS], seed=SEED,
                                 initial_conditions=initial)
    return _by_pair(played.entries())


def test_the_runner_and_egta_give_the_engine_counts(expected, tmp_path) -> None:
    world = QuadrotorWorld(RunConfig(seed=SEED), tmp_path)
    pairs = [(Member.handcrafted(Role.PURSUER, p), Member.handcrafted(Role.EVADER, e)) for p, e in PAIRS]
    assert _by_pair(world.evaluate(pairs, EPISODES, CONDITION, SEED)) == expected

    policies = {name: make_policy(name, 8, None, 99) for name in ("frpn", "apf", "circle")}
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for name, policy in policies.items():
        game.add_member(name=name, role=str(policy.role), kind="handcrafted")
    play = pursuit_evasion_player(condition=CONDITION)
    evaluate_missing(game, play, policies, episodes=EPISODES, seed=SEED, max_games=EPISODES)  # a chunk each
    table = game.entries()
    assert _by_pair(table[table[["pursuer", "evader"]].apply(tuple, axis=1).isin(PAIRS)]) == expected

    other = QuadrotorWorld(RunConfig(seed=SEED), tmp_path).evaluate(pairs, EPISODES, CONDITION, SEED + 1)
    assert _by_pair(other) != expected  # the seed matters: the comparison can fail


def test_skyduel_evaluate_gives_the_engine_counts(expected, capsys) -> None:
    for pursuer, evader in PAIRS:
        assert _cli(capsys, pursuer, evader) == expected[(pursuer, evader)]
    pursuer, evader = PAIRS[0]
    assert _cli(capsys, pursuer, evader, "--executor", "process", "--workers", "2") == expected[PAIRS[0]]


@pytest.mark.ray
def test_skyduel_evaluate_on_ray_gives_the_engine_counts(expected, ray_instance, capsys) -> None:
    pursuer, evader = PAIRS[0]
    assert _cli(capsys, pursuer, evader, "--executor", "ray") == expected[PAIRS[0]]
