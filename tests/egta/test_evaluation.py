"""egta's evaluate_missing on a fake vectorized game: chunking, top-ups, executors, the PSRO evaluator."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from skyduel.egta import EmpiricalGame, EmpiricalGameError
from skyduel.egta.evaluation import Matchup, MatchupEvaluator, chunk_matchups, evaluate_missing
from skyduel.egta.executor import ProcessExecutor
from skyduel.game import PURSUIT_EVASION, MatchupPlayer
from tests.egta.fake_env import FakePolicy, fake_env_factory, fake_initial_conditions

PLAY = MatchupPlayer(fake_env_factory, fake_initial_conditions)


def _policies() -> dict[str, FakePolicy]:
    pursuers = {f"P{k}": FakePolicy(f"P{k}", "pursuer", s) for k, s in enumerate((-0.3, 0.0, 0.3))}
    evaders = {f"E{k}": FakePolicy(f"E{k}", "evader", s) for k, s in enumerate((-0.2, 0.2))}
    return {**pursuers, **evaders}


def _game(policies: dict[str, FakePolicy]) -> EmpiricalGame:
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for name, policy in policies.items():
        game.add_member(name=name, role=policy.role, kind="handcrafted")
    return game


def test_evaluate_missing_chunks_merges_and_tops_up() -> None:
    policies = _policies()
    chunked, whole = _game(policies), _game(policies)
    evaluate_missing(chunked, PLAY, policies, episodes=50, seed=3, max_games=120)
    evaluate_missing(whole, PLAY, policies, episodes=50, seed=3)
    pd.testing.assert_frame_equal(chunked.entries().sort_values(["pursuer", "evader"]).reset_index(drop=True),
                                  whole.entries().sort_values(["pursuer", "evader"]).reset_index(drop=True))
    assert chunked.missing(50) == []
    added = evaluate_missing(chunked, PLAY, policies, episodes=80, seed=3)
    assert (added["episodes"] == 30).all() and len(added) == 6
    assert (chunked.episode_counts().to_numpy() == 80).all()
    rates = chunked.win_rates()
    # Stronger pursuers win more often against every evader; stronger evaders lose less.
    assert (np.diff(rates.to_numpy(), axis=0) > 0).all()
    assert (rates["E0"] > rates["E1"]).all()


def test_process_executor_gives_the_same_table() -> None:
    policies = _policies()
    local, pooled = _game(policies), _game(policies)
    evaluate_missing(local, PLAY, policies, episodes=20, seed=1, max_games=40)
    with ProcessExecutor(max_workers=2, mp_context="fork") as executor:
        evaluate_missing(pooled, PLAY, policies, episodes=20, seed=1, max_games=40, executor=executor)
    key = ["pursuer", "evader"]
    pd.testing.assert_frame_equal(local.entries().sort_values(key).reset_index(drop=True),
                                  pooled.entries().sort_values(key).reset_index(drop=True))


def test_psro_evaluator_and_errors() -> None:
    policies = _policies()
    evaluator = MatchupEvaluator(PLAY, PURSUIT_EVASION, episodes=10, seed=0)
    game = evaluator.new_empirical_game()
    assert game.scheme == PURSUIT_EVASION and game.roles == ("pursuer", "evader")
    for name, policy in policies.items():
        game.add_member(name=name, role=policy.role)
    evaluator.evaluate(game, policies)
    assert game.missing(10) == []
    game.add_member(name="E9", role="evader")
    with pytest.raises(EmpiricalGameError, match=r"no policy given for members \['E9'\]"):
        evaluate_missing(game, PLAY, policies, episodes=10)


def test_chunking_keeps_matchups_whole() -> None:
    matchups = [Matchup("a", "x", 5), Matchup("b", "x", 7), Matchup("c", "x", 20), Matchup("d", "x", 1)]
    chunks = chunk_matchups(matchups, 10)
    assert [[m.pursuer for m in chunk] for chunk in chunks] == [["a"], ["b"], ["c"], ["d"]]
    packed = chunk_matchups(matchups, 12)
    assert [[m.pursuer for m in chunk] for chunk in packed] == [["a", "b"], ["c"], ["d"]]
