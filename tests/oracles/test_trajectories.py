"""Trajectory evaders against the ``Policy`` reset protocol: masks of another size and ``reset(None)``."""

from __future__ import annotations

import numpy as np

from skyduel.dynamics import QuadrotorState
from skyduel.game import observe
from skyduel.oracles import PathKind, TrajectoryEvader, make_policy, play_matchup

KINDS = (PathKind.HOVER, PathKind.CIRCLE, PathKind.LEMNISCATE)


def _observations(count: int, seed: int = 0) -> np.ndarray:
    """Observations (count, 24) of level drones at rest at random places, opponents likewise."""
    rng = np.random.default_rng(seed)

    def state() -> QuadrotorState:
        return QuadrotorState.at_rest(rng.uniform([-1.5, -2.0, 0.3], [1.5, 2.0, 1.7], (count, 3)), 0.0)

    return np.asarray(observe(state(), state()), dtype=np.float32)


def _paths(policy: TrajectoryEvader) -> np.ndarray:
    """The sampled path parameters of every slot, one row each."""
    return np.stack([policy._kind.astype(np.float64), policy._radius, policy._aspect, policy._heading,
                     policy._rate, policy._phase, policy._height], axis=1)


def test_reset_with_a_shorter_mask_resets_only_those_slots() -> None:
    policy = TrajectoryEvader(6, None, seed=0, kinds=KINDS)
    policy.act(_observations(6))
    before, times = _paths(policy), policy._time.copy()
    policy.reset(np.array([False, True, True]), np.random.default_rng(1))
    after = _paths(policy)
    assert not np.array_equal(after[1:3], before[1:3])
    np.testing.assert_array_equal(after[[0, 3, 4, 5]], before[[0, 3, 4, 5]])
    assert (policy._time[1:3] == 0).all() and not policy._anchored[1:3].any()
    np.testing.assert_array_equal(policy._time[[0, 3, 4, 5]], times[[0, 3, 4, 5]])
    actions = policy.act(_observations(3, seed=1))
    assert actions.shape == (3, 4) and np.isfinite(actions).all()


def test_reset_none_forgets_the_slots_and_the_next_use_sizes_them() -> None:
    policy = TrajectoryEvader(6, None, seed=0, kinds=KINDS)
    policy.act(_observations(6))
    policy.reset(None)
    assert policy._size == 0 and policy.controller.num_slots is None
    assert policy.act(_observations(3)).shape == (3, 4)
    assert policy._size == 3 and policy.controller.num_slots == 3
    policy.reset(None)
    policy.reset(np.array([True, True, False, False, True]), np.random.default_rng(2))
    assert policy._size == 5 and policy.controller.num_slots == 5


def test_reset_none_with_a_generator_draws_the_next_slots_from_it() -> None:
    first = TrajectoryEvader(8, None, seed=0, kinds=KINDS)
    second = TrajectoryEvader(None, None, seed=99, kinds=KINDS)
    first.reset(None, np.random.default_rng(7))
    second.reset(None, np.random.default_rng(7))
    obs = _observations(4)
    first.act(obs)
    second.act(obs)
    np.testing.assert_array_equal(_paths(first), _paths(second))


def test_block_paths_depend_on_the_block_generator_not_on_the_layout() -> None:
    # The way egta evaluates matchups: reset(None), then one mask per matchup block with its own generator.
    wide = TrajectoryEvader(None, None, seed=0, kinds=KINDS)
    narrow = TrajectoryEvader(4, None, seed=1, kinds=KINDS)
    wide.reset(None)
    narrow.reset(None)
    mask = np.zeros(7, dtype=bool)
    mask[4:7] = True
    wide.reset(mask, np.random.default_rng(5))
    narrow.reset(np.ones(3, dtype=bool), np.random.default_rng(5))
    np.testing.assert_array_equal(_paths(wide)[4:7], _paths(narrow))


def test_policies_can_be_reused_across_matchups_of_different_sizes() -> None:
    pursuer, evader = make_policy("frpn"), make_policy("trajectories")
    for games in (6, 3, 5):
        result = play_matchup(pursuer, evader, games, seed=games)
        assert sum(result.counts.values()) == games
        pursuer.reset(None)
        evader.reset(None)
