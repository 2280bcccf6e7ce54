"""Rollout buffer and generalized advantage estimation with terminal vs truncation bootstrapping.

Paper, "Termination and truncation": capture is terminal (bootstrap value 0); out-of-bounds and timeout
are truncations bootstrapped with the critic on the pre-reset observation, V(o_{t+1}) from
``info["final_obs"]`` (rsl_rl instead uses V(o_t), see its GitHub issue #151).
"""

from __future__ import annotations

import torch

__all__ = ["RolloutStorage", "compute_gae"]


def compute_gae(rewards: torch.Tensor, values: torch.Tensor, last_values: torch.Tensor,
                terminated: torch.Tensor, truncated: torch.Tensor, final_values: torch.Tensor,
                gamma: float, lam: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Return ``(advantages, returns)``, each (T, N), of a rollout.

    ``rewards``, ``values``, ``terminated``, ``truncated``, ``final_values`` are (T, N): ``values[t]`` is
    V(o_t); ``final_values[t]`` is V(final o_{t+1}) for rows that ended at step t (read only where
    truncated and not terminated); ``last_values`` (N,) is V(o_T) of the observation after the rollout.
    An episode that ends at t cuts the GAE chain; its next value is 0 when terminated (terminated wins
    over truncated), ``final_values[t]`` when truncated, else ``values[t + 1]``.
    """
    steps = rewards.shape[0]
    terminated = terminated.bool()
    truncated = truncated.bool()
    done = terminated | truncated
    next_values = torch.cat([values[1:], last_values.unsqueeze(0)], dim=0)
    next_values = torch.where(truncated, final_values, next_values)
    next_values = torch.where(terminated, torch.zeros_like(next_values), next_values)
    deltas = rewards + gamma * next_values - values
    carry = (~done).to(rewards.dtype) * (gamma * lam)
    advantages = torch.zeros_like(rewards)
    running = torch.zeros_like(last_values)
    for t in reversed(range(steps)):  # loop over time only; every game is vectorized
        running = deltas[t] + carry[t] * running
        advantages[t] = running
    return advantages, advantages + values


class RolloutStorage:
    """Fixed-size (T, N) buffers of one rollout on one torch device."""

    def __init__(self, steps: int, num_envs: int, obs_size: int, action_size: int,
                 device: torch.device | str = "cpu") -> None:
        """Allocate float32 buffers for ``steps`` x ``num_envs`` transitions."""
        self.steps = int(steps)
        self.num_envs = int(num_envs)
        self.device = torch.device(device)

        def zeros(*shape: int, dtype: torch.dtype = torch.float32) -> torch.Tensor:
            return torch.zeros(self.steps, self.num_envs, *shape, dtype=dtype, device=self.device)

        self.obs = zeros(obs_size)
        self.actions = zeros(action_size)
        self.log_probs = zeros()
        self.values = zeros()
        self.rewards = zeros()
        self.terminated = zeros(dtype=torch.bool)
        self.truncated = zeros(dtype=torch.bool)
        self.final_values = zeros()
        self.action_means = zeros(action_size)
        self.action_stds = zeros(action_size)
        self.advantages = zeros()
        self.returns = zeros()
        self.step = 0

    def clear(self) -> None:
        """Start filling from the first step again."""
        self.step = 0

    @property
    def full(self) -> bool:
        """Whether every step of the rollout has been written."""
        return self.step >= self.steps

    def add(self, obs: torch.Tensor, actions: torch.Tensor, log_probs: torch.Tensor, values: torch.Tensor,
            action_means: torch.Tensor, action_stds: torch.Tensor, rewards: torch.Tensor,
            terminated: torch.Tensor, truncated: torch.Tensor, final_values: torch.Tensor) -> None:
        """Write one step of transitions (each row one game)."""
        if self.full:
            raise RuntimeError(f"rollout storage is full ({self.steps} steps); call clear() first")
        t = self.step
        self.obs[t] = obs
        self.actions[t] = actions
        self.log_probs[t] = log_probs
        self.values[t] = values
        self.action_means[t] = action_means
        self.action_stds[t] = action_stds
        self.rewards[t] = rewards
        self.terminated[t] = terminated
        self.truncated[t] = truncated
        self.final_values[t] = final_values
        self.step += 1

    def compute_returns(self, last_values: torch.Tensor, gamma: float, lam: float) -> None:
        """Fill ``advantages`` and ``returns`` by GAE (see ``compute_gae``)."""
        self.advantages, self.returns = compute_gae(
            self.rewards, self.values, last_values, self.terminated, self.truncated, self.final_values,
            gamma, lam)

    def flat(self) -> dict[str, torch.Tensor]:
        """Return the training tensors flattened to (T * N, ...)."""
        names = ("obs", "actions", "log_probs", "values", "advantages", "returns", "action_means",
                 "action_stds")
        return {name: getattr(self, name).flatten(0, 1) for name in names}
