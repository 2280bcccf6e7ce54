"""``PPOConfig``: the PPO oracle's hyper-parameters; the paper's preset and one sized for a 2-core CPU."""

from __future__ import annotations

import dataclasses
from typing import Literal

from skyduel.errors import ConfigError, UnknownNameError

__all__ = ["PRESETS", "PPOConfig", "preset"]

WarmStartMode = Literal["full", "policy", "fresh"]


@dataclasses.dataclass(frozen=True)
class PPOConfig:
    """Hyper-parameters of one PPO best-response run (paper "Policy and reward parameters")."""

    actor_hidden: tuple[int, ...] = (512, 256, 256, 128)
    """Hidden layer widths of the actor MLP (ELU activations)."""
    critic_hidden: tuple[int, ...] = (512, 256, 256, 128)
    """Hidden layer widths of the critic MLP (ELU activations)."""
    init_std: float = 1.0
    """Initial standard deviation of the Gaussian actor (state independent, learned as a log-std)."""
    learning_rate: float = 2e-4
    """Initial Adam learning rate; the KL-adaptive schedule moves it per mini-batch."""
    schedule: Literal["adaptive", "fixed"] = "adaptive"
    """"adaptive": rsl_rl's KL rule (lr / 1.5 when KL > 2 x target, x 1.5 when KL < target / 2)."""
    desired_kl: float = 0.016
    """Target KL divergence between the rollout policy and the updated one, per mini-batch."""
    min_learning_rate: float = 1e-5
    """Lower clamp of the adaptive learning rate (rsl_rl)."""
    max_learning_rate: float = 1e-2
    """Upper clamp of the adaptive learning rate (rsl_rl)."""
    num_epochs: int = 5
    """Passes over each rollout."""
    num_mini_batches: int = 8
    """Mini-batches per epoch (one shuffle of the rollout reused across epochs, as rsl_rl)."""
    gamma: float = 0.99
    """Discount per 50 Hz policy step; the paper does not state it, 0.99 is the rsl_rl/Isaac Lab default."""
    lam: float = 0.95
    """GAE lambda."""
    clip: float = 0.2
    """PPO ratio clip, reused for value clipping in return units (rsl_rl)."""
    entropy_coef: float = 0.001
    """Weight of the entropy bonus."""
    value_coef: float = 1.0
    """Weight of the value loss."""
    clip_value_loss: bool = True
    """Clip the value update around the rollout's value estimate."""
    max_grad_norm: float = 1.0
    """Gradient-norm clip (rsl_rl default 1.0)."""
    normalize_advantages: bool = True
    """Normalize advantages over the whole rollout before the update."""
    normalize_observations: bool = True
    """Empirical observation normalization inside the model (so an exported policy carries it)."""
    num_envs: int = 6144
    """Parallel games simulated for the learner."""
    rollout_steps: int = 24
    """Policy steps per environment per rollout; 24 is the Isaac Lab / rsl_rl default (0.48 s at 50 Hz)."""
    frames: int = 50_000_000
    """Learner frames (environment steps summed over games) per best response."""
    warm_start_mode: WarmStartMode = "full"
    """What a warm start loads: "full" agent (paper), "policy" with a reset optimizer, or "fresh"."""
    device: str = "cpu"
    """Torch device of the learner and of the game ("cuda" runs the game on torch tensors)."""
    torch_threads: int = 1
    """Torch CPU threads; one avoids the 4x OpenMP collapse on a shared 2-core machine."""
    fused_optimizer: bool = False
    """Adam as one fused kernel (float rounding differs from the default multi-tensor Adam, which equals
    torch's per-parameter loop bit for bit; about 5% of the update on a CPU)."""
    compile_update: bool = False
    """torch.compile the PPO loss forward and backward (about 20% faster update on a CPU; one compile per
    process and shape, 10 s to 2 min)."""
    selection_points: int = 0
    """0: the best response is the agent after all frames (the paper). N > 0: train in N equal segments,
    score the deterministic actor after each by its win rate against the training mixture and keep the
    best checkpoint (``skyduel.oracles.ppo.selection``)."""
    selection_games: int = 256
    """Games per condition (the same ones for every checkpoint) that score one checkpoint."""
    selection_conditions: tuple[str, ...] = ("training",)
    """Game conditions the checkpoints are scored under (mean win rate): ``training`` (randomized spawn and
    dynamics) and/or ``evaluation`` (the paper's evaluation spawn, nominal dynamics)."""

    def __post_init__(self) -> None:
        """Check ranges; the error names the field."""
        for name in ("actor_hidden", "critic_hidden"):
            widths = getattr(self, name)
            if not widths or any(int(width) < 1 for width in widths):
                raise ConfigError(f"{name}: need at least one layer, each width >= 1, got {widths!r}")
        positive = ("init_std", "learning_rate", "desired_kl", "min_learning_rate", "max_learning_rate",
                    "clip", "max_grad_norm")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name}: must be > 0, got {getattr(self, name)!r}")
        if self.min_learning_rate > self.max_learning_rate:
            raise ConfigError("min_learning_rate: must not exceed max_learning_rate "
                              f"({self.min_learning_rate} > {self.max_learning_rate})")
        for name in ("gamma", "lam"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"{name}: must be in [0, 1], got {getattr(self, name)!r}")
        for name in ("entropy_coef", "value_coef"):
            if getattr(self, name) < 0:
                raise ConfigError(f"{name}: must be >= 0, got {getattr(self, name)!r}")
        unknown = [name for name in self.selection_conditions if name not in ("training", "evaluation")]
        if unknown or not self.selection_conditions:
            raise ConfigError(f"selection_conditions: {list(self.selection_conditions)!r} must be a "
                              "non-empty list of 'training', 'evaluation'")
        if self.selection_points < 0:
            raise ConfigError(f"selection_points: must be >= 0, got {self.selection_points!r}")
        for name in ("num_epochs", "num_mini_batches", "num_envs", "rollout_steps", "torch_threads",
                     "selection_games"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name}: must be >= 1, got {getattr(self, name)!r}")
        if self.frames < 0:
            raise ConfigError(f"frames: must be >= 0, got {self.frames!r}")
        if self.num_envs * self.rollout_steps < self.num_mini_batches:
            raise ConfigError(f"num_mini_batches: {self.num_mini_batches} exceeds the rollout size "
                              f"{self.num_envs * self.rollout_steps}")
        if self.schedule not in ("adaptive", "fixed"):
            raise ConfigError(f"schedule: {self.schedule!r} is not one of 'adaptive', 'fixed'")
        if self.warm_start_mode not in ("full", "policy", "fresh"):
            raise ConfigError(f"warm_start_mode: {self.warm_start_mode!r} is not one of 'full', 'policy', "
                              "'fresh'")

    @property
    def frames_per_rollout(self) -> int:
        """Learner frames collected per rollout (``num_envs * rollout_steps``)."""
        return self.num_envs * self.rollout_steps

    @classmethod
    def paper(cls) -> PPOConfig:
        """The paper's settings: [512,256,256,128] ELU, lr 2e-4, KL 0.016, 6144 envs, 50M frames."""
        return cls()

    @classmethod
    def cpu(cls) -> PPOConfig:
        """Settings sized for a shared 2-core CPU with one torch thread.

        What changes and why: the update of a [512,256,256,128] actor-critic costs ~225 us per frame on one
        core against ~30 us for [128,128] (measured), so the networks shrink to [128,128] and a generation
        of a few million frames fits in minutes rather than hours. 6144 games would make each rollout
        147k frames, and updates would be too rare for a short run; 1024 games x 24 steps (24.6k frames,
        8 mini-batches of ~3k) keep the numpy game's vectorization efficient (chunks of ~1-4k drones) while
        updating about every second. The learning rate starts higher (1e-3) because the KL rule then finds
        its level within a few mini-batches instead of spending the short run climbing from 2e-4; every
        other PPO setting (KL target, epochs, clip, GAE, entropy, value scale) is the paper's.
        """
        return cls(actor_hidden=(128, 128), critic_hidden=(128, 128), learning_rate=1e-3,
                   num_envs=1024, rollout_steps=24, frames=10_000_000)


PRESETS = {"paper": PPOConfig.paper, "cpu": PPOConfig.cpu}


def preset(name: str) -> PPOConfig:
    """Return the preset config called ``name`` ("paper" or "cpu")."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise UnknownNameError(f"unknown PPO preset {name!r}; known presets: {', '.join(PRESETS)}") from None
