"""MPC policy mechanics: the built problem, warm starts, the fallback plan and per-slot state."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.dynamics import QuadrotorState
from skyduel.errors import ConfigError
from skyduel.game import observe
from skyduel.oracles.mpc import MPCConfig, MPCPolicy


def _observations(count: int) -> np.ndarray:
    """Level drones at rest: own at y = -1.5 (pursuer side), opponent at y = +1.5."""
    own = QuadrotorState.at_rest(np.tile([0.0, -1.5, 1.0], (count, 1)))
    opponent = QuadrotorState.at_rest(np.tile([0.3, 1.5, 1.2], (count, 1)))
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
    obs = _observations(2)  # here "own" is the evader at y = -1.5, the pursuer at y = +1.5
    policy.act(obs)
    horizon = policy.mpc.horizon
    states = policy._primal[:, : 6 * (horizon + 1)].reshape(2, horizon + 1, 6)
    assert (states[:, -1, 1] < states[:, 0, 1] - 0.05).all()
    low = np.asarray(policy.arena.low) + policy.mpc.wall_margin - 1e-3
    high = np.asarray(policy.arena.high) - policy.mpc.wall_margin + 1e-3
    assert ((states[:, 1:, :3] >= low) & (states[:, 1:, :3] <= high)).all()


def test_failed_solve_falls_back_to_the_shifted_previous_plan() -> None:
    policy = MPCPolicy(2, role="pursuer")
    obs = _observations(2)
    policy.act(obs)
    previous = policy._primal.copy()
    real = policy._solver_for(2)

    def failing(**kwargs: np.ndarray) -> dict[str, np.ndarray]:
        result = real(**kwargs)
        return {key: np.full(np.asarray(value).shape, np.nan) for key, value in result.items()}

    policy._mapped[2] = failing
    actions = policy.act(obs)
    assert np.isfinite(actions).all()
    horizon = policy.mpc.horizon
    shifted = previous[:, 6: 6 * (horizon + 1)]
    np.testing.assert_allclose(policy._primal[:, : 6 * horizon], shifted)
    policy.reset(np.array([True, False]))
    assert not policy._warm[0] and policy._warm[1]


def test_act_on_a_subset_of_slots_grows_and_addresses_state() -> None:
    policy = MPCPolicy(None, role="pursuer")
    policy.act(_observations(1), index=np.array([3]))
    assert policy._size == 4 and policy._warm[3] and not policy._warm[:3].any()
