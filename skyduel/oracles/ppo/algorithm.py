"""PPO update (rsl_rl's maths): clipped surrogate, clipped value loss, entropy bonus, gradient-norm clip and
the KL-adaptive learning rate applied per mini-batch.

Speed on a CPU (``benchmarks/ppo.py`` counts the FLOPs and compares with the matmul limit): observations
are normalized once per update, a mini-batch is two gathers, the Gaussian terms are computed in one pass
(``ppo_losses``) and the statistics stay tensors until the end; all of that equals the plain formulation
bit for bit. Two options change float rounding only: fused Adam (``fused_optimizer``, default off so that
runs reproduce the recorded results bit for bit on one machine; ~5% of the update) and
``torch.compile`` of the loss (``compile_update``, default off: it pays only on long runs, see
``CompiledLosses``).
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Callable
from typing import Any

import torch
from torch import nn

from skyduel.oracles.ppo.config import PPOConfig
from skyduel.oracles.ppo.networks import ActorCritic, mlp_forward
from skyduel.oracles.ppo.precision import resolve_update_precision
from skyduel.oracles.ppo.retention import RetentionBuffer, retention_loss
from skyduel.oracles.ppo.storage import RolloutStorage

__all__ = ["PPO", "adapt_learning_rate", "clipped_surrogate_loss", "gaussian_kl", "ppo_losses",
           "value_loss"]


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
    return _surrogate_from_ratio(torch.exp(log_probs - old_log_probs), advantages, clip)


def _surrogate_from_ratio(ratio: torch.Tensor, advantages: torch.Tensor, clip: float) -> torch.Tensor:
    """``clipped_surrogate_loss`` given the probability ratio r (so the update computes r once)."""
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



_STAT_NAMES = ("loss/surrogate", "loss/value", "loss/entropy", "policy/kl", "policy/clip_fraction")
_KL = _STAT_NAMES.index("policy/kl")
_HALF_LOG_TWO_PI = math.log(math.sqrt(2 * math.pi))
_ENTROPY_CONSTANT = 0.5 + 0.5 * math.log(2 * math.pi)


def gaussian_log_prob(actions: torch.Tensor, mean: torch.Tensor, std: torch.Tensor) -> torch.Tensor:
    """Log-density of ``actions`` under the diagonal Gaussian (mean, std), summed over the action axis:
    ``torch.distributions.Normal.log_prob``'s operations, without its argument checks (same bits)."""
    return (-((actions - mean) ** 2) / (2 * std**2) - std.log() - _HALF_LOG_TWO_PI).sum(dim=-1)


def _pack_rollout(data: dict[str, torch.Tensor], advantages: torch.Tensor) -> torch.Tensor:
    """The per-frame training targets side by side in one (M, 3A + 4) tensor, so a mini-batch is one
    gather: actions, old log-prob, old value, return, advantage, old action mean, old action std; with
    retention (``skyduel.oracles.ppo.retention``) also the predecessor's mean action and the mask,
    (M, 4A + 5)."""
    columns = (data["actions"], data["log_probs"].unsqueeze(1), data["values"].unsqueeze(1),
               data["returns"].unsqueeze(1), advantages.unsqueeze(1), data["action_means"],
               data["action_stds"])
    if "teacher_means" in data:  # retention: the predecessor's mean action and the retained-game mask
        columns = (*columns, data["teacher_means"], data["retained"].unsqueeze(1))
    return torch.cat(columns, dim=1)


