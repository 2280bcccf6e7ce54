"""The evaluation engine on a fake vectorized game: layout independence, chunking, top-ups, batching."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from skyduel.egta import EmpiricalGame, EmpiricalGameError
from skyduel.egta.evaluation import (
    Matchup,
    PursuitEvasionEvaluator,
    chunk_matchups,
    evaluate_matchups,
    evaluate_missing,
)
from skyduel.egta.executor import ProcessExecutor
from tests.egta.fake_env import FakeDuelEnv, FakePolicy, fake_env_factory, fake_initial_conditions

OUTCOMES = ["capture", "escape", "pursuer_oob", "evader_oob"]


def _policies() -> dict[str, FakePolicy]:
    pursuers = {f"P{k}": FakePolicy(f"P{k}", "pursuer", s) for k, s in enumerate((-0.3, 0.0, 0.3))}
    evaders = {f"E{k}": FakePolicy(f"E{k}", "evader", s) for k, s in enumerate((-0.2, 0.2))}
    return {**pursuers, **evaders}


def _game(policies: dict[str, FakePolicy]) -> EmpiricalGame:
    game = EmpiricalGame()
    for name, policy in policies.items():
        game.add_member(name=name, role=policy.role, kind="handcrafted")
    return game


def _run(matchups: list[Matchup], seed: int = 7) -> pd.DataFrame:
    frame = evaluate_matchups(fake_env_factory, _policies(), matchups, seed=seed,
                              initial_conditions=fake_initial_conditions)
    return frame.sort_values(["pursuer", "evader"]).reset_index(drop=True)


def test_results_do_not_depend_on_batch_layout() -> None:
    a, b, c = Matchup("P0", "E0", 40), Matchup("P2", "E1", 25), Matchup("P1", "E0", 33)
    together = _run([a, b, c])
    alone = pd.concat([_run([a]), _run([b]), _run([c])]).sort_values(["pursuer", "evader"])
    reordered = _run([c, a, b])
    pd.testing.assert_frame_equal(together, alone.reset_index(drop=True))
    pd.testing.assert_frame_equal(together, reordered)
    assert not together.equals(_run([a, b, c], seed=8))  # the seed does matter
    assert (together[OUTCOMES].sum(axis=1) == together["episodes"]).all()
    # capture_closing_speed is 1.5 for every capture and NaN otherwise: NaN counts as 0 in the sum.
    np.testing.assert_allclose(together["stat.capture_closing_speed"], 1.5 * together["capture"])


def test_one_batched_act_call_per_policy_per_step() -> None:
    policies = _policies()
    matchups = [Matchup("P0", "E0", 30), Matchup("P0", "E1", 30), Matchup("P1", "E1", 30)]
    evaluate_matchups(fake_env_factory, policies, matchups, seed=0,
                      initial_conditions=fake_initial_conditions)
    # Games last at most 4 steps, so each policy is asked at most 4 times in total, batched over its rows.
    for name in ("P0", "P1", "E0", "E1"):
        assert 1 <= policies[name].calls <= 4
    assert policies["P0"].rows_seen > 60  # many rows per call
    assert policies["P2"].calls == 0


def test_evaluate_missing_chunks_merges_and_tops_up() -> None:
    policies = _policies()
    chunked, whole = _game(policies), _game(policies)
    evaluate_missing(chunked, fake_env_factory, policies, episodes=50, seed=3,
                     initial_conditions=fake_initial_conditions, max_games=120)
    evaluate_missing(whole, fake_env_factory, policies, episodes=50, seed=3,
                     initial_conditions=fake_initial_conditions)
    pd.testing.assert_frame_equal(chunked.entries().sort_values(["pursuer", "evader"]).reset_index(drop=True),
                                  whole.entries().sort_values(["pursuer", "evader"]).reset_index(drop=True))
    assert chunked.missing(50) == []
    added = evaluate_missing(chunked, fake_env_factory, policies, episodes=80, seed=3,
                             initial_conditions=fake_initial_conditions)
    assert (added["episodes"] == 30).all() and len(added) == 6
    assert (chunked.episode_counts().to_numpy() == 80).all()
    rates = chunked.win_rates()
    # Stronger pursuers win more often against every evader; stronger evaders lose less.
    assert (np.diff(rates.to_numpy(), axis=0) > 0).all()
    assert (rates["E0"] > rates["E1"]).all()


def test_process_executor_gives_the_same_table() -> None:
    policies = _policies()
    local, pooled = _game(policies), _game(policies)
    evaluate_missing(local, fake_env_factory, policies, episodes=20, seed=1,
                     initial_conditions=fake_initial_conditions, max_games=40)
    with ProcessExecutor(max_workers=2, mp_context="fork") as executor:
        evaluate_missing(pooled, fake_env_factory, policies, episodes=20, seed=1,
                         initial_conditions=fake_initial_conditions, max_games=40, executor=executor)
    key = ["pursuer", "evader"]
    pd.testing.assert_frame_equal(local.entries().sort_values(key).reset_index(drop=True),
                                  pooled.entries().sort_values(key).reset_index(drop=True))


def test_psro_evaluator_and_errors() -> None:
    policies = _policies()
    evaluator = PursuitEvasionEvaluator(fake_env_factory, fake_initial_conditions, episodes=10, seed=0)
    game = evaluator.new_empirical_game()
    for name, policy in policies.items():
        game.add_member(name=name, role=policy.role)
    evaluator.evaluate(game, policies)
    assert game.missing(10) == []
    with pytest.raises(EmpiricalGameError, match=r"no policy given for members \['E9'\]"):
        evaluate_matchups(fake_env_factory, policies, [Matchup("P0", "E9", 3)])
    with pytest.raises(EmpiricalGameError, match="max_steps=2"):
        evaluate_matchups(lambda n: FakeDuelEnv(n), policies, [Matchup("P0", "E0", 50)], max_steps=2,
                          initial_conditions=fake_initial_conditions)


def test_chunking_keeps_matchups_whole() -> None:
    matchups = [Matchup("a", "x", 5), Matchup("b", "x", 7), Matchup("c", "x", 20), Matchup("d", "x", 1)]
    chunks = chunk_matchups(matchups, 10)
    assert [[m.pursuer for m in chunk] for chunk in chunks] == [["a"], ["b"], ["c"], ["d"]]
    packed = chunk_matchups(matchups, 12)
    assert [[m.pursuer for m in chunk] for chunk in packed] == [["a", "b"], ["c"], ["d"]]
