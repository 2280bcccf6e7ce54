"""PPO update (rsl_rl's maths): clipped surrogate, clipped value loss, entropy bonus, gradient-norm clip and
the KL-adaptive learning rate applied per mini-batch."""

from __future__ import annotations

import contextlib
import math
from typing import Any

import torch
from torch import nn

from skyduel.oracles.ppo.config import PPOConfig
from skyduel.oracles.ppo.networks import ActorCritic
from skyduel.oracles.ppo.storage import RolloutStorage

__all__ = ["PPO", "adapt_learning_rate", "clipped_surrogate_loss", "gaussian_kl", "value_loss"]


def gaussian_kl(mean_old: torch.Tensor, std_old: torch.Tensor, mean_new: torch.Tensor,
                std_new: torch.Tensor) -> torch.Tensor:
    """Exact KL(old || new) of diagonal Gaussians, summed over the last axis: shape (M,)."""
    terms = (torch.log(std_new / std_old)
             + (std_old.square() + (mean_old - mean_new).square()) / (2.0 * std_new.square()) - 0.5)
    return terms.sum(dim=-1)


def adapt_learning_rate(learning_rate: float, kl: float, desired_kl: float, minimum: float = 1e-5,
                        maximum: float = 1e-2) -> float:
    """rsl_rl's rule: KL > 2 x target -> lr / 1.5 (floor ``minimum``); 0 < KL < target / 2 -> lr x 1.5."""
    if kl > 2.0 * desired_kl:
        return max(minimum, learning_rate / 1.5)
    if 0.0 < kl < desired_kl / 2.0:
        return min(maximum, learning_rate * 1.5)
    return learning_rate


def clipped_surrogate_loss(log_probs: torch.Tensor, old_log_probs: torch.Tensor, advantages: torch.Tensor,
                           clip: float) -> torch.Tensor:
    """Clipped policy loss ``mean(max(-A r, -A clip(r, 1 - e, 1 + e)))``, r = exp(logp - logp_old)."""
    ratio = torch.exp(log_probs - old_log_probs)
    unclipped = -advantages * ratio
    clipped = -advantages * ratio.clamp(1.0 - clip, 1.0 + clip)
    return torch.max(unclipped, clipped).mean()


def value_loss(values: torch.Tensor, old_values: torch.Tensor, returns: torch.Tensor,
               clip: float | None) -> torch.Tensor:
    """Squared value error; with ``clip``, the max with the update clipped around ``old_values``."""
    unclipped = (values - returns).square()
    if clip is None:
        return unclipped.mean()
    clipped_values = old_values + (values - old_values).clamp(-clip, clip)
    return torch.max(unclipped, (clipped_values - returns).square()).mean()


def _initialize(model: nn.Module, generator: torch.Generator) -> None:
    """PyTorch's default Linear initialization, drawn from ``generator`` instead of the global RNG."""
    for module in model.modules():
        if isinstance(module, nn.Linear):
            nn.init.kaiming_uniform_(module.weight, a=math.sqrt(5.0), generator=generator)
            bound = 1.0 / math.sqrt(module.in_features)
            nn.init.uniform_(module.bias, -bound, bound, generator=generator)


