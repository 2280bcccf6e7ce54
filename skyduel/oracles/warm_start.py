"""What the PPO learners warm-start from, read through small protocols instead of attribute probes.

A population member hands its PPO checkpoint as ``checkpoint`` (``skyduel.oracles.StoredMember``: its
``policy.pt``); a PPO policy in memory carries its full agent as ``agent_state``
(``skyduel.oracles.ppo.NeuralPolicy``). Paths, folders and checkpoint dicts pass as they are.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from skyduel.errors import ConfigError
from skyduel.policy import PolicySource

__all__ = ["AgentPolicy", "CheckpointMember", "ppo_warm_start"]


@runtime_checkable
class CheckpointMember(Protocol):
    """A stored member that may have a PPO checkpoint (``StoredMember.checkpoint``: its ``policy.pt``)."""

    checkpoint: Path | None


@runtime_checkable
class AgentPolicy(Protocol):
    """A PPO policy in memory that carries its full agent (``NeuralPolicy.agent_state``)."""

    agent_state: dict[str, Any] | None


def ppo_warm_start(warm_start: Any | None) -> Any:
    """What ``PPOOracle.train`` warm-starts from: a member's ``policy.pt``, a policy with its agent, or a
    path or checkpoint dict as given; a member that is not a PPO member raises ``ConfigError``."""
    if warm_start is None or isinstance(warm_start, (str, Path, dict)):
        return warm_start
    if isinstance(warm_start, CheckpointMember) and isinstance(warm_start.checkpoint, Path):
        return warm_start.checkpoint
    if isinstance(warm_start, AgentPolicy) and warm_start.agent_state is not None:
        return warm_start
    name = warm_start.name if isinstance(warm_start, PolicySource) else warm_start
    raise ConfigError(f"warm start {name!r} is not a PPO member (no policy.pt); the ppo oracle can only "
                      "continue PPO members")
