"""``ImitationConfig``: settings of the DAgger warm start (``skyduel.oracles.imitation``).

Torch-free, so that run configs can hold it without importing the learner."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from skyduel.config import Checked, bounded, choice, positive
from skyduel.errors import ConfigError

__all__ = ["ImitationConfig"]


@dataclasses.dataclass(frozen=True)
class ImitationConfig(Checked):
    """Settings of one DAgger warm start (the defaults take about 30 s on one core here)."""

    config_label: ClassVar[str] = "imitation."

    num_envs: int = bounded(512, 1)
    """Games simulated at once while collecting."""
    rounds: int = bounded(6, 1)
    """DAgger rounds (round 0 is plain behaviour cloning: the teacher flies every step)."""
    steps_per_round: int = bounded(250, 1)
    """Policy steps per game and round (250 = 5 s at 50 Hz)."""
    teacher_decay: float = bounded(0.5, 0, 1)
    """beta_k = teacher_decay ** k: probability that the teacher's action is executed in round k."""
    epochs: int = bounded(3, 1)
    """Passes over the aggregated data set after each round."""
    batch_size: int = bounded(4096, 1)
    """Mini-batch of the regression steps."""
    learning_rate: float = positive(1e-3)
    """Adam learning rate of the actor and critic regressions."""
    value_epochs: int = bounded(6, 1)
    """Passes of the critic regression over the last round's returns."""
    value_tail: int = bounded(100, 0)
    """Last steps of the final round whose truncated returns are not used as value targets."""
    init_std: float = positive(0.2)
    """Action standard deviation the cloned actor hands to PPO (its exploration noise)."""
    max_samples: int = bounded(1_000_000, 1)
    """Cap of the aggregated data set (the oldest samples drop out first)."""
    kickstart_steps: int = bounded(0, 0)
    """0: PPO alone after the clone. N > 0: every PPO best response of this role (every generation) ends
    each update with N distillation steps towards the teacher (``skyduel.oracles.ppo.kickstart``)."""
    kickstart_learning_rate: float = positive(3e-4)
    """Adam learning rate of those distillation steps."""
    kickstart_members: str = choice("all", "all", "first")
    """Which members are kickstarted: ``all`` (every generation) or ``first`` (only the clone's PPO
    fine-tuning; later members are plain PPO from their predecessor)."""

    def __post_init__(self) -> None:
        """Check the declared ranges, then that the value tail is shorter than a round."""
        super().__post_init__()
        if self.value_tail >= self.steps_per_round:
            raise ConfigError.at("value_tail", f"must be in [0, steps_per_round), got {self.value_tail}",
                                 self.config_label)
