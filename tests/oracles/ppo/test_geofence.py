"""The geofence filter (skyduel.oracles.ppo.geofence): its cascade map, its physics, and its plumbing."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from skyduel.dynamics.cascade import CascadeController
from skyduel.errors import ConfigError
from skyduel.game.matchups import play_matchup
from skyduel.oracles import make_policy
from skyduel.oracles.geofence_config import GeofenceConfig
from skyduel.oracles.ppo.geofence import Geofence, GeofencedPolicy, acceleration_to_action
from skyduel.policy import Role

GAMES = 64


def test_the_torch_map_is_the_cascades_acceleration_to_action() -> None:
    """Random near-level attitudes and accelerations: the same actions as the numpy cascade (float32)."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(0)
    rotation = Rotation.from_rotvec(rng.normal(0.0, 0.5, (400, 3))).as_matrix().astype(np.float32)
    accel = rng.normal(0.0, 6.0, (400, 3)).astype(np.float32)
    cascade = CascadeController()
    expected = cascade.acceleration_action(rotation, accel)
    got = acceleration_to_action(torch.from_numpy(rotation), torch.from_numpy(accel), torch.zeros(400),
                                 cascade.params, cascade.gains).numpy()
    np.testing.assert_allclose(got, expected, atol=1e-5)


class Dasher:
    """A pursuer that flies at 3.5 m/s along +x through the cascade, blind to the wall."""

    role = Role.PURSUER
    name = "dasher"

    def __init__(self) -> None:
        """The dasher's cascade."""
        self.cascade = CascadeController()

    def act(self, obs: np.ndarray, index: np.ndarray | None = None) -> np.ndarray:
        """Velocity (3.5, 0, 0) at 1 m altitude."""
        obs = np.asarray(obs, dtype=np.float32)
        rotation = obs[:, 0:9].reshape(-1, 3, 3)
        velocity = np.einsum("nij,nj->ni", rotation, obs[:, 9:12])
        reference = np.zeros_like(velocity)
        reference[:, 0] = 3.5
        reference[:, 2] = 2.0 * (1.0 - obs[:, 17])
        return self.cascade.velocity_action(rotation, velocity, reference, index=index)

    def reset(self, mask: np.ndarray | None = None, rng: np.random.Generator | None = None) -> None:
        """Clear the cascade's integral."""
        self.cascade.reset(mask)


@pytest.mark.parametrize("condition", ["evaluation", "training"])
def test_the_filter_stops_a_wall_blind_dash_at_the_wall(condition: str) -> None:
    """Unfiltered, the dasher leaves through +x in (nearly) every game; filtered, in at most 5% of them
    (expected 0 on nominal dynamics; Table I randomization under training varies the thrust and mass)."""
    hover = make_policy("hover", GAMES, seed=0)
    blind = play_matchup(Dasher(), hover, GAMES, seed=0, condition=condition)
    fenced = play_matchup(GeofencedPolicy(Dasher()), make_policy("hover", GAMES, seed=0), GAMES,
                          seed=0, condition=condition)
    assert blind.counts["pursuer_oob"] >= 0.9 * GAMES
    assert fenced.counts["pursuer_oob"] <= 0.05 * GAMES


def test_far_from_the_walls_the_action_is_untouched() -> None:
    """At rest in the arena's centre the blend weight is 0 and the actions pass unchanged."""
    obs = torch.zeros(3, 24)
    obs[:, 0:9] = torch.eye(3).flatten()
    obs[:, 15:18] = torch.tensor([0.0, 0.0, 1.0])
    actions = torch.rand(3, 4) * 2 - 1
    fence = Geofence(GeofenceConfig())
    assert torch.equal(fence(obs, actions), actions)
    assert torch.all(fence.engaged(obs) == 0)
    obs[:, 15] = 1.95  # 5 cm from the +x wall: fully engaged
    assert torch.all(fence.engaged(obs) == 1)


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ConfigError, match=r"geofence\.roles"):
        GeofenceConfig(roles=("hunter",))
    with pytest.raises(ConfigError, match="braking_acceleration"):
        GeofenceConfig(braking_acceleration=0.0)
    from skyduel.runner.config import RunConfig
    from skyduel.runner.oracle_config import OracleConfig

    with pytest.raises(ConfigError, match=r"differs from game\.arena_size"):
        RunConfig(oracles=OracleConfig(geofence=GeofenceConfig(arena_size=(6.0, 5.0, 2.0))))
    assert dataclasses.replace(OracleConfig(geofence=GeofenceConfig(roles=("pursuer",)))).geofence_for(
        "evader") is None


