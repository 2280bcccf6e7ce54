"""``ImitationOracle``: DAgger of a handcrafted teacher into the PPO actor-critic, as a warm start for PPO.

Plain behaviour cloning of a handcrafted controller (e.g. FRPN) into an MLP fails where the learner drifts
into states the teacher never visited (covariate shift; Ross, Gordon and Bagnell 2011, "A Reduction of
Imitation Learning and Structured Prediction to No-Regret Online Learning", AISTATS). DAgger fixes that by
letting the learner fly and labelling *its* states with the teacher's action. Each round here:

1. plays ``steps_per_round`` policy steps of the training game (domain randomization on) against the
   opponent mixture; in every game and step the teacher's action is executed with probability
   ``beta_k = teacher_decay ** k`` and the learner's deterministic (mean) action otherwise; the teacher
   is evaluated on every state (it keeps its own per-game state, such as the cascade's integrator);
2. adds every (observation, teacher action) pair to the aggregated data set;
3. fits the actor mean to the teacher actions by mean-squared error over the aggregated data.

The last round also records the learner's rewards; the critic is fitted to their discounted returns
(episode ends and the window end cut the sum, the tail of ``value_tail`` steps is not used as a target), so
that PPO fine-tuning starts from an actor-critic whose value already fits the cloned policy. The result is a
regular PPO checkpoint (``policy.pt``) with the action std set to ``init_std``, so ``PPOOracle`` continues
from it with ``warm_start_mode="policy"`` (fresh optimizer).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from skyduel.errors import ConfigError
from skyduel.game.env import ACTION_DIM as ACTION_SIZE
from skyduel.game.observation import OBS_DIM as OBS_SIZE
from skyduel.io import atomic_write_with
from skyduel.oracles.imitation_config import ImitationConfig
from skyduel.oracles.ppo.algorithm import PPO
from skyduel.oracles.ppo.checkpoint import checkpoint_payload, export_onnx
from skyduel.oracles.ppo.config import PPOConfig
from skyduel.oracles.ppo.networks import DeterministicActor
from skyduel.oracles.ppo.policy import NeuralPolicy
from skyduel.policy import Policy, Role, as_policy

__all__ = ["ImitationConfig", "ImitationOracle"]



class ImitationOracle:
    """Clones the handcrafted policy ``teacher`` into a PPO actor-critic by DAgger against a mixture."""

    name = "imitation"

    def __init__(self, teacher: str = "frpn", config: ImitationConfig | None = None,
                 ppo_config: PPOConfig | None = None, game_config: Any = None) -> None:
        """``teacher`` is a registered policy name; ``ppo_config`` fixes the checkpoint's network shapes."""
        self.teacher = teacher
        self.config = config or ImitationConfig()
        self.ppo_config = ppo_config or PPOConfig.cpu()
        self.game_config = game_config
        self.history: list[dict[str, float]] = []

    def best_response(self, role: str, opponents: Sequence[Any], mixture: np.ndarray, *,
                      budget: int | None = None, warm_start: Any | None = None, seed: int = 0,
                      folder: Path | None = None, generation: int = 0) -> Policy:
        """The ``skyduel.egta.Oracle`` call: the clone (``train``) into ``folder``, named ``folder.name``; the
        DAgger rounds are ``config``'s (``budget`` and ``warm_start`` do not apply to a clone)."""
        policies = [as_policy(member, self.config.num_envs, seed + index)
                    for index, member in enumerate(opponents)]
        policy, _ = self.train(role, policies, [float(p) for p in mixture], seed, folder,
                               folder.name if folder is not None else None)
        return policy

    def train(self, role: Role | str, opponents: Sequence[Policy], probabilities: Sequence[float],
              seed: int = 0, log_dir: str | Path | None = None,
              name: str | None = None) -> tuple[NeuralPolicy, dict[str, Any]]:
        """Clone the teacher against the mixture; return the frozen policy and its checkpoint dict."""
        from skyduel.game import OpponentMixtureEnv, PursuitEvasionEnv
        from skyduel.oracles.registry import make_policy, policy_entry

        role = Role(role)
        config = self.config
        teacher_role = policy_entry(self.teacher).role
        if teacher_role is not role:
            raise ConfigError(f"imitation teacher {self.teacher!r} is a {teacher_role.value} policy, "
                              f"the learner is a {role.value}")
        torch.set_num_threads(self.ppo_config.torch_threads)
        agent = PPO(OBS_SIZE, ACTION_SIZE, dataclasses.replace(self.ppo_config, device="cpu"), seed=seed)
        game = PursuitEvasionEnv(config.num_envs, self.game_config, seed, condition="training")
        env = OpponentMixtureEnv(game, role, list(opponents), list(probabilities), seed=seed)
        teacher = make_policy(self.teacher, config.num_envs, self.game_config, seed)
        rng = np.random.default_rng([int(seed), 0x444147])  # "DAG": this oracle's own stream
        generator = torch.Generator().manual_seed(int(seed) + 2)
        optimizer = torch.optim.Adam([*agent.model.actor.parameters(), *agent.model.critic.parameters()],
                                     lr=config.learning_rate)
        self.history = []
        obs_store: list[np.ndarray] = []
        action_store: list[np.ndarray] = []
        obs, _ = env.reset(seed=seed)
        teacher.reset(np.ones(config.num_envs, dtype=bool), rng)
        start = time.perf_counter()
        for round_index in range(config.rounds):
            beta = config.teacher_decay ** round_index
            last = round_index == config.rounds - 1
            obs, batch = self._collect(env, teacher, agent, obs, beta, rng, record_rewards=last)
            if round_index == 0:
                agent.model.update_normalizer(torch.from_numpy(batch["obs"].reshape(-1, OBS_SIZE)))
            obs_store.append(batch["obs"].reshape(-1, OBS_SIZE))
            action_store.append(batch["teacher"].reshape(-1, ACTION_SIZE))
            data_obs, data_actions = _aggregate(obs_store, action_store, config.max_samples)
            loss = self._fit_actor(agent, optimizer, data_obs, data_actions, generator)
            row = {"round": round_index, "beta": beta, "samples": len(data_obs), "loss/imitation": loss,
                   "episode/win_rate": batch["win_rate"], "time/total_s": time.perf_counter() - start}
            if last:
                row["loss/value"] = self._fit_critic(agent, optimizer, batch, generator)
            self.history.append(row)
        with torch.no_grad():
            agent.model.log_std.fill_(math.log(config.init_std))
        name = name or f"imitation-{self.teacher}-s{seed}"
        samples = sum(len(part) for part in obs_store)
        metadata = {"imitation": dataclasses.asdict(config), "teacher": self.teacher,
                    "imitation_samples": samples}
        payload = checkpoint_payload(agent, role, name=name, frames=0, iteration=0, metadata=metadata)
        policy = NeuralPolicy(DeterministicActor(agent.model), role, name, "cpu", agent_state=payload)
        if log_dir is not None:
            self._write(Path(log_dir), payload, policy)
        return policy, payload

    def _collect(self, env: Any, teacher: Policy, agent: PPO, obs: np.ndarray, beta: float,
                 rng: np.random.Generator, record_rewards: bool) -> tuple[np.ndarray, dict[str, Any]]:
        """Play one round; return the next observation and the round's arrays (steps, games, ...)."""
        from skyduel.game.outcome import wins

        config = self.config
        steps, games = config.steps_per_round, config.num_envs
        observations = np.empty((steps, games, OBS_SIZE), dtype=np.float32)
        labels = np.empty((steps, games, ACTION_SIZE), dtype=np.float32)
        rewards = np.zeros((steps, games), dtype=np.float32)
        dones = np.zeros((steps, games), dtype=bool)
        won = ended = 0
        for step in range(steps):
            observations[step] = obs
            expert = np.clip(np.asarray(teacher.act(obs), dtype=np.float32), -1.0, 1.0)
            labels[step] = expert
            with torch.no_grad():
                observed = torch.from_numpy(obs)
                learner = agent.model.action_mean(observed).clamp(-1.0, 1.0)
                if agent.model.geofence is not None:  # the student flies as it will be deployed
                    learner = agent.model.geofence(observed, learner)
                learner = learner.numpy()
            use_teacher = rng.random(games) < beta
            actions = np.where(use_teacher[:, None], expert, learner)
            obs, reward, terminated, truncated, info = env.step(actions)
            obs = np.asarray(obs, dtype=np.float32)
            done = np.asarray(terminated) | np.asarray(truncated)
            rewards[step] = reward
            dones[step] = done
            if done.any():
                outcome = np.asarray(info["outcome"])[done]
                won += int(wins(outcome, env.role).sum())
                ended += int(done.sum())
                teacher.reset(done, rng)
        batch = {"obs": observations, "teacher": labels, "win_rate": won / ended if ended else float("nan")}
        if record_rewards:
            batch["rewards"], batch["dones"] = rewards, dones
        return obs, batch

    def _fit_actor(self, agent: PPO, optimizer: torch.optim.Optimizer, obs: np.ndarray,
                   actions: np.ndarray, generator: torch.Generator) -> float:
        """Regress the actor mean on the teacher actions; return the last epoch's mean loss."""
        inputs, targets = torch.from_numpy(obs), torch.from_numpy(actions)
        return self._regress(agent.model.action_mean, inputs, targets, optimizer, self.config.epochs,
                             generator)

    def _fit_critic(self, agent: PPO, optimizer: torch.optim.Optimizer, batch: dict[str, Any],
                    generator: torch.Generator) -> float:
        """Regress the critic on the last round's discounted returns; return the final mean loss."""
        returns = _discounted_returns(batch["rewards"], batch["dones"], self.ppo_config.gamma)
        usable = self.config.steps_per_round - self.config.value_tail
        inputs = torch.from_numpy(batch["obs"][:usable].reshape(-1, OBS_SIZE))
        targets = torch.from_numpy(returns[:usable].reshape(-1))
        return self._regress(agent.model.value, inputs, targets, optimizer, self.config.value_epochs,
                             generator)

    def _regress(self, model: Any, inputs: torch.Tensor, targets: torch.Tensor,
                 optimizer: torch.optim.Optimizer, epochs: int, generator: torch.Generator) -> float:
        """Mean-squared-error regression of ``model(inputs)`` on ``targets`` in shuffled mini-batches;
        return the last epoch's mean loss."""
        loss_sum = 0.0
        for _ in range(epochs):
            loss_sum, batches = 0.0, 0
            for index in _batches(len(inputs), self.config.batch_size, generator):
                loss = (model(inputs[index]) - targets[index]).square().mean()
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                optimizer.step()
                loss_sum, batches = loss_sum + float(loss.detach()), batches + 1
            loss_sum /= max(batches, 1)
        return loss_sum

    def _write(self, folder: Path, payload: dict[str, Any], policy: NeuralPolicy) -> None:
        """Write policy.pt, policy.onnx and imitation_log.csv into ``folder``."""
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_with(folder / "policy.pt", lambda temporary: torch.save(payload, temporary))
        export_onnx(policy, folder / "policy.onnx")
        frame = pd.DataFrame(self.history)
        atomic_write_with(folder / "imitation_log.csv", lambda path: frame.to_csv(path, index=False))


def _aggregate(obs: list[np.ndarray], actions: list[np.ndarray], cap: int) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate the rounds' samples, keeping the newest ``cap``."""
    data_obs, data_actions = np.concatenate(obs), np.concatenate(actions)
    return data_obs[-cap:], data_actions[-cap:]


def _batches(count: int, size: int, generator: torch.Generator) -> list[torch.Tensor]:
    """A seeded shuffle of ``range(count)`` cut into mini-batches of ``size``."""
    order = torch.randperm(count, generator=generator)
    return [order[start:start + size] for start in range(0, count, size)]


def _discounted_returns(rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
    """Discounted reward sums (steps, games) that stop at episode ends and at the window end."""
    returns = np.zeros_like(rewards)
    running = np.zeros(rewards.shape[1], dtype=np.float32)
    for step in range(rewards.shape[0] - 1, -1, -1):
        running = rewards[step] + gamma * running * (~dones[step])
        returns[step] = running
    return returns
