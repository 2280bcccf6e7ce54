"""A mixture of policies as one ``Policy``: each engagement is played by one member, drawn at its start.

This is how a PSRO meta-strategy is deployed (``skyduel.egta.deployable``): the member of a game slot is
drawn from the mixture whenever that slot starts an episode (``reset``) and plays the whole engagement,
so the mixture's win rate is the probability-weighted win rate of its members. Draws come from the
policy's own generator (its seed), never from the ``rng`` the engine hands to ``reset``: that generator
also draws the opponents' per-episode randomness, which must stay the same for every row of a scorecard.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from skyduel.errors import ConfigError
from skyduel.policy import Policy, Role

__all__ = ["AGENT_FILE", "MixturePolicy", "is_agent_folder", "load_agent_policy"]


class MixturePolicy:
    """Members played with fixed probabilities, one member per engagement and game slot."""

    def __init__(self, policies: Sequence[Policy], probabilities: Sequence[float], name: str,
                 seed: int | None = 0) -> None:
        """Mix ``policies`` (one role, each sized for the same game slots) with ``probabilities``."""
        if not policies:
            raise ConfigError(f"{name}: a mixture needs at least one policy")
        roles = {Role(policy.role) for policy in policies}
        if len(roles) != 1:
            played = sorted(role.value for role in roles)
            raise ConfigError(f"{name}: every member must play one role, got {played}")
        weights = np.asarray(probabilities, dtype=np.float64)
        if weights.shape != (len(policies),) or np.any(weights < 0) or abs(weights.sum() - 1.0) > 1e-6:
            raise ConfigError(f"{name}: probabilities must be {len(policies)} non-negative numbers adding up "
                              f"to 1, got {list(probabilities)}")
        self.policies = list(policies)
        self.probabilities = weights / weights.sum()
        self.name = name
        self.role = roles.pop()
        self._rng = np.random.default_rng(seed)
        self.assignment: np.ndarray | None = None  # (N,) member index of each game slot

    def _draw(self, count: int) -> np.ndarray:
        """Member indices of ``count`` new engagements (from the policy's own generator)."""
        return self._rng.choice(len(self.policies), size=count, p=self.probabilities)

    def reset(self, mask: Any | None = None, rng: Any | None = None) -> None:
        """Draw a member for every slot of ``mask`` (None: every slot, sized at the next ``act``); ``rng``
        goes to the members (a stateful handcrafted member draws its episode from it)."""
        if mask is None:
            self.assignment = None
        else:
            flags = np.asarray(mask, dtype=bool).reshape(-1)
            if self.assignment is None or self.assignment.shape[0] != flags.shape[0]:
                self.assignment = self._draw(flags.shape[0])
            else:
                self.assignment[flags] = self._draw(int(flags.sum()))
        for policy in self.policies:
            policy.reset(mask, rng)

    def act(self, obs: Any, index: Any | None = None) -> Any:
        """Each row's action from the member its slot drew."""
        rows = np.arange(obs.shape[0]) if index is None else _as_numpy(index).astype(np.int64)
        needed = int(rows.max()) + 1 if rows.size else 0
        if self.assignment is None or self.assignment.shape[0] < needed:
            self.assignment = self._draw(max(needed, obs.shape[0]))
        chosen = self.assignment[rows]
        actions = None
        for member, policy in enumerate(self.policies):
            selected = np.flatnonzero(chosen == member)
            if selected.size == 0:
                continue
            part = policy.act(obs[_like(selected, obs)], _like(rows[selected], obs))
            if actions is None:
                actions = part.new_zeros((obs.shape[0], part.shape[1])) if hasattr(part, "new_zeros") else \
                    np.zeros((obs.shape[0], part.shape[1]), dtype=part.dtype)
            actions[_like(selected, obs)] = part
        return actions


def _as_numpy(values: Any) -> np.ndarray:
    """A numpy copy of an index array (numpy or torch)."""
    return values.detach().cpu().numpy() if hasattr(values, "detach") else np.asarray(values)


def _like(indices: np.ndarray, reference: Any) -> Any:
    """``indices`` as an index of ``reference`` (a torch tensor on its device, or numpy)."""
    if hasattr(reference, "detach"):
        import torch

        return torch.as_tensor(indices, device=reference.device)
    return indices


AGENT_FILE = "agent.json"
"""The record of a deployable agent in its folder (``RUN/agents/<role>/agent.json``)."""


def is_agent_folder(path: Any) -> bool:
    """True when ``path`` is a folder holding a deployable agent record."""
    from pathlib import Path

    return Path(path).is_dir() and (Path(path) / AGENT_FILE).is_file()


def load_agent_policy(folder: Any, num_envs: int | None, game: Any | None = None, seed: int | None = 0,
                      rule: str = "nash", device: str = "cpu") -> Policy:
    """The deployable agent in ``folder`` as a policy: its Nash mixture (``rule="nash"``, one member drawn
    per engagement) or its best worst-case member (``rule="best_member"``)."""
    import json
    from pathlib import Path

    from skyduel.oracles.stored import StoredMember

    path = Path(folder)
    record = json.loads((path / AGENT_FILE).read_text(encoding="utf-8"))
    role = Role(record["role"])
    folders = record.get("member_folders", {})

    def member(name: str) -> Policy:
        relative = folders.get(name)
        stored = StoredMember(name, role, "learned" if relative else "handcrafted",
                              (path / relative).resolve() if relative else None, game, device)
        return stored.policy(num_envs, seed)

    if rule == "best_member":
        return member(record["best_member"])
    if rule != "nash":
        raise ConfigError(f"unknown agent rule {rule!r}; known: nash, best_member")
    support = [(name, p) for name, p in zip(record["members"], record["probabilities"], strict=True) if p > 0]
    weights = np.array([p for _, p in support])
    return MixturePolicy([member(name) for name, _ in support], weights / weights.sum(),
                         f"{record.get('label', 'agent')}", seed)
