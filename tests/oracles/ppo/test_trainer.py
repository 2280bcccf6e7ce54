"""The rollout loop on the toy env: truncations bootstrap from V(final_obs), logging, learning, the oracle."""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest
import torch

from skyduel.oracles.ppo import PPO, DeterministicActor, NeuralPolicy, PPOOracle, Trainer, load_policy
from skyduel.policy import Role
from tests.oracles.ppo.idle import IdleEvader


class _RecordingEnv:
    """Wraps an env and keeps every step's info."""

    def __init__(self, env):
        self.env = env
        self.num_envs = env.num_envs
        self.infos = []
        self.rewards = []

    def reset(self, seed=None):
        return self.env.reset(seed=seed)

    def step(self, actions):
        result = self.env.step(actions)
        self.infos.append(result[4])
        self.rewards.append(np.asarray(result[1]))
        return result


def test_truncated_rows_store_critic_value_of_final_observation(toy_env_factory, tiny_config):
    env = _RecordingEnv(toy_env_factory(32, seed=0, horizon=5))  # short horizon: many timeouts
    agent = PPO(24, 4, tiny_config, seed=0)
    trainer = Trainer(env, agent, Role.PURSUER, env_seed=0, progress=False)
    trainer._reset()
    trainer._rollout()
    storage = trainer.storage
    assert storage.truncated.any()
    for t, info in enumerate(env.infos):
        truncated = storage.truncated[t] & ~storage.terminated[t]
        expected = agent.value(torch.from_numpy(info["final_obs"]))[truncated]
        torch.testing.assert_close(storage.final_values[t][truncated], expected)
        assert (storage.final_values[t][~truncated] == 0).all()


def test_trainer_learns_toy_task_and_logs(toy_env_factory, tiny_config, tmp_path):
    env = toy_env_factory(tiny_config.num_envs, seed=1)
    agent = PPO(24, 4, tiny_config, seed=1)
    trainer = Trainer(env, agent, Role.PURSUER, env_seed=1, log_dir=tmp_path, progress=False)
    history = trainer.learn(tiny_config.frames)
    assert trainer.frames == len(history) * tiny_config.frames_per_rollout >= tiny_config.frames
    early = np.nanmean([row["episode/win_rate"] for row in history[:3]])
    late = np.nanmean([row["episode/win_rate"] for row in history[-3:]])
    # An outcome rate, not a trajectory: over seeds 1-8 (a stand-in for another machine's rounding) the
    # late win rate was 1.0 every time and the early one 0.08-0.68, so both margins hold with room.
    assert late > 0.9 and late > early + 0.2, (early, late)
    with open(tmp_path / "train_log.csv") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == len(history)
    for column in ("loss/surrogate", "loss/value", "policy/kl", "policy/learning_rate",
                   "value/explained_variance", "episode/capture", "time/frames_per_second"):
        assert column in rows[0]


def test_the_log_is_rewritten_at_most_every_interval_and_complete_when_learn_returns(
        toy_env_factory, tiny_config, tmp_path, monkeypatch):
    import skyduel.oracles.ppo.trainer as trainer_module

    env = toy_env_factory(tiny_config.num_envs, seed=1)
    trainer = Trainer(env, PPO(24, 4, tiny_config, seed=1), Role.PURSUER, env_seed=1, log_dir=tmp_path,
                      progress=False, tensorboard=False)
    writes = []
    original = trainer.write_csv
    monkeypatch.setattr(trainer, "write_csv", lambda path: (writes.append(len(trainer.history)),
                                                            original(path)))
    monkeypatch.setattr(trainer_module, "CSV_WRITE_SECONDS", 3600.0)
    history = trainer.learn(tiny_config.frames_per_rollout * 4)
    history = trainer.learn(tiny_config.frames_per_rollout * 2)
    # the first row (no write yet), then only the end of each call (the interval is long): not one per
    # iteration
    assert writes == [1, 4, 6], writes
    with open(tmp_path / "train_log.csv") as stream:
        assert len(list(csv.DictReader(stream))) == len(history) == 6


class ToyOracle(PPOOracle):
    """The PPO oracle on the toy env (the opponent mixture is ignored)."""

    def __init__(self, config, env_class):
        super().__init__(config, progress=False, tensorboard=False)
        self.env_class = env_class

    def make_env(self, role, opponents, probabilities, seed):
        return self.env_class(self.config.num_envs, seed=seed)


