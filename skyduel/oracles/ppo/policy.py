"""``NeuralPolicy``: a trained actor frozen as a deterministic, batched ``Policy`` (numpy or torch in/out)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from skyduel.oracles.ppo.networks import DeterministicActor
from skyduel.policy import Role

__all__ = ["NeuralPolicy"]


class NeuralPolicy:
    """The actor's mean action (normalizer inside, clamped to [-1, 1]) as a stateless ``Policy``.

    ``act`` takes numpy (returns numpy) or torch (returns torch on the input's device). ``agent_state``
    optionally carries the full training agent (``PPO.state_dict()`` plus its config) for warm starts.
    """

    def __init__(self, actor: DeterministicActor, role: Role | str, name: str = "ppo",
                 device: torch.device | str = "cpu", agent_state: dict[str, Any] | None = None) -> None:
        """Freeze ``actor`` on ``device`` for ``role``."""
        self.role = Role(role)
        self.name = name
        self.device = torch.device(device)
        self.actor = actor.to(self.device).eval()
        for parameter in self.actor.parameters():
            parameter.requires_grad_(False)
        self.agent_state = agent_state

    @property
    def obs_size(self) -> int:
        """Observation width the actor expects."""
        return int(self.actor.obs_size)

    def act(self, obs: Any, index: Any | None = None) -> Any:
        """Return actions (M, 4) in [-1, 1] for observations (M, obs_size); ``index`` is ignored."""
        if isinstance(obs, torch.Tensor):
            if obs.ndim != 2 or obs.shape[1] != self.obs_size:
                raise ValueError(f"{self.name}: expected observations (M, {self.obs_size}), "
                                 f"got {tuple(obs.shape)}")
            with torch.inference_mode():
                actions = self.actor(obs.to(device=self.device, dtype=torch.float32))
            return actions.to(obs.device)
        array = np.asarray(obs, dtype=np.float32)
        if array.ndim != 2 or array.shape[1] != self.obs_size:
            raise ValueError(f"{self.name}: expected observations (M, {self.obs_size}), got {array.shape}")
        with torch.inference_mode():
            actions = self.actor(torch.from_numpy(array).to(self.device))
        return actions.cpu().numpy()

    def reset(self, mask: Any | None = None, rng: Any | None = None) -> None:
        """Nothing to reset: the policy keeps no per-game state."""

    def to(self, device: torch.device | str) -> NeuralPolicy:
        """Return this policy on ``device`` (the same object if it already is there)."""
        if torch.device(device) == self.device:
            return self
        return NeuralPolicy(self.actor, self.role, self.name, device, self.agent_state)

    def __repr__(self) -> str:
        """Name, role and device."""
        return f"NeuralPolicy(name={self.name!r}, role={self.role.value!r}, device={str(self.device)!r})"
