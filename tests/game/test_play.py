"""The matchup-play engine: layout independence and batching on a fake game, then the quadrotor game with
handcrafted policies (small batches)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from skyduel.egta import EmpiricalGame, evaluate_missing
from skyduel.errors import ConfigError
from skyduel.game import (
    PURSUIT_EVASION,
    Matchup,
    play_first_episodes,
    pursuit_evasion_player,
    pursuit_evasion_setup,
)
from skyduel.oracles import make_policy
from tests.egta.fake_env import FakeDuelEnv, FakePolicy, fake_env_factory, fake_initial_conditions

OUTCOMES = ["capture", "escape", "pursuer_oob", "evader_oob"]


def _policies() -> dict[str, FakePolicy]:
    pursuers = {f"P{k}": FakePolicy(f"P{k}", "pursuer", s) for k, s in enumerate((-0.3, 0.0, 0.3))}
    evaders = {f"E{k}": FakePolicy(f"E{k}", "evader", s) for k, s in enumerate((-0.2, 0.2))}
    return {**pursuers, **evaders}


def _run(matchups: list[Matchup], seed: int = 7) -> pd.DataFrame:
    frame = play_first_episodes(fake_env_factory, _policies(), matchups, seed=seed,
                                initial_conditions=fake_initial_conditions).entries()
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
    play_first_episodes(fake_env_factory, policies, matchups, seed=0,
                        initial_conditions=fake_initial_conditions)
    # Games last at most 4 steps, so each policy is asked at most 4 times in total, batched over its rows.
    for name in ("P0", "P1", "E0", "E1"):
        assert 1 <= policies[name].calls <= 4
    assert policies["P0"].rows_seen > 60  # many rows per call
    assert policies["P2"].calls == 0


def test_engine_errors_name_the_problem() -> None:
    policies = _policies()
    with pytest.raises(ConfigError, match=r"no policy given for members \['E9'\]"):
        play_first_episodes(fake_env_factory, policies, [Matchup("P0", "E9", 3)])
    with pytest.raises(RuntimeError, match="max_steps=2"):
        play_first_episodes(lambda n: FakeDuelEnv(n), policies, [Matchup("P0", "E0", 50)], max_steps=2,
                            initial_conditions=fake_initial_conditions)


def _quadrotor_policies() -> dict:
    """Fresh handcrafted policies (two pursuers, two evaders)."""
    return {name: make_policy(name) for name in ("frpn", "pure_pursuit", "hover", "apf")}


@pytest.mark.parametrize("condition", ["training", "evaluation"])
def test_quadrotor_results_do_not_depend_on_batch_layout(condition: str) -> None:
    play = pursuit_evasion_player(condition=condition)
    matchups = [Matchup("frpn", "hover", 3), Matchup("pure_pursuit", "apf", 2), Matchup("frpn", "apf", 2)]
    together = play(_quadrotor_policies(), matchups, seed=5)
    alone = play(_quadrotor_policies(), matchups[2:], seed=5)
    together = together.set_index(["pursuer", "evader"])
    alone = alone.set_index(["pursuer", "evader"])
    pd.testing.assert_frame_equal(together.loc[alone.index], alone)
    outcomes = ["capture", "escape", "pursuer_oob", "evader_oob"]
    assert (together[outcomes].sum(axis=1) == together["episodes"]).all()
    assert (together["stat.length"] >= together["episodes"]).all()  # every episode lasted >= 1 step


def test_quadrotor_table_fills_an_empirical_game() -> None:
    policies = _quadrotor_policies()
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for name, policy in policies.items():
        game.add_member(name=name, role=str(policy.role), kind="handcrafted")
    evaluate_missing(game, pursuit_evasion_player(condition="evaluation"), policies, episodes=2, seed=0)
    rates = game.win_rates()
    assert rates.shape == (2, 2) and not rates.isna().any().any()
    assert rates.loc["frpn", "hover"] == 1.0  # FRPN catches a hovering evader from the paper's spawn


def test_torch_backend_gives_the_same_outcomes() -> None:
    matchups = [Matchup("frpn", "hover", 2), Matchup("pure_pursuit", "apf", 2)]
    frames = []
    for backend in ("numpy", "torch"):
        play = pursuit_evasion_player(condition="evaluation", backend=backend)
        frames.append(play(_quadrotor_policies(), matchups, seed=2))
    columns = ["episodes", "capture", "escape", "pursuer_oob", "evader_oob"]
    pd.testing.assert_frame_equal(frames[0][columns], frames[1][columns])


def test_trace_records_the_state_before_every_step_of_the_first_episode() -> None:
    factory, initial = pursuit_evasion_setup(condition="evaluation")
    played = play_first_episodes(factory, _quadrotor_policies(), [Matchup("frpn", "hover", 2)], seed=1,
                                 initial_conditions=initial, trace=lambda env: env.sim.state.to_numpy().pos)
    assert played.trace.shape == (int(played.statistics["length"].max()), 4, 3)
    np.testing.assert_allclose(played.trace[0, 0], [0.0, -1.5, 1.0], atol=0.1)  # the paper's spawn
    assert played.outcome.tolist() == [1, 1]  # FRPN catches a hovering evader
