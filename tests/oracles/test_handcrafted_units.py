"""Unit tests of the handcrafted policies: observation decoding, FRPN maths, APF field, paths, registry."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.dynamics import QuadrotorState
from skyduel.errors import UnknownNameError
from skyduel.game import GameConfig, observe, quaternion_from_euler
from skyduel.oracles import (
    APFEvader,
    Arena,
    FixedOracle,
    FRPNPursuer,
    PathKind,
    TrajectoryEvader,
    decode_observation,
    fixed_oracle,
    frpn_velocity,
    make_policy,
    policy_names,
    register_policy,
)
from skyduel.oracles.apf import apf_force
from skyduel.oracles.trajectories import WALL_MARGIN
from skyduel.policy import Policy, Role


def _build_states(rng: np.random.Generator, count: int) -> tuple[QuadrotorState, QuadrotorState]:
    """Random tilted, yawed, moving drones."""
    def one() -> QuadrotorState:
        euler = rng.uniform(-0.6, 0.6, (count, 3))
        euler[:, 2] = rng.uniform(-np.pi, np.pi, count)
        quat = np.asarray(quaternion_from_euler(euler[:, 0], euler[:, 1], euler[:, 2]), dtype=np.float32)
        return QuadrotorState(pos=rng.uniform(-1, 1, (count, 3)).astype(np.float32),
                              quat=quat.reshape(count, 4),
                              vel=rng.normal(0, 1, (count, 3)).astype(np.float32),
                              omega=rng.normal(0, 1, (count, 3)).astype(np.float32),
                              rotor=np.zeros((count, 4), dtype=np.float32))
    return one(), one()


def test_decode_observation_recovers_world_quantities() -> None:
    own, opponent = _build_states(np.random.default_rng(0), 32)
    view = decode_observation(observe(own, opponent))
    np.testing.assert_allclose(view.velocity, own.vel, atol=1e-5)
    np.testing.assert_allclose(view.position, own.pos, atol=1e-6)
    np.testing.assert_allclose(view.opponent_position, opponent.pos, atol=1e-5)
    np.testing.assert_allclose(view.opponent_velocity, opponent.vel, atol=1e-5)
    np.testing.assert_allclose(view.omega, own.omega, atol=1e-6)


def test_decode_observation_rejects_wrong_shapes() -> None:
    with pytest.raises(ValueError, match="24"):
        decode_observation(np.zeros((3, 23)))


def test_frpn_matches_the_paper_equation_and_is_clipped() -> None:
    rng = np.random.default_rng(1)
    dp = rng.normal(0, 0.3, (64, 3)).astype(np.float32)
    dv = rng.normal(0, 0.3, (64, 3)).astype(np.float32)
    t_go = np.maximum(np.linalg.norm(dp, axis=1) / (np.linalg.norm(dv, axis=1) + 1e-3), 0.05)[:, None]
    expected = 5.0 * (0.8 * (dp + dv * t_go) / t_go**2 + 0.2 * dp)
    norm = np.linalg.norm(expected, axis=1, keepdims=True)
    expected = expected * np.minimum(1.0, 100.0 / norm)
    np.testing.assert_allclose(frpn_velocity(dp, dv, max_speed=100.0), expected, rtol=1e-4, atol=1e-5)
    clipped = frpn_velocity(dp * 10, dv * 10, max_speed=2.0)
    assert np.linalg.norm(clipped, axis=1).max() <= 2.0 + 1e-5


def test_frpn_points_at_a_static_evader() -> None:
    ahead = np.array([[1.0, 0.0, 0.0]], dtype=np.float32)
    velocity = frpn_velocity(ahead, np.zeros((1, 3), dtype=np.float32))
    assert velocity[0, 0] > 0 and abs(velocity[0, 1]) < 1e-6 and abs(velocity[0, 2]) < 1e-6


def test_apf_pushes_away_from_pursuer_and_walls() -> None:
    arena = Arena()
    low, high = arena.low_array, arena.high_array
    centre = np.array([[0.0, 0.0, 1.0]], dtype=np.float32)
    force = apf_force(np.array([[0.0, -1.0, 0.0]], dtype=np.float32), centre, low, high, swirl=0.0)
    np.testing.assert_allclose(force[0], [0.0, 1.0, 0.0], atol=1e-6)  # k_P dp / |dp|^3 with |dp| = 1
    near_wall = np.array([[1.7, 0.0, 1.0]], dtype=np.float32)
    force = apf_force(np.array([[0.0, 0.0, 0.0]], dtype=np.float32) + 10.0, near_wall, low, high, swirl=0.0)
    assert force[0, 0] == pytest.approx(-1.0 / 0.3**2, rel=1e-4)
    assert abs(force[0, 1]) < 1e-6


def test_paths_stay_inside_the_arena_for_every_sample() -> None:
    config = GameConfig()
    arena = Arena.from_config(config)
    policy = TrajectoryEvader(512, config, seed=4, kinds=(PathKind.CIRCLE, PathKind.LEMNISCATE))
    rng = np.random.default_rng(5)
    spawn = rng.uniform(arena.low_array + 0.5, arena.high_array - 0.5, (512, 3)).astype(np.float32)
    policy._fix_path(np.arange(512), spawn)
    lowest, highest = np.full(3, np.inf), np.full(3, -np.inf)
    for time in np.linspace(0.0, 10.0, 501):
        position = policy.reference(time=np.full(512, time, dtype=np.float32))[0]
        lowest, highest = np.minimum(lowest, position.min(0)), np.maximum(highest, position.max(0))
    assert (lowest >= arena.low_array + min(WALL_MARGIN, 0.1) - 1e-4).all(), lowest
    assert (highest <= arena.high_array - min(WALL_MARGIN, 0.1) + 1e-4).all(), highest


def test_path_parameters_follow_the_paper_ranges() -> None:
    circle = TrajectoryEvader(2000, None, seed=0, kinds=(PathKind.CIRCLE,))
    assert circle._radius.min() >= 0.6 and circle._radius.max() <= 1.0
    assert circle._height.min() >= 0.5 and circle._height.max() <= 1.9
    peak_speed = circle._rate * circle._radius
    assert peak_speed.max() <= 2.0 + 1e-5 and peak_speed.min() >= 0.5
    lemniscate = TrajectoryEvader(2000, None, seed=0, kinds=(PathKind.LEMNISCATE,))
    assert lemniscate._radius.min() >= 0.45 and lemniscate._radius.max() <= 0.9


def test_reference_derivatives_are_consistent() -> None:
    policy = TrajectoryEvader(64, None, seed=2, kinds=(PathKind.CIRCLE, PathKind.LEMNISCATE))
    policy._fix_path(np.arange(64), np.tile(np.array([0.0, 1.5, 1.0], dtype=np.float32), (64, 1)))
    h = 1e-3
    for time in (0.5, 1.3, 4.0):
        t = np.full(64, time)
        p0, v0, a0, _ = policy.reference(time=t - h)
        _, v1, a1, j1 = policy.reference(time=t)
        p2, v2, a2, _ = policy.reference(time=t + h)
        np.testing.assert_allclose((p2 - p0) / (2 * h), v1, atol=2e-2)
        np.testing.assert_allclose((v2 - v0) / (2 * h), a1, atol=5e-2)
        np.testing.assert_allclose((a2 - a0) / (2 * h), j1, atol=3e-1)


def test_trajectory_reset_draws_from_the_given_rng_independent_of_layout() -> None:
    first = TrajectoryEvader(4, None, seed=0, kinds=(PathKind.CIRCLE,))
    second = TrajectoryEvader(4, None, seed=99, kinds=(PathKind.CIRCLE,))
    first.reset(np.ones(4, dtype=bool), np.random.default_rng(7))
    second.reset(np.ones(4, dtype=bool), np.random.default_rng(7))
    np.testing.assert_array_equal(first._radius, second._radius)
    radius = first._radius.copy()
    first.reset(np.array([False, True, False, False]), np.random.default_rng(8))
    assert first._radius[1] != radius[1]
    np.testing.assert_array_equal(first._radius[[0, 2, 3]], radius[[0, 2, 3]])


def test_act_with_index_uses_only_those_slots_and_supports_torch() -> None:
    torch = pytest.importorskip("torch")
    own, opponent = _build_states(np.random.default_rng(3), 6)
    obs = observe(own, opponent)
    policy = TrajectoryEvader(6, None, seed=0, kinds=(PathKind.CIRCLE,))
    full = policy.act(obs)
    assert full.shape == (6, 4) and full.dtype == np.float32 and np.abs(full).max() <= 1.0
    assert np.allclose(policy._time, policy.dt)
    policy.act(obs[[1, 4]], index=np.array([1, 4]))
    assert policy._time[1] == pytest.approx(2 * policy.dt) and policy._time[0] == pytest.approx(policy.dt)
    frpn = FRPNPursuer(6)
    actions = frpn.act(torch.as_tensor(obs))
    assert isinstance(actions, torch.Tensor) and tuple(actions.shape) == (6, 4)
    with pytest.raises(ValueError, match="index"):
        frpn.act(obs, index=np.array([0, 1]))


def test_registry_builds_every_policy_and_lists_names_on_error() -> None:
    expected = {"frpn", "hover", "circle", "lemniscate", "trajectories", "apf", "mpc_pursuer", "mpc_evader"}
    assert expected <= set(policy_names())
    for name in sorted(expected - {"mpc_pursuer", "mpc_evader"}):
        policy = make_policy(name, 4, GameConfig(), seed=0)
        assert isinstance(policy, Policy) and policy.name == name
    assert make_policy("apf", 2).role is Role.EVADER and make_policy("frpn", 2).role is Role.PURSUER
    with pytest.raises(UnknownNameError, match="frpn"):
        make_policy("no_such_policy", 4)


def test_register_policy_decorator_adds_a_name() -> None:
    @register_policy("test_slow_frpn", Role.PURSUER)
    def _slow(num_envs: int | None, config: object, seed: int | None) -> Policy:
        """FRPN at 1 m/s."""
        return FRPNPursuer(num_envs, None, seed, max_speed=1.0)

    assert make_policy("test_slow_frpn", 2).max_speed == 1.0
    with pytest.raises(ValueError, match="already registered"):
        register_policy("test_slow_frpn", Role.PURSUER)(APFEvader)


def test_fixed_oracle_returns_its_policy_whatever_the_mixture() -> None:
    policy = make_policy("frpn", 4)
    oracle = FixedOracle(policy)
    assert oracle.best_response("pursuer", ["a", "b"], [0.3, 0.7]) is policy
    assert oracle.best_response(Role.PURSUER) is policy
    with pytest.raises(ValueError, match="pursuer"):
        oracle.best_response("evader")
    assert fixed_oracle("apf", 2).best_response("evader").name == "apf"
