"""Kickstarting: a handcrafted teacher's actions on the learner's own states keep pulling the actor to it.

Schmitt et al. 2018, "Kickstarting Deep Reinforcement Learning" (arXiv:1803.03835), add a distillation term
from a teacher policy to the RL loss. Here the term is its own small phase after each PPO update, so the
PPO update itself (clipping, KL-adaptive learning rate) is unchanged: during the rollout the teacher is
evaluated on every learner observation (it keeps its own per-game state and is reset where episodes end),
then ``steps`` Adam steps on random mini-batches of the rollout regress the actor mean on the teacher's
actions. Why it is needed here: under the paper's rewards the capture bonus fades with the closing speed
(beta), so PPO alone drifts away from the fast interceptions that let FRPN catch reactive (APF) evaders;
the teacher term keeps that skill while PPO adapts to the learned evaders.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import torch

from skyduel.policy import Policy

__all__ = ["Kickstart", "KickstartBuffer"]


@dataclasses.dataclass
class Kickstart:
    """A teacher policy and the size of its distillation phase."""

    teacher: Policy
    steps: int = 4
    """Adam steps of the distillation phase after each PPO update."""
    batch_size: int = 4096
    """Rollout samples per distillation step."""
    learning_rate: float = 3e-4
    """Adam learning rate of the distillation phase (the actor's parameters only)."""


class KickstartBuffer:
    """Collects the teacher's actions during a rollout and runs the distillation phase on them."""

    def __init__(self, kickstart: Kickstart, agent: Any, rollout_steps: int, num_envs: int,
                 seed: int) -> None:
        """Allocate the teacher-action buffer and the phase's own optimizer and generator."""
        self.kickstart = kickstart
        self.agent = agent
        self.actions = torch.zeros(rollout_steps, num_envs, agent.model.action_size, device=agent.device)
        self.optimizer = torch.optim.Adam(agent.model.actor.parameters(), lr=kickstart.learning_rate)
        self.generator = torch.Generator(device=agent.device).manual_seed(int(seed) + 3)
        self.rng = np.random.default_rng([int(seed), 0x4B49434B])  # "KICK": the teacher's resets
        self.kickstart.teacher.reset(np.ones(num_envs, dtype=bool), self.rng)

    def record(self, step: int, obs: torch.Tensor) -> None:
        """Store the teacher's (clamped) actions for the learner's observations of rollout ``step``."""
        actions = np.asarray(self.kickstart.teacher.act(obs.cpu().numpy()), dtype=np.float32)
        self.actions[step] = torch.from_numpy(np.clip(actions, -1.0, 1.0)).to(self.actions.device)

    def episodes_ended(self, done: torch.Tensor) -> None:
        """Start new teacher episodes in the games that ended."""
        self.kickstart.teacher.reset(done.cpu().numpy(), self.rng)

    def distill(self, obs: torch.Tensor) -> float:
        """Run the distillation phase on the rollout's observations (steps, N, obs); return the mean loss."""
        flat_obs = obs.reshape(-1, obs.shape[-1])
        flat_actions = self.actions.reshape(-1, self.actions.shape[-1])
        total = 0.0
        for _ in range(self.kickstart.steps):
            index = torch.randint(flat_obs.shape[0], (min(self.kickstart.batch_size, flat_obs.shape[0]),),
                                  generator=self.generator, device=flat_obs.device)
            loss = (self.agent.model.action_mean(flat_obs[index]) - flat_actions[index]).square().mean()
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            self.optimizer.step()
            total += float(loss.detach())
        return total / max(self.kickstart.steps, 1)
