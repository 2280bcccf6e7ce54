"""Retention: a warm-started best response keeps its predecessor's actions against the opponents it met.

A PSRO best response that warm-starts from the previous member of its role is trained against the whole
current mixture, and PPO is free to trade what the predecessor had against the older opponents for gains
against the newest one. On the quick default this is how evaders forget FRPN (``papers/amspbh/README.md``,
"The quick default on a second machine": one of them escaped FRPN in 0.87 of its checkpoint's games and in
0.27 one checkpoint later, 250k frames on).

The remedy here is Learning without Forgetting (Li & Hoiem 2016, arXiv:1606.09282) applied to a policy:
on the states of games against the opponents the predecessor already faced (``opponents``, indices into
the training mixture), the PPO loss adds ``coefficient`` times the mean over the mini-batch of

    sum_i (mu_i(s) - mu_pred_i(s))^2 / (2 sigma_i^2),

the Kullback-Leibler divergence from the predecessor's Gaussian to the learner's at the learner's own
(detached) action noise sigma, zero on the states of games against the other opponents. The predecessor is
the warm start as it was when training began, frozen (its own observation normalizer included); its mean
action is computed once per rollout step. The term is a per-state trust region towards the predecessor
where the predecessor's competence lies, in the spirit of the "distillation toward the predecessor on old
opponents' states" the unexploitable-agents work asked to measure. With ``PPOConfig.retention_coef`` = 0
(the default, the paper) nothing here runs and the update is unchanged bit for bit.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence

import numpy as np
import torch

from skyduel.errors import ConfigError
from skyduel.oracles.ppo.networks import ActorCritic

__all__ = ["Retention", "RetentionBuffer", "retention_loss"]


@dataclasses.dataclass
class Retention:
    """The frozen predecessor and the training opponents on whose games it is kept."""

    teacher: ActorCritic
    opponents: tuple[int, ...]
    """Indices of the training mixture's opponents whose games' states carry the retention term."""
    coefficient: float

    @classmethod
    def of(cls, model: ActorCritic, opponents: Sequence[int], coefficient: float,
           num_opponents: int) -> Retention:
        """A frozen copy of ``model`` (the warm-started learner before its first update) as the teacher."""
        chosen = tuple(sorted({int(index) for index in opponents}))
        if not chosen:
            raise ConfigError("retention: no opponent to retain (pass at least one opponent index)")
        if chosen[0] < 0 or chosen[-1] >= num_opponents:
            raise ConfigError(f"retention: opponent indices {list(chosen)} outside the training mixture's "
                              f"{num_opponents} opponents")
        if coefficient <= 0.0:
            raise ConfigError(f"retention: coefficient must be > 0, got {coefficient}")
        teacher = copy.deepcopy(model).eval()
        teacher.requires_grad_(False)
        return cls(teacher, chosen, float(coefficient))


class RetentionBuffer:
    """The predecessor's mean actions and the retained-game mask of one rollout, (T, N, A) and (T, N)."""

    def __init__(self, retention: Retention, rollout_steps: int, num_envs: int,
                 device: torch.device) -> None:
        """Allocate the buffers on the learner's device."""
        self.retention = retention
        size = retention.teacher.action_size
        self.means = torch.zeros(rollout_steps, num_envs, size, device=device)
        self.mask = torch.zeros(rollout_steps, num_envs, device=device)
        self._opponents = np.asarray(retention.opponents, dtype=np.int64)

    @torch.no_grad()
    def record(self, step: int, obs: torch.Tensor, assignment: np.ndarray) -> None:
        """Store the predecessor's mean action on ``obs`` and which games play a retained opponent."""
        self.means[step] = self.retention.teacher.action_mean(obs)
        retained = np.isin(np.asarray(assignment).reshape(-1), self._opponents)
        self.mask[step] = torch.from_numpy(retained.astype(np.float32)).to(self.mask.device)

    def retained_share(self) -> float:
        """Share of the rollout's frames that carry the retention term."""
        return float(self.mask.mean())


def retention_loss(mean: torch.Tensor, std: torch.Tensor, teacher_mean: torch.Tensor,
                   mask: torch.Tensor) -> torch.Tensor:
    """Mean over rows of ``mask`` x sum_i (mean - teacher_mean)^2 / (2 std^2), ``std`` detached."""
    divergence = ((mean - teacher_mean).square() / (2.0 * std.detach().square())).sum(dim=-1)
    return (mask * divergence).mean()
