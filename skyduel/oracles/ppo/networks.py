"""Actor-critic networks: ELU MLPs, a Gaussian actor with state-independent log-std, and the in-model
empirical observation normalizer (so an exported actor carries its normalization), with the optional
geofence filter on the action (``skyduel.oracles.ppo.geofence``)."""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional

from skyduel.oracles.geofence_config import GeofenceConfig

__all__ = ["ActorCritic", "DeterministicActor", "EmpiricalNormalizer", "mlp", "mlp_forward"]


class EmpiricalNormalizer(nn.Module):
    """Running mean/variance of observations (Chan et al. parallel update); ``(x - mean) / (std + eps)``.

    Statistics are float64 buffers (saved in the state dict); ``update`` is called explicitly by the learner,
    so inference and export never change them.
    """

    def __init__(self, size: int, eps: float = 1e-2) -> None:
        """Create an identity normalizer for vectors of ``size`` features; ``eps`` as in rsl_rl (1e-2)."""
        super().__init__()
        self.eps = float(eps)
        self.register_buffer("mean", torch.zeros(size, dtype=torch.float64))
        self.register_buffer("var", torch.ones(size, dtype=torch.float64))
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))

    @torch.no_grad()
    def update(self, batch: torch.Tensor) -> None:
        """Fold the rows of ``batch`` (M, size) into the running statistics."""
        batch = batch.reshape(-1, self.mean.shape[0]).to(torch.float64)
        batch_count = batch.shape[0]
        if batch_count == 0:
            return
        batch_mean = batch.mean(dim=0)
        batch_var = batch.var(dim=0, unbiased=False)
        total = self.count + batch_count
        delta = batch_mean - self.mean
        new_mean = self.mean + delta * (batch_count / total)
        m2 = (self.var * self.count + batch_var * batch_count
              + delta.square() * self.count * batch_count / total)
        self.mean.copy_(new_mean)
        self.var.copy_(m2 / total)
        self.count.copy_(total)

    @property
    def std(self) -> torch.Tensor:
        """Running standard deviation (population)."""
        return self.var.sqrt()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Normalize ``x`` (..., size) with the current statistics, in ``x``'s dtype."""
        mean = self.mean.to(x.dtype)
        scale = self.var.sqrt().to(x.dtype) + self.eps
        return (x - mean) / scale


def mlp(input_size: int, hidden: tuple[int, ...], output_size: int) -> nn.Sequential:
    """Return an MLP ``input -> hidden... -> output`` with ELU between layers and a linear output."""
    layers: list[nn.Module] = []
    width = input_size
    for size in hidden:
        layers += [nn.Linear(width, int(size)), nn.ELU()]
        width = int(size)
    layers.append(nn.Linear(width, output_size))
    return nn.Sequential(*layers)


def mlp_forward(network: nn.Sequential, x: torch.Tensor,
                hidden_dtype: torch.dtype | None = None) -> torch.Tensor:
    """``network(x)``, or with ``hidden_dtype`` its hidden layers in that dtype: the input, weights, biases
    and activations of every layer but the last are cast to it (the matmuls accumulate in float32 on
    oneDNN's bfloat16 kernels), and the output layer runs in ``x``'s dtype on the cast-back activations, so
    the outputs (action mean, value) keep float32 rounding. Gradients reach the float32 parameters
    through the casts (mixed precision with float32 master weights)."""
    if hidden_dtype is None:
        return network(x)
    layers = list(network)
    hidden = x.to(hidden_dtype)
    for layer in layers[:-1]:
        if isinstance(layer, nn.Linear):
            hidden = functional.linear(hidden, layer.weight.to(hidden_dtype), layer.bias.to(hidden_dtype))
        else:
            hidden = layer(hidden)
    return layers[-1](hidden.to(x.dtype))


class ActorCritic(nn.Module):
    """Separate actor and critic MLPs on the same (normalized) observation; Gaussian actor, scalar critic."""

    def __init__(self, obs_size: int, action_size: int, actor_hidden: tuple[int, ...],
                 critic_hidden: tuple[int, ...], init_std: float = 1.0, normalize: bool = True,
                 geofence: GeofenceConfig | None = None) -> None:
        """Build the networks; ``normalize=False`` keeps the normalizer at identity; ``geofence`` filters
        the actions the env gets and the deployed actor's (it has no parameters)."""
        super().__init__()
        from skyduel.oracles.ppo.geofence import Geofence

        self.geofence = Geofence(geofence) if geofence is not None else None
        self.obs_size = int(obs_size)
        self.action_size = int(action_size)
        self.normalize = bool(normalize)
        self.normalizer = EmpiricalNormalizer(obs_size)
        self.actor = mlp(obs_size, actor_hidden, action_size)
        self.critic = mlp(obs_size, critic_hidden, 1)
        self.log_std = nn.Parameter(torch.full((action_size,), float(torch.tensor(init_std).log())))

    def normalized(self, obs: torch.Tensor) -> torch.Tensor:
        """Return the normalized observation (identity if normalization is off)."""
        return self.normalizer(obs) if self.normalize else obs

    def update_normalizer(self, obs: torch.Tensor) -> None:
        """Fold observations into the normalizer statistics (no-op if normalization is off)."""
        if self.normalize:
            self.normalizer.update(obs)

    def action_mean(self, obs: torch.Tensor) -> torch.Tensor:
        """Mean of the Gaussian actor (unclipped)."""
        return self.actor(self.normalized(obs))

    def action_std(self) -> torch.Tensor:
        """State-independent standard deviation (action_size,)."""
        return self.log_std.exp()

    def distribution(self, obs: torch.Tensor) -> torch.distributions.Normal:
        """Diagonal Gaussian over actions for ``obs`` (M, obs_size)."""
        mean = self.action_mean(obs)
        return torch.distributions.Normal(mean, self.action_std().expand_as(mean))

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """Critic estimate V(obs), shape (M,)."""
        return self.critic(self.normalized(obs)).squeeze(-1)


class DeterministicActor(nn.Module):
    """The exportable deployment actor: normalizer + actor MLP, mean action clamped to [-1, 1]."""

    def __init__(self, model: ActorCritic) -> None:
        """Copy the actor part of ``model`` (normalizer statistics and actor weights)."""
        super().__init__()
        self.normalize = model.normalize
        self.normalizer = EmpiricalNormalizer(model.obs_size, model.normalizer.eps)
        self.normalizer.load_state_dict(model.normalizer.state_dict())
        self.actor = mlp(model.obs_size, tuple(layer.out_features for layer in model.actor
                                               if isinstance(layer, nn.Linear))[:-1], model.action_size)
        self.actor.load_state_dict(model.actor.state_dict())
        self.obs_size = model.obs_size
        self.action_size = model.action_size
        self.geofence = model.geofence

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Deterministic action in [-1, 1] for ``obs`` (M, obs_size), through the geofence if it has one."""
        features = self.normalizer(obs) if self.normalize else obs
        actions = self.actor(features).clamp(-1.0, 1.0)
        return actions if self.geofence is None else self.geofence(obs, actions)
