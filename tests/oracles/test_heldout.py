"""The held-out pool's policies: registered, real opponents (neither always beaten nor unbeatable), inside
the arena, and the intercept geometry."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.game import play_matchup
from skyduel.oracles import make_policy, policy_entry
from skyduel.oracles.heldout import HELDOUT_NAMES, HELDOUT_POOL, intercept_time, is_heldout
from skyduel.policy import Role
from skyduel.scorecard import STANDARD_POOL, expand_pool

GAMES = 256  # evaluation games per matchup: a rate's standard error is at most 0.03


def test_the_pool_is_registered_by_role_and_apart_from_the_training_pool() -> None:
    assert len(HELDOUT_POOL[Role.PURSUER]) >= 3 and len(HELDOUT_POOL[Role.EVADER]) >= 2
    for scored, names in HELDOUT_POOL.items():
        for name in names:
            entry = policy_entry(name)
            assert entry.role is not scored and entry.description.startswith("held out")
    training = {"frpn", "hover", "circle", "lemniscate", "trajectories", "apf"}
    assert not HELDOUT_NAMES & training
    assert is_heldout("frozen:jink") and is_heldout("intercept") and not is_heldout("frpn")
    assert expand_pool(["heldout", "apf"], Role.PURSUER) == [*HELDOUT_POOL[Role.PURSUER], "apf"]
    assert expand_pool(None, Role.EVADER) == list(STANDARD_POOL[Role.EVADER])


@pytest.mark.parametrize("name", HELDOUT_POOL[Role.PURSUER])
def test_frpn_captures_each_held_out_evader_often_but_not_always(name: str) -> None:
    # Measured (seed 0): FRPN wins 0.95 (jink), 0.80 (sidestep), 0.90 (wall runner); a strawman would be 1.
    result = play_matchup(make_policy("frpn", GAMES, seed=0), make_policy(name, GAMES, seed=1), GAMES, seed=0)
    rate = (result.counts["capture"] + result.counts["evader_oob"]) / GAMES
    assert 0.5 <= rate <= 0.98, result.counts
    assert result.counts["evader_oob"] <= 0.02 * GAMES, "a held-out evader flies out of the arena"


def test_the_intercept_pursuer_captures_apf_in_some_games() -> None:
    # Measured (seed 0): 0.59 of the games; APF escapes the 2.2 m/s pure pursuit in all of them.
    result = play_matchup(make_policy("intercept", GAMES, seed=0), make_policy("apf", GAMES, seed=1), GAMES,
                          seed=0)
    assert 0.25 <= result.counts["capture"] / GAMES <= 0.75, result.counts
    assert result.counts["pursuer_oob"] <= 0.02 * GAMES, result.counts


@pytest.mark.parametrize("name", HELDOUT_POOL[Role.EVADER])
def test_each_held_out_pursuer_captures_hovering_evaders(name: str) -> None:
    pursuer, evader = make_policy(name, GAMES, seed=0), make_policy("hover", GAMES, seed=1)
    result = play_matchup(pursuer, evader, GAMES, seed=0)
    assert result.counts["capture"] >= 0.95 * GAMES, result.counts


def test_intercept_time_solves_the_collision_course() -> None:
    rel_position = np.array([[2.0, 0.0, 0.0]] * 3, dtype=np.float32)
    velocity = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [4.0, 0.0, 0.0]], dtype=np.float32)
    time = intercept_time(rel_position, velocity, speed=3.0, horizon=2.0)
    np.testing.assert_allclose(time, [2.0 / 3.0, 1.0, 2.0], rtol=1e-5)  # still, fleeing, too fast
    start, drift = np.array([[0.0, 3.0, 0.0]], np.float32), np.array([[1.5, 0.0, 0.0]], np.float32)
    crossing = intercept_time(start, drift, speed=3.0)
    aim = np.array([0.0, 3.0, 0.0]) + np.array([1.5, 0.0, 0.0]) * crossing[0]
    assert np.linalg.norm(aim) == pytest.approx(3.0 * crossing[0], rel=1e-5)


def test_scorecard_pool_heldout_plays_the_pool_with_the_training_pools_reference(capsys) -> None:
    import json

    from skyduel.cli import main

    assert main(["scorecard", "intercept", "--pool", "heldout", "--episodes", "4", "--json"]) == 0
    card = json.loads(capsys.readouterr().out)
    assert list(card["table"]) == ["intercept", "frpn"]  # the scored pursuer, then FRPN on the same games
    assert [c for c in card["table"]["frpn"] if c != "mean"] == list(HELDOUT_POOL[Role.PURSUER])
