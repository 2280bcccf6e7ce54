"""MPC policy mechanics: the built problem, warm starts, the fallback plan and per-slot state."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from skyduel.dynamics import QuadrotorState
from skyduel.errors import ConfigError
from skyduel.game import observe
from skyduel.oracles.mpc import MPCConfig, MPCPolicy


def _observations(count: int, own_at: tuple[float, float, float] = (0.0, -1.5, 1.0),
                  opponent_at: tuple[float, float, float] = (0.3, 1.5, 1.2)) -> np.ndarray:
    """Level drones at rest: own at y = -1.5 (pursuer side), opponent at y = +1.5 unless told."""
    own = QuadrotorState.at_rest(np.tile(own_at, (count, 1)))
    opponent = QuadrotorState.at_rest(np.tile(opponent_at, (count, 1)))
    return observe(own, opponent)


def test_config_rejects_short_horizons_and_unknown_solvers() -> None:
    with pytest.raises(ConfigError, match="horizon"):
        MPCConfig(horizon=10)
    with pytest.raises(ConfigError, match="solver"):
        MPCConfig(solver="osqp")


def test_pursuer_plan_heads_for_the_evader_and_keeps_limits() -> None:
    policy = MPCPolicy(3, role="pursuer")
    actions = policy.act(_observations(3))
    assert actions.shape == (3, 4) and np.isfinite(actions).all() and np.abs(actions).max() <= 1.0
    horizon = policy.mpc.horizon
    states = policy._primal[:, : 6 * (horizon + 1)].reshape(3, horizon + 1, 6)
    assert (states[:, -1, 1] > states[:, 0, 1] + 0.1).all(), "the plan does not move towards the evader"
    assert np.abs(states[:, :, 3:]).max() <= policy.mpc.max_speed + 1e-6
    assert policy._warm.all()


def test_evader_plan_moves_away_and_stays_inside() -> None:
    policy = MPCPolicy(2, role="evader")
    # Here "own" is the evader at y = -1.5 and the pursuer 1.5 m away at y = 0: near enough to run from (the
    # evader's repulsion potential barely moves it for a pursuer standing still across the arena).
    obs = _observations(2, opponent_at=(0.3, 0.0, 1.2))
    policy.act(obs)
    horizon = policy.mpc.horizon
    states = policy._primal[:, : 6 * (horizon + 1)].reshape(2, horizon + 1, 6)
    assert (states[:, -1, 1] < states[:, 0, 1] - 0.05).all()
    low = np.asarray(policy.arena.low) + policy.mpc.wall_margin - 1e-3
    high = np.asarray(policy.arena.high) - policy.mpc.wall_margin + 1e-3
    assert ((states[:, 1:, :3] >= low) & (states[:, 1:, :3] <= high)).all()


def test_evader_plan_keeps_out_of_the_corner_away_from_a_distant_pursuer() -> None:
    # Root cause of the cornered evaders: maximizing the squared distance planned straight into the arena
    # corner farthest from the pursuer, where it later had no way out. The plan must not approach it.
    policy = MPCPolicy(1, role="evader")
    corner = np.asarray(policy.arena.high) - policy.mpc.wall_margin
    policy.act(_observations(1, own_at=(1.2, 1.7, 1.3), opponent_at=(-1.0, -1.5, 1.0)))
    horizon = policy.mpc.horizon
    states = policy._primal[0, : 6 * (horizon + 1)].reshape(horizon + 1, 6)
    assert np.linalg.norm(states[-1, :3] - corner) > np.linalg.norm(states[0, :3] - corner)


def _failing(real: Any) -> Any:
    """A mapped solver whose every output is NaN (a failed solve)."""
    def failing(**kwargs: np.ndarray) -> dict[str, np.ndarray]:
        result = real(**kwargs)
        return {key: np.full(np.asarray(value).shape, np.nan) for key, value in result.items()}

    return failing


def test_failed_solve_falls_back_to_the_shifted_previous_plan() -> None:
    policy = MPCPolicy(2, role="pursuer")
    obs = _observations(2)
    policy.act(obs)
    previous = policy._primal.copy()
    policy._mapped[2] = _failing(policy._solver_for(2))
    if policy.problem.fallback is not None:  # fatrop's IPOPT fallback fails too
        policy._fallback_mapped[2] = _failing(policy._fallback_for(2))
    actions = policy.act(obs)
    assert np.isfinite(actions).all()
    horizon = policy.mpc.horizon
    shifted = previous[:, 6: 6 * (horizon + 1)]
    np.testing.assert_allclose(policy._primal[:, : 6 * horizon], shifted)
    policy.reset(np.array([True, False]))
    assert not policy._warm[0] and policy._warm[1]


def test_games_fatrop_fails_are_solved_again_by_ipopt() -> None:
    policy = MPCPolicy(2, role="pursuer", mpc=MPCConfig(solver="fatrop"))
    assert policy.problem.fallback is not None
    obs = _observations(2)
    policy._mapped[2] = _failing(policy._solver_for(2))
    reference = MPCPolicy(2, role="pursuer", mpc=MPCConfig(solver="ipopt"))
    reference.act(obs)
    policy.act(obs)
    assert policy.fallback_solves == 2 and policy._warm.all()
    np.testing.assert_allclose(policy._primal, reference._primal, atol=1e-6)


def test_fatrop_and_ipopt_plan_the_same_first_step() -> None:
    # The stage-ordered program is the same program: from the same start both solvers plan alike.
    for role, opponent in (("pursuer", (0.3, 1.5, 1.2)), ("evader", (0.3, 0.0, 1.2))):
        obs = _observations(3, opponent_at=opponent)
        plans = {}
        for solver in ("fatrop", "ipopt"):
            policy = MPCPolicy(3, role=role, mpc=dataclasses.replace(MPCConfig.for_role(role), solver=solver))
            policy.act(obs)
            plans[solver] = policy._primal
        states = 6 * (MPCConfig().horizon + 1)
        np.testing.assert_allclose(plans["fatrop"][:, :states], plans["ipopt"][:, :states], atol=2e-3)


def test_act_on_a_subset_of_slots_grows_and_addresses_state() -> None:
    policy = MPCPolicy(None, role="pursuer")
    policy.act(_observations(1), index=np.array([3]))
    assert policy._size == 4 and policy._warm[3] and not policy._warm[:3].any()


def test_reset_with_a_shorter_mask_resets_only_those_slots() -> None:
    policy = MPCPolicy(4, role="pursuer")
    policy.act(_observations(4))
    plans = policy._primal.copy()
    policy.reset(np.array([False, True]))
    assert policy._size == 4
    np.testing.assert_array_equal(policy._warm, [True, False, True, True])
    np.testing.assert_array_equal(policy._primal, plans)  # cold slots keep their buffers until solved
    assert np.isfinite(policy.act(_observations(2))).all()


def test_reset_with_a_longer_mask_grows_the_state_cold() -> None:
    policy = MPCPolicy(2, role="pursuer")
    policy.act(_observations(2))
    policy.reset(np.array([False, False, True, False, True]))
    assert policy._size == 5 and policy._primal.shape[0] == 5 and policy._dual_g.shape[0] == 5
    np.testing.assert_array_equal(policy._warm, [True, True, False, False, False])


def test_reset_none_forgets_the_slots_and_the_next_use_sizes_them() -> None:
    policy = MPCPolicy(6, role="evader")
    policy.act(_observations(6))
    policy.reset(None)
    assert policy._size == 0 and policy._primal.shape[0] == 0 and policy.controller.num_slots is None
    assert policy.act(_observations(3)).shape == (3, 4)
    assert policy._size == 3 and policy._warm.all() and policy.controller.num_slots == 3
    policy.reset(None)
    policy.reset(np.array([True, True, False, False, True]))
    assert policy._size == 5 and not policy._warm.any() and policy.controller.num_slots == 5


def test_policy_is_reused_across_matchup_blocks_of_different_sizes() -> None:
    # The way egta's evaluate_missing drives a policy: reset(None), one mask per matchup block, then act on
    # the block's rows by index; each pass may have another total size than the one before.
    policy = MPCPolicy(None, role="pursuer")
    for total, block in ((7, slice(4, 7)), (3, slice(0, 2)), (5, slice(1, 5))):
        policy.reset(None)
        mask = np.zeros(total, dtype=bool)
        mask[block] = True
        policy.reset(mask, np.random.default_rng(total))
        assert policy._size == total and not policy._warm.any()
        rows = np.flatnonzero(mask)
        for _ in range(2):
            actions = policy.act(_observations(rows.size), index=rows)
            assert actions.shape == (rows.size, 4) and np.isfinite(actions).all()
        assert policy._warm[rows].all() and not np.delete(policy._warm, rows).any()