def ppo_losses(model: ActorCritic, obs: torch.Tensor, batch: torch.Tensor, clip: float,
               value_clip: float | None, value_coef: float, entropy_coef: float,
               retention_coef: float = 0.0,
               hidden_bfloat16: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
    """Total PPO loss of one mini-batch and its stats ``_STAT_NAMES`` (float32, detached), with
    ``loss/retention`` appended when ``retention_coef`` > 0.

    ``obs`` is already normalized; ``batch`` is ``_pack_rollout``'s layout. The Gaussian log-prob, entropy
    and KL are written out in one pass with exactly the operations of ``torch.distributions.Normal`` (no
    argument validation, no distribution objects), so the result matches that formulation bit for bit.
    ``retention_coef`` > 0 adds ``retention_loss`` towards the predecessor (the batch then carries its
    columns); at 0 the loss is the plain PPO loss, the same operations as before retention existed.
    """
    size = model.action_size
    actions, old_log_probs = batch[:, :size], batch[:, size]
    old_values, returns, advantages = batch[:, size + 1], batch[:, size + 2], batch[:, size + 3]
    old_means, old_stds = batch[:, size + 4:2 * size + 4], batch[:, 2 * size + 4:3 * size + 4]
    hidden_dtype = torch.bfloat16 if hidden_bfloat16 else None
    mean = mlp_forward(model.actor, obs, hidden_dtype)
    std = model.action_std().expand_as(mean)
    log_probs = gaussian_log_prob(actions, mean, std)
    entropy = (_ENTROPY_CONSTANT + torch.log(std)).sum(dim=-1).mean()
    values = mlp_forward(model.critic, obs, hidden_dtype).squeeze(-1)
    ratio = torch.exp(log_probs - old_log_probs)
    surrogate = _surrogate_from_ratio(ratio, advantages, clip)
    critic_loss = value_loss(values, old_values, returns, value_clip)
    loss = surrogate + value_coef * critic_loss - entropy_coef * entropy
    terms = [surrogate, critic_loss, entropy]
    if retention_coef > 0.0:
        teacher_means, retained = batch[:, 3 * size + 4:4 * size + 4], batch[:, 4 * size + 4]
        retention = retention_loss(mean, std, teacher_means, retained)
        loss = loss + retention_coef * retention
    with torch.no_grad():
        kl = gaussian_kl(old_means, old_stds, mean, std).mean()
        clip_fraction = ((ratio - 1.0).abs() > clip).float().mean()
        terms += [kl, clip_fraction]
        if retention_coef > 0.0:
            terms.append(retention)
        stats = torch.stack(terms)
    return loss, stats


# Compiled shapes of the PPO loss one process may hold before dynamo falls back to eager (CompiledLosses).
RECOMPILE_LIMIT = 64


class CompiledLosses:
    """``ppo_losses`` through ``torch.compile`` (inductor, static shapes), falling back to eager for good,
    with a warning, if compilation fails here (e.g. no C++ compiler). Compiles once per mini-batch shape
    per process; the network parameters are graph inputs, so a new agent of the same shapes reuses it.

    Dynamo keeps the compiled entries on ``ppo_losses``'s code object, and past
    ``torch._dynamo.config.recompile_limit`` (8 in torch 2.13) a new shape silently runs eagerly, with
    other roundings: a worker that had trained many network or batch shapes would then train a seed to
    other weights than a fresh one. The first compile raises the process's limit to
    ``RECOMPILE_LIMIT`` (never lowers it)."""

    def __init__(self) -> None:
        """Wrap ``ppo_losses``; nothing is compiled until the first call."""
        self._compiled: Callable[..., tuple[torch.Tensor, torch.Tensor]] | None = None
        self.failed = False

    def __call__(self, *args: Any, **options: Any) -> tuple[torch.Tensor, torch.Tensor]:
        """``ppo_losses(*args, **options)``, compiled when possible."""
        if not self.failed:
            try:
                if self._compiled is None:
                    dynamo_config = torch._dynamo.config
                    dynamo_config.recompile_limit = max(dynamo_config.recompile_limit, RECOMPILE_LIMIT)
                    self._compiled = torch.compile(ppo_losses, dynamic=False)
                return self._compiled(*args, **options)
            except Exception as error:  # a compiler failure; a real error re-raises from eager below
                warnings.warn(f"torch.compile of the PPO loss failed ({type(error).__name__}: {error}); "
                              "the update runs eagerly", RuntimeWarning, stacklevel=2)
                self.failed = True
        return ppo_losses(*args, **options)


_COMPILED_LOSSES: CompiledLosses | None = None


def compiled_ppo_losses() -> CompiledLosses:
    """The process-wide ``CompiledLosses`` (one compile cache shared by every agent)."""
    global _COMPILED_LOSSES
    if _COMPILED_LOSSES is None:
        _COMPILED_LOSSES = CompiledLosses()
    return _COMPILED_LOSSES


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
                            config.init_std, config.normalize_observations, config.geofence)
        _initialize(model, init_generator)
        self.model = model.to(self.device)
        self.learning_rate = float(config.learning_rate)
        self.fused_optimizer = bool(config.fused_optimizer)
        self.optimizer = self._adam()
        self.compile_update = bool(config.compile_update)
        self._losses = compiled_ppo_losses() if self.compile_update else ppo_losses
        self.hidden_bfloat16 = resolve_update_precision(config.update_precision, self.device) == "bfloat16"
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

    def _adam(self) -> torch.optim.Adam:
        """Adam over the model: the fused kernel, or the multi-tensor one (equal bit for bit to the
        per-parameter loop that ``torch.optim.Adam`` picks by default on CPU, and faster)."""
        implementation = {"fused": True} if self.fused_optimizer else {"foreach": True}
        return torch.optim.Adam(self.model.parameters(), lr=self.learning_rate, **implementation)

    def _set_learning_rate(self, learning_rate: float) -> None:
        """Apply a new learning rate to the optimizer."""
        self.learning_rate = float(learning_rate)
        for group in self.optimizer.param_groups:
            group["lr"] = self.learning_rate

    def update(self, storage: RolloutStorage, retention: RetentionBuffer | None = None) -> dict[str, float]:
        """Run epochs x mini-batches of PPO on a filled storage (returns computed); return mean stats.
        With ``retention`` (the rollout's predecessor actions), the loss carries the retention term."""
        config = self.config
        data = storage.flat()
        retention_coef = 0.0
        names = _STAT_NAMES
        if retention is not None:
            data["teacher_means"] = retention.means.flatten(0, 1)
            data["retained"] = retention.mask.flatten(0, 1)
            retention_coef = retention.retention.coefficient
            names = (*_STAT_NAMES, "loss/retention")
        advantages = data["advantages"]
        if config.normalize_advantages:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        # The normalizer is frozen during an update (the trainer folds the rollout in afterwards), so the
        # observations are normalized once here rather than twice per mini-batch (same values bit for bit).
        with torch.no_grad():
            obs = self.model.normalized(data["obs"])
        if self.hidden_bfloat16:
            data = {**data, **self.rollout_policy_in_update_precision(obs, data["actions"])}
        rollout = _pack_rollout(data, advantages)
        total = advantages.shape[0]
        batch_size = total // config.num_mini_batches
        order = torch.randperm(config.num_mini_batches * batch_size, generator=self.generator,
                               device=self.device)
        sums = torch.zeros(len(names), dtype=torch.float64, device=self.device)
        count = 0
        for _ in range(config.num_epochs):
            for start in range(0, config.num_mini_batches * batch_size, batch_size):
                index = order[start:start + batch_size]
                sums += self._mini_batch_step(obs[index], rollout[index], retention_coef)
                count += 1
        result = dict(zip(names, (sums / count).tolist(), strict=True))
        if retention is not None:
            result["retention/share"] = retention.retained_share()
        result["policy/learning_rate"] = self.learning_rate
        if self.hidden_bfloat16:  # the precision "auto" resolved to, in the run's train_log.csv
            result["update/bfloat16"] = 1.0
        result["policy/mean_std"] = float(self.model.action_std().detach().mean())
        result["value/explained_variance"] = explained_variance(data["values"], data["returns"])
        return result

    @torch.no_grad()
    def rollout_policy_in_update_precision(self, obs: torch.Tensor,
                                           actions: torch.Tensor) -> dict[str, torch.Tensor]:
        """The rollout policy's action means and log-probs of ``actions`` recomputed on normalized ``obs``
        with the update's bfloat16 hidden layers (``update_precision = "bfloat16"``).

        The rollout samples from the float32 actor; the update's loss sees the same parameters through
        bfloat16 rounding, which alone moves a low-noise pursuer's action mean by a KL of about 1e-3 per
        state (8% of ``desired_kl``). Recomputed here, the first mini-batch's ratio is 1 and its KL 0, so the
        clip and the adaptive learning rate see policy change, not rounding. It is the practice of
        mixed-precision RL trainers whose rollouts run at another precision: recompute the old log-probs
        with the trainer's own forward pass (verl recomputes its old log-probs with the actor for this
        reason: https://github.com/verl-project/verl/issues/51)."""
        mean = mlp_forward(self.model.actor, obs, torch.bfloat16)
        std = self.model.action_std().expand_as(mean)
        log_probs = gaussian_log_prob(actions, mean, std)
        return {"action_means": mean, "log_probs": log_probs}

    def _mini_batch_step(self, obs: torch.Tensor, batch: torch.Tensor,
                         retention_coef: float = 0.0) -> torch.Tensor:
        """One gradient step on normalized ``obs`` and a packed batch; the learning rate adapts first on
        this mini-batch's KL (rsl_rl order). Returns the stats as a float64 tensor in ``_STAT_NAMES``
        order (then ``loss/retention`` with a retention term), so no value leaves the device except the
        KL the adaptive rule needs."""
        config = self.config
        arguments = (self.model, obs, batch, config.clip, config.clip if config.clip_value_loss else None,
                     config.value_coef, config.entropy_coef)
        # The plain call without retention or bfloat16, so the compiled loss of a run without them keeps
        # its signature.
        options: dict[str, Any] = {"hidden_bfloat16": True} if self.hidden_bfloat16 else {}
        loss, stats = self._losses(*arguments, retention_coef, **options) if retention_coef > 0.0 else \
            self._losses(*arguments, **options)
        if config.schedule == "adaptive":
            kl = float(stats[_KL])
            self._set_learning_rate(adapt_learning_rate(self.learning_rate, kl, config.desired_kl,
                                                        config.min_learning_rate, config.max_learning_rate))
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(self.model.parameters(), config.max_grad_norm)
        self.optimizer.step()
        return stats.to(torch.float64)

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: networks, normalizer, optimizer, lr, generator state."""
        return {"model": self.model.state_dict(), "optimizer": self.optimizer.state_dict(),
                "learning_rate": self.learning_rate, "generator": self.generator.get_state()}

    def load_state_dict(self, state: dict[str, Any], *, optimizer: bool = True) -> None:
        """Restore from ``state_dict()``; ``optimizer=False`` keeps a fresh optimizer and the config's lr."""
        self.model.load_state_dict(state["model"])
        if optimizer:
            self.optimizer.load_state_dict(state["optimizer"])
            for group in self.optimizer.param_groups:  # a checkpoint carries its writer's Adam kernel
                group["fused"], group["foreach"] = self.fused_optimizer, not self.fused_optimizer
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