class PPO:
    """The learning agent: actor-critic, Adam, learning rate and the generator for sampling and shuffling."""

    def __init__(self, obs_size: int, action_size: int, config: PPOConfig, seed: int = 0,
                 device: torch.device | str | None = None) -> None:
        """Build a fresh agent; ``seed`` fixes the initial weights, action noise and mini-batch shuffles."""
        self.config = config
        self.device = torch.device(device if device is not None else config.device)
        init_generator = torch.Generator().manual_seed(int(seed))
        model = ActorCritic(obs_size, action_size, config.actor_hidden, config.critic_hidden,
                            config.init_std, config.normalize_observations)
        _initialize(model, init_generator)
        self.model = model.to(self.device)
        self.learning_rate = float(config.learning_rate)
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=self.learning_rate)
        self.generator = torch.Generator(device=self.device).manual_seed(int(seed) + 1)

    @torch.no_grad()
    def act(self, obs: torch.Tensor) -> dict[str, torch.Tensor]:
        """Sample actions for ``obs`` (N, obs_size): actions, log_probs, values, action_means, action_stds."""
        mean = self.model.action_mean(obs)
        std = self.model.action_std().expand_as(mean)
        noise = torch.randn(mean.shape, generator=self.generator, device=mean.device, dtype=mean.dtype)
        actions = mean + std * noise
        log_probs = torch.distributions.Normal(mean, std).log_prob(actions).sum(dim=-1)
        return {"actions": actions, "log_probs": log_probs, "values": self.model.value(obs),
                "action_means": mean, "action_stds": std}

    @torch.no_grad()
    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """Critic estimate V(obs), (N,)."""
        return self.model.value(obs)

    def _set_learning_rate(self, learning_rate: float) -> None:
        """Apply a new learning rate to the optimizer."""
        self.learning_rate = float(learning_rate)
        for group in self.optimizer.param_groups:
            group["lr"] = self.learning_rate

    def update(self, storage: RolloutStorage) -> dict[str, float]:
        """Run epochs x mini-batches of PPO on a filled storage (returns computed); return mean stats."""
        config = self.config
        data = storage.flat()
        advantages = data["advantages"]
        if config.normalize_advantages:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        total = advantages.shape[0]
        batch_size = total // config.num_mini_batches
        order = torch.randperm(config.num_mini_batches * batch_size, generator=self.generator,
                               device=self.device)
        sums = {"loss/surrogate": 0.0, "loss/value": 0.0, "loss/entropy": 0.0, "policy/kl": 0.0,
                "policy/clip_fraction": 0.0}
        count = 0
        for _ in range(config.num_epochs):
            for start in range(0, config.num_mini_batches * batch_size, batch_size):
                index = order[start:start + batch_size]
                stats = self._mini_batch_step({key: value[index] for key, value in data.items()},
                                              advantages[index])
                for key, value in stats.items():
                    sums[key] += value
                count += 1
        result = {key: value / count for key, value in sums.items()}
        result["policy/learning_rate"] = self.learning_rate
        result["policy/mean_std"] = float(self.model.action_std().detach().mean())
        result["value/explained_variance"] = explained_variance(data["values"], data["returns"])
        return result

    def _mini_batch_step(self, batch: dict[str, torch.Tensor], advantages: torch.Tensor) -> dict[str, float]:
        """One gradient step; the learning rate adapts first on the KL of this mini-batch (rsl_rl order)."""
        config = self.config
        distribution = self.model.distribution(batch["obs"])
        log_probs = distribution.log_prob(batch["actions"]).sum(dim=-1)
        entropy = distribution.entropy().sum(dim=-1).mean()
        values = self.model.value(batch["obs"])
        with torch.no_grad():
            kl = float(gaussian_kl(batch["action_means"], batch["action_stds"], distribution.mean,
                                   distribution.stddev).mean())
            clip_fraction = float(((torch.exp(log_probs - batch["log_probs"]) - 1.0).abs() > config.clip)
                                  .float().mean())
        if config.schedule == "adaptive":
            self._set_learning_rate(adapt_learning_rate(self.learning_rate, kl, config.desired_kl,
                                                        config.min_learning_rate, config.max_learning_rate))
        surrogate = clipped_surrogate_loss(log_probs, batch["log_probs"], advantages, config.clip)
        critic_loss = value_loss(values, batch["values"], batch["returns"],
                                 config.clip if config.clip_value_loss else None)
        loss = surrogate + config.value_coef * critic_loss - config.entropy_coef * entropy
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(self.model.parameters(), config.max_grad_norm)
        self.optimizer.step()
        return {"loss/surrogate": surrogate.item(), "loss/value": critic_loss.item(),
                "loss/entropy": entropy.item(), "policy/kl": kl, "policy/clip_fraction": clip_fraction}

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: networks, normalizer, optimizer, lr, generator state."""
        return {"model": self.model.state_dict(), "optimizer": self.optimizer.state_dict(),
                "learning_rate": self.learning_rate, "generator": self.generator.get_state()}

    def load_state_dict(self, state: dict[str, Any], *, optimizer: bool = True) -> None:
        """Restore from ``state_dict()``; ``optimizer=False`` keeps a fresh optimizer and the config's lr."""
        self.model.load_state_dict(state["model"])
        if optimizer:
            self.optimizer.load_state_dict(state["optimizer"])
            self._set_learning_rate(float(state["learning_rate"]))
            # A generator state saved on another device type (CPU vs CUDA) does not fit; keep this
            # agent's seeded generator then. Exact resumption needs the same device.
            with contextlib.suppress(RuntimeError):
                self.generator.set_state(state["generator"].cpu())


def explained_variance(values: torch.Tensor, returns: torch.Tensor) -> float:
    """``1 - Var(returns - values) / Var(returns)`` (NaN when the returns are constant)."""
    variance = float(returns.var())
    if variance == 0.0:
        return float("nan")
    return 1.0 - float((returns - values).var()) / variance
