"""The evaluation engine on the real quadrotor game with handcrafted policies (small batches)."""

from __future__ import annotations

import pandas as pd
import pytest

from skyduel import oracles
from skyduel.egta import EmpiricalGame
from skyduel.egta.evaluation import Matchup, evaluate_matchups, evaluate_missing, pursuit_evasion_setup


def _policies() -> dict:
    """Fresh handcrafted policies (two pursuers, two evaders)."""
    return {name: oracles.make_policy(name) for name in ("frpn", "pure_pursuit", "hover", "apf")}


@pytest.mark.parametrize("condition", ["training", "evaluation"])
def test_quadrotor_results_do_not_depend_on_batch_layout(condition: str) -> None:
    factory, initial = pursuit_evasion_setup(condition=condition)
    matchups = [Matchup("frpn", "hover", 3), Matchup("pure_pursuit", "apf", 2), Matchup("frpn", "apf", 2)]
    together = evaluate_matchups(factory, _policies(), matchups, seed=5, initial_conditions=initial)
    alone = evaluate_matchups(factory, _policies(), matchups[2:], seed=5, initial_conditions=initial)
    together = together.set_index(["pursuer", "evader"])
    alone = alone.set_index(["pursuer", "evader"])
    pd.testing.assert_frame_equal(together.loc[alone.index], alone)
    outcomes = ["capture", "escape", "pursuer_oob", "evader_oob"]
    assert (together[outcomes].sum(axis=1) == together["episodes"]).all()
    assert (together["stat.length"] >= together["episodes"]).all()  # every episode lasted >= 1 step


def test_quadrotor_table_fills_an_empirical_game() -> None:
    factory, initial = pursuit_evasion_setup(condition="evaluation")
    policies = _policies()
    game = EmpiricalGame()
    for name, policy in policies.items():
        game.add_member(name=name, role=str(policy.role), kind="handcrafted")
    evaluate_missing(game, factory, policies, episodes=2, seed=0, initial_conditions=initial)
    rates = game.win_rates()
    assert rates.shape == (2, 2) and not rates.isna().any().any()
    assert rates.loc["frpn", "hover"] == 1.0  # FRPN catches a hovering evader from the paper's spawn


def test_torch_backend_gives_the_same_outcomes() -> None:
    pytest.importorskip("torch")
    matchups = [Matchup("frpn", "hover", 2), Matchup("pure_pursuit", "apf", 2)]
    frames = []
    for backend in ("numpy", "torch"):
        factory, initial = pursuit_evasion_setup(condition="evaluation", backend=backend)
        frames.append(evaluate_matchups(factory, _policies(), matchups, seed=2, initial_conditions=initial))
    columns = ["episodes", "capture", "escape", "pursuer_oob", "evader_oob"]
    pd.testing.assert_frame_equal(frames[0][columns], frames[1][columns])