def test_oracle_writes_outputs_and_warm_starts(toy_env_factory, tiny_config, tmp_path):
    config = dataclasses.replace(tiny_config, frames=tiny_config.frames_per_rollout * 2)
    oracle = ToyOracle(config, toy_env_factory)
    first = oracle.train("pursuer", [IdleEvader()], [1.0], seed=0, log_dir=tmp_path / "g0")
    assert isinstance(first, NeuralPolicy) and first.role is Role.PURSUER
    for name in ("policy.pt", "policy.onnx", "train_log.csv"):
        assert (tmp_path / "g0" / name).is_file()
    loaded = load_policy(tmp_path / "g0")
    obs = np.random.default_rng(0).normal(size=(8, 24)).astype(np.float32)
    np.testing.assert_allclose(loaded.act(obs), first.act(obs), atol=1e-6)
    learning_rate = first.agent_state["agent"]["learning_rate"]

    oracle.train("pursuer", [IdleEvader()], [1.0], frames=0, warm_start=tmp_path / "g0", seed=1)
    full = oracle.last_trainer.agent
    assert full.learning_rate == learning_rate and full.optimizer.state_dict()["state"]
    np.testing.assert_array_equal(NeuralPolicy(DeterministicActor(full.model), "pursuer").act(obs),
                                  first.act(obs))

    oracle.train("pursuer", [IdleEvader()], [1.0], frames=0, warm_start=first, seed=1,
                         warm_start_mode="policy")
    policy_only = oracle.last_trainer.agent
    assert policy_only.learning_rate == config.learning_rate
    assert not policy_only.optimizer.state_dict()["state"]
    assert torch.equal(policy_only.model.actor[0].weight, full.model.actor[0].weight)

    oracle.train("pursuer", [IdleEvader()], [1.0], frames=0, warm_start=first, seed=1,
                         warm_start_mode="fresh")
    assert not torch.equal(oracle.last_trainer.agent.model.actor[0].weight, full.model.actor[0].weight)

    with pytest.raises(ValueError, match="pursuer policy, training a evader"):
        oracle.train("evader", [IdleEvader()], [1.0], frames=0, warm_start=first)
    with pytest.raises(ValueError, match="one probability per opponent"):
        oracle.train("pursuer", [IdleEvader()], [0.5, 0.5])


@pytest.mark.parametrize("role", [Role.PURSUER, Role.EVADER])
def test_own_flight_out_is_terminal_only_when_configured_and_only_for_the_learner(toy_env_factory,
                                                                                tiny_config, role):
    # The toy env's flight out is outcome 3 (PURSUER_OOB), a truncation: for a pursuer learner it is its
    # own flight out (value 0 under "termination"), for an evader learner the opponent's (still bootstrapped).
    fast = type("FastToy", (toy_env_factory,), {"speed": 20.0})  # big steps: many flights out
    for mode in ("truncation", "termination"):
        config = dataclasses.replace(tiny_config, own_out_of_bounds=mode)
        env = _RecordingEnv(fast(32, seed=0, horizon=5))
        agent = PPO(24, 4, config, seed=0)
        trainer = Trainer(env, agent, role, env_seed=0, progress=False)
        trainer._reset()
        trainer._rollout()
        storage = trainer.storage
        outcomes = np.stack([info["outcome"] for info in env.infos])
        exits = torch.from_numpy(outcomes == 3)
        timeouts = torch.from_numpy(outcomes == 2)
        assert exits.any() and timeouts.any()
        own_terminal = mode == "termination" and role is Role.PURSUER
        assert bool(storage.terminated[exits].all()) is own_terminal
        assert not storage.terminated[timeouts].any()  # the timeout stays a truncation in every mode
        assert storage.truncated[exits].all()  # the env's flags are kept
        storage.compute_returns(torch.zeros(32), config.gamma, config.lam)
        ended_rewards = storage.rewards[exits]
        target_is_reward = torch.isclose(storage.returns[exits], ended_rewards, atol=1e-5)
        if own_terminal:  # value target of the last step = its reward (the -10), nothing after it
            assert target_is_reward.all()
        else:  # bootstrapped with the critic on the out-of-arena observation
            assert not target_is_reward.all()


@pytest.mark.parametrize("role", [Role.PURSUER, Role.EVADER])
def test_opponent_flight_out_reward_goes_to_the_learner_whose_opponent_flew_out(toy_env_factory, tiny_config,
                                                                               role):
    # The toy env's flights out are all the pursuer's (outcome 3): an evader learner gets the bonus at those
    # steps and nowhere else; a pursuer learner (its own flight out) gets nothing extra.
    fast = type("FastToy", (toy_env_factory,), {"speed": 20.0})
    config = dataclasses.replace(tiny_config, opponent_out_of_bounds_reward=7.0)
    env = _RecordingEnv(fast(32, seed=0, horizon=5))
    trainer = Trainer(env, PPO(24, 4, config, seed=0), role, env_seed=0, progress=False)
    trainer._reset()
    trainer._rollout()
    exits = np.stack([info["outcome"] for info in env.infos]) == 3
    assert exits.any()
    expected = np.stack(env.rewards) + (7.0 * exits if role is Role.EVADER else 0.0)
    assert trainer.storage.rewards.numpy() == pytest.approx(expected, abs=1e-5)