class _ActionsEnv:
    """Wraps an env and keeps the actions of every step."""

    def __init__(self, env) -> None:
        """Wrap ``env``."""
        self.env = env
        self.num_envs = env.num_envs
        self.actions: list[np.ndarray] = []

    def reset(self, seed=None):
        """Reset the wrapped env."""
        return self.env.reset(seed=seed)

    def step(self, actions):
        """Record and step."""
        self.actions.append(np.asarray(actions).copy())
        return self.env.step(actions)


def _near_the_wall(obs: np.ndarray) -> np.ndarray:
    """The toy env's observations as level drones 5 cm from the +x wall, flying at it at 2 m/s."""
    obs = np.array(obs, dtype=np.float32)
    obs[:, 0:9] = np.eye(3, dtype=np.float32).ravel()
    obs[:, 9] = 2.0
    obs[:, 15:18] = [1.95, 0.0, 1.0]
    return obs


def test_the_trainer_hands_the_env_the_filtered_action_and_keeps_the_actors_own(toy_env_factory,
                                                                                tiny_config) -> None:
    """PPO's stored action is the actor's sample; the env gets the geofence's output of it."""
    from skyduel.oracles.ppo import PPO, Trainer

    class WallToy(toy_env_factory):
        def _obs(self):
            return _near_the_wall(super()._obs())

    config = dataclasses.replace(tiny_config, geofence=GeofenceConfig())
    env = _ActionsEnv(WallToy(16, seed=0, horizon=5))
    agent = PPO(24, 4, config, seed=0)
    trainer = Trainer(env, agent, Role.PURSUER, env_seed=0, progress=False)
    trainer._reset()
    trainer._rollout()
    stored = trainer.storage.actions[0].clamp(-1.0, 1.0)
    expected = agent.model.geofence(trainer.storage.obs[0], stored).numpy()
    np.testing.assert_allclose(env.actions[0], expected, atol=1e-6)
    assert np.abs(env.actions[0] - stored.numpy()).max() > 0.05  # the filter did act


def test_a_checkpoint_keeps_its_geofence_in_the_policy_and_the_onnx_file(tmp_path, tiny_config) -> None:
    """Reloaded, the deployed actor still filters; ONNX carries the filter too; the C export refuses it."""
    from skyduel.oracles.ppo import PPO, OnnxPolicy, export_c, export_onnx
    from skyduel.oracles.ppo.checkpoint import checkpoint_payload, policy_from_checkpoint

    agent = PPO(24, 4, dataclasses.replace(tiny_config, geofence=GeofenceConfig()), seed=0)
    policy = policy_from_checkpoint(checkpoint_payload(agent, "pursuer"))
    obs = _near_the_wall(np.zeros((8, 24)))
    with torch.no_grad():
        raw = agent.model.action_mean(torch.from_numpy(obs)).clamp(-1.0, 1.0)
        expected = agent.model.geofence(torch.from_numpy(obs), raw).numpy()
    np.testing.assert_allclose(policy.act(obs), expected, atol=1e-6)
    export_onnx(policy, tmp_path / "policy.onnx")
    np.testing.assert_allclose(OnnxPolicy(tmp_path / "policy.onnx", "pursuer").act(obs), expected, atol=1e-5)
    with pytest.raises(ConfigError, match="geofence"):
        export_c(policy, tmp_path / "c", role="pursuer")
