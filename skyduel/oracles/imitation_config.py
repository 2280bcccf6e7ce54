"""``ImitationConfig``: settings of the DAgger warm start (``skyduel.oracles.imitation``).

Torch-free, so that run configs can hold it without importing the learner."""

from __future__ import annotations

import dataclasses

from skyduel.errors import ConfigError

__all__ = ["ImitationConfig"]


@dataclasses.dataclass(frozen=True)
class ImitationConfig:
    """Settings of one DAgger warm start (the defaults take about 30 s on one core here)."""

    num_envs: int = 512
    """Games simulated at once while collecting."""
    rounds: int = 6
    """DAgger rounds (round 0 is plain behaviour cloning: the teacher flies every step)."""
    steps_per_round: int = 250
    """Policy steps per game and round (250 = 5 s at 50 Hz)."""
    teacher_decay: float = 0.5
    """beta_k = teacher_decay ** k: probability that the teacher's action is executed in round k."""
    epochs: int = 3
    """Passes over the aggregated data set after each round."""
    batch_size: int = 4096
    """Mini-batch of the regression steps."""
    learning_rate: float = 1e-3
    """Adam learning rate of the actor and critic regressions."""
    value_epochs: int = 6
    """Passes of the critic regression over the last round's returns."""
    value_tail: int = 100
    """Last steps of the final round whose truncated returns are not used as value targets."""
    init_std: float = 0.2
    """Action standard deviation the cloned actor hands to PPO (its exploration noise)."""
    max_samples: int = 1_000_000
    """Cap of the aggregated data set (the oldest samples drop out first)."""
    kickstart_steps: int = 0
    """0: PPO alone after the clone. N > 0: every PPO best response of this role (every generation) ends
    each update with N distillation steps towards the teacher (``skyduel.oracles.ppo.kickstart``)."""
    kickstart_learning_rate: float = 3e-4
    """Adam learning rate of those distillation steps."""

    def __post_init__(self) -> None:
        """Check ranges; the error names the field."""
        for name in ("num_envs", "rounds", "steps_per_round", "epochs", "batch_size", "value_epochs",
                     "max_samples"):
            if getattr(self, name) < 1:
                raise ConfigError(f"imitation.{name}: must be >= 1, got {getattr(self, name)!r}")
        if not 0.0 <= self.teacher_decay <= 1.0:
            raise ConfigError(f"imitation.teacher_decay: must be in [0, 1], got {self.teacher_decay!r}")
        if self.kickstart_steps < 0:
            raise ConfigError(f"imitation.kickstart_steps: must be >= 0, got {self.kickstart_steps!r}")
        for name in ("learning_rate", "init_std", "kickstart_learning_rate"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"imitation.{name}: must be > 0, got {getattr(self, name)!r}")
        if not 0 <= self.value_tail < self.steps_per_round:
            raise ConfigError(f"imitation.value_tail: must be in [0, steps_per_round), got {self.value_tail}")
