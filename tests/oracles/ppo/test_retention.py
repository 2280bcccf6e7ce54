"""Retention: the predecessor term keeps a warm-started learner near its predecessor on the retained games."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch

from skyduel.errors import ConfigError
from skyduel.oracles.ppo import PPO, PPOOracle, Trainer
from skyduel.oracles.ppo.retention import Retention, retention_loss
from skyduel.oracles.stored import StoredMember, retained_opponents
from skyduel.policy import Role
from tests.oracles.ppo.idle import IdleEvader


class _FleeEnv:
    """The toy reach env with its reward negated (the warm start's skill is now wrong), and a fixed
    opponent per game: even games play opponent 0, odd games opponent 1 (``assignment``)."""

    def __init__(self, env):
        self.env = env
        self.num_envs = env.num_envs
        self.assignment = np.arange(self.num_envs) % 2

    def reset(self, seed=None, options=None):
        return self.env.reset(seed=seed)

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.env.step(actions)
        return obs, -reward, terminated, truncated, info


def _probe_obs() -> torch.Tensor:
    """Fixed observations near the toy task's spawn shell."""
    obs = torch.zeros(256, 24)
    positions = np.random.default_rng(7).uniform(-1.2, 1.2, size=(256, 3))
    obs[:, :3] = torch.from_numpy(positions.astype(np.float32))
    return obs


def _drift(coefficient: float, toy_env_factory, tiny_config) -> tuple[float, dict[str, float]]:
    """Mean squared change of the actor's mean on the probe after training the reacher to flee."""
    reach = Trainer(toy_env_factory(64, seed=0), PPO(24, 4, tiny_config, seed=0), Role.PURSUER, env_seed=0,
                    progress=False)
    reach.learn(tiny_config.frames_per_rollout * 20)
    agent = reach.agent
    with torch.no_grad():
        before = agent.model.action_mean(_probe_obs())
    retention = Retention.of(agent.model, [0, 1], coefficient, 2) if coefficient > 0 else None
    flee = Trainer(_FleeEnv(toy_env_factory(64, seed=1)), agent, Role.PURSUER, env_seed=1, progress=False,
                   retention=retention)
    history = flee.learn(tiny_config.frames_per_rollout * 20)
    with torch.no_grad():
        after = agent.model.action_mean(_probe_obs())
    return float((after - before).square().mean()), history[-1]


def test_the_retention_term_holds_the_actor_near_its_predecessor(toy_env_factory, tiny_config):
    free, _ = _drift(0.0, toy_env_factory, tiny_config)
    held, row = _drift(10.0, toy_env_factory, tiny_config)
    # Without the term the reacher unlearns reaching; with it, its actions move far less (margin: 3x).
    assert free > 0.01
    assert held < free / 3.0
    assert row["retention/share"] == pytest.approx(1.0) and row["loss/retention"] >= 0.0


def test_only_the_retained_opponents_games_carry_the_term(toy_env_factory, tiny_config):
    agent = PPO(24, 4, tiny_config, seed=0)
    trainer = Trainer(_FleeEnv(toy_env_factory(64, seed=1)), agent, Role.PURSUER, env_seed=1, progress=False,
                      retention=Retention.of(agent.model, [1], 1.0, 2))
    row = trainer.learn(tiny_config.frames_per_rollout)[-1]
    assert row["retention/share"] == pytest.approx(0.5)
    mask = trainer._retained.mask
    assert torch.equal(mask[:, 1::2], torch.ones_like(mask[:, 1::2])) and not bool(mask[:, ::2].any())


def test_retention_loss_is_the_masked_mean_gaussian_kl_with_the_noise_detached():
    mean = torch.tensor([[0.5, 0.0], [1.0, 1.0]], requires_grad=True)
    std = torch.tensor([0.5, 1.0], requires_grad=True)
    teacher = torch.tensor([[0.0, 0.0], [0.0, 0.0]])
    loss = retention_loss(mean, std.expand_as(mean), teacher, torch.tensor([1.0, 0.0]))
    # The unmasked row only, averaged over both rows.
    assert float(loss.detach()) == pytest.approx((0.25 / (2 * 0.25)) / 2)
    loss.backward()
    assert std.grad is None or float(std.grad.abs().sum()) == 0.0
    assert float(mean.grad[1].abs().sum()) == 0.0 and float(mean.grad[0, 0]) > 0.0


def test_retention_rejects_bad_settings_and_envs_without_assignments(toy_env_factory, tiny_config):
    model = PPO(24, 4, tiny_config, seed=0).model
    with pytest.raises(ConfigError, match="outside the training mixture"):
        Retention.of(model, [2], 1.0, 2)
    with pytest.raises(ConfigError, match="no opponent to retain"):
        Retention.of(model, [], 1.0, 2)
    with pytest.raises(ConfigError, match="coefficient must be > 0"):
        Retention.of(model, [0], 0.0, 2)
    with pytest.raises(TypeError, match="names each game's opponent"):
        Trainer(toy_env_factory(8), PPO(24, 4, tiny_config, seed=0), Role.PURSUER, progress=False,
                retention=Retention.of(model, [0], 1.0, 1))


class _RetentionOracle(PPOOracle):
    """The PPO oracle on the flee env (its two opponents are the assignment's, the policies are ignored)."""

    def __init__(self, config, env_class):
        super().__init__(config, progress=False, tensorboard=False)
        self.env_class = env_class

    def make_env(self, role, opponents, probabilities, seed):
        return _FleeEnv(self.env_class(self.config.num_envs, seed=seed))


def test_the_oracle_retains_only_with_a_coefficient_and_a_warm_start(toy_env_factory, tiny_config, tmp_path):
    config = dataclasses.replace(tiny_config, frames=tiny_config.frames_per_rollout, retention_coef=2.0)
    oracle = _RetentionOracle(config, toy_env_factory)
    first = oracle.train("pursuer", [IdleEvader(), IdleEvader()], [0.5, 0.5], seed=0, log_dir=tmp_path / "g0")
    assert oracle.last_trainer.retention is None  # no predecessor
    oracle.train("pursuer", [IdleEvader(), IdleEvader()], [0.5, 0.5], warm_start=first, seed=1, retain=[0])
    assert oracle.last_trainer.retention.opponents == (0,)
    assert oracle.last_trainer.history[-1]["retention/share"] == pytest.approx(0.5)
    oracle.train("pursuer", [IdleEvader(), IdleEvader()], [0.5, 0.5], warm_start=first, seed=1)
    assert oracle.last_trainer.retention.opponents == (0, 1)  # unrecorded: every opponent
    oracle.train("pursuer", [IdleEvader(), IdleEvader()], [0.5, 0.5], warm_start=first, seed=1, retain=())
    assert oracle.last_trainer.retention is None
    plain = _RetentionOracle(dataclasses.replace(config, retention_coef=0.0), toy_env_factory)
    plain.train("pursuer", [IdleEvader(), IdleEvader()], [0.5, 0.5], warm_start=first, seed=1)
    assert plain.last_trainer.retention is None and "retention/share" not in plain.last_trainer.history[-1]


def test_a_members_retained_opponents_come_from_its_record(tmp_path):
    folder = tmp_path / "E-gen01"
    folder.mkdir()
    (folder / "member.json").write_text(json.dumps({"name": "E-gen01", "opponents": ["frpn", "P-gen00"]}))
    predecessor = StoredMember("E-gen01", Role.EVADER, "learned", folder)
    opponents = [StoredMember(name, Role.PURSUER, kind, None) for name, kind in
                 (("frpn", "handcrafted"), ("P-gen00", "learned"), ("P-gen01", "learned"))]
    assert retained_opponents(predecessor, opponents) == (0, 1)
    assert retained_opponents(StoredMember("E-gen00", Role.EVADER, "learned", tmp_path / "none"),
                              opponents) is None
    assert retained_opponents(None, opponents) is None


def test_an_opponent_of_zero_weight_in_the_predecessors_mixture_is_not_retained(tmp_path):
    """A Nash or PRD mixture gives some opponents probability 0: the predecessor never played them."""
    folder = tmp_path / "E-gen01"
    folder.mkdir()
    (folder / "member.json").write_text(json.dumps(
        {"name": "E-gen01", "opponents": ["frpn", "P-gen00"], "probabilities": [0.0, 1.0]}))
    predecessor = StoredMember("E-gen01", Role.EVADER, "learned", folder)
    opponents = [StoredMember(name, Role.PURSUER, kind, None) for name, kind in
                 (("frpn", "handcrafted"), ("P-gen00", "learned"), ("P-gen01", "learned"))]
    assert retained_opponents(predecessor, opponents) == (1,)


def test_the_oracle_call_retains_only_what_a_stored_predecessor_met(tmp_path, toy_env_factory, tiny_config):
    """``PPOOracle.best_response`` (the egta Oracle call) reads a stored warm start's record, as the
    runner's best responses do: the newest opponent is not retained."""
    config = dataclasses.replace(tiny_config, frames=tiny_config.frames_per_rollout, retention_coef=1.0)
    oracle = _RetentionOracle(config, toy_env_factory)
    older, newest = IdleEvader(), IdleEvader()
    older.name, newest.name = "idle-old", "idle-new"
    oracle.train("pursuer", [older], [1.0], seed=0, log_dir=tmp_path / "P-gen00")
    (tmp_path / "P-gen00" / "member.json").write_text(json.dumps(
        {"name": "P-gen00", "opponents": ["idle-old"], "probabilities": [1.0]}))
    predecessor = StoredMember("P-gen00", Role.PURSUER, "learned", tmp_path / "P-gen00")
    oracle.best_response("pursuer", [older, newest], np.array([0.5, 0.5]), warm_start=predecessor, seed=1)
    assert oracle.last_trainer.retention.opponents == (0,)
