"""Members on disk: what an oracle leaves in a member folder, and the opponents an oracle is handed.

A best response written into a folder is one of
- ``policy.pt``: a PPO checkpoint (full agent; loaded as its deterministic actor),
- ``handcrafted.json``: ``{"policy": "<registered name>"}`` (a frozen handcrafted member),
- ``policy.pkl``: any other ``Policy`` object, pickled (a user's own oracle; its class must be importable).
  It is loaded as it was saved, whatever ``num_envs``: a stateful policy must size its per-game state by
  use (``skyduel.slots.SlotState`` does) rather than by the slot count it was trained with.

Oracles receive their opponents (and warm start) as ``StoredMember`` objects: the member's name, role and
``policy(num_envs, seed)``, which builds a fresh instance for that many game slots (stateful policies keep
per-slot state, so training and scoring games each get their own). Plain ``Policy`` objects are accepted
wherever a ``StoredMember`` is (``as_policy``).
"""

from __future__ import annotations

import dataclasses
import json
import pickle
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from skyduel.errors import ConfigError
from skyduel.io import atomic_write_text, atomic_write_with
from skyduel.policy import Policy, Role, as_policy

__all__ = ["POLICY_FILES", "StoredMember", "as_policy", "load_member_policy", "retained_opponents",
           "save_member_policy"]

POLICY_FILES = ("policy.pt", "handcrafted.json", "policy.pkl")
"""The files that make a member folder loadable, in the order they are looked for."""


def save_member_policy(folder: Path, policy: Any) -> None:
    """Write ``policy`` into ``folder`` unless the oracle already left a loadable file there."""
    folder = Path(folder)
    if any((folder / name).is_file() for name in POLICY_FILES):
        return
    folder.mkdir(parents=True, exist_ok=True)
    try:
        data = pickle.dumps(policy)
    except Exception as error:  # pickle raises several types for objects it cannot store
        raise ConfigError(f"the oracle returned a {type(policy).__name__} that cannot be pickled ({error}); "
                          f"write {' or '.join(POLICY_FILES[:2])} into the folder instead") from error
    atomic_write_with(folder / "policy.pkl", lambda path: path.write_bytes(data))


def write_handcrafted(folder: Path, policy_name: str) -> None:
    """Mark ``folder`` as the frozen handcrafted policy ``policy_name``."""
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / "handcrafted.json", json.dumps({"policy": policy_name}))


def load_member_policy(folder: Path, role: Role | str, num_envs: int | None, seed: int | None,
                       game: Any | None = None, device: str = "cpu", name: str | None = None) -> Policy:
    """Build the policy stored in ``folder`` for ``num_envs`` game slots."""
    folder = Path(folder)
    name = name or folder.name
    if (folder / "policy.pt").is_file():
        from skyduel.oracles.ppo import load_policy

        return load_policy(folder, role, device=device, name=name)
    if (folder / "handcrafted.json").is_file():
        from skyduel.oracles.registry import make_policy

        policy_name = json.loads((folder / "handcrafted.json").read_text(encoding="utf-8"))["policy"]
        return make_policy(policy_name, num_envs, game, seed)
    if (folder / "policy.pkl").is_file():
        with open(folder / "policy.pkl", "rb") as handle:
            return pickle.load(handle)
    raise ConfigError(f"{folder}: no member policy ({', '.join(POLICY_FILES)}) in it")


@dataclasses.dataclass(frozen=True)
class StoredMember:
    """A population member an oracle can instantiate: handcrafted by policy name, or a member folder."""

    name: str
    role: Role
    kind: str  # "handcrafted" or "learned"
    folder: Path | None = None  # the member folder of a learned member
    game: Any | None = None  # the GameConfig handcrafted policies are built for
    device: str = "cpu"

    def policy(self, num_envs: int | None, seed: int | None) -> Policy:
        """A fresh instance of the member's policy for ``num_envs`` game slots."""
        if self.folder is None:
            from skyduel.oracles.registry import make_policy

            return make_policy(self.name, num_envs, self.game, seed)
        return load_member_policy(self.folder, self.role, num_envs, seed, self.game, self.device, self.name)

    @property
    def checkpoint(self) -> Path | None:
        """The member's ``policy.pt`` (None when it is not a PPO member)."""
        if self.folder is None or not (self.folder / "policy.pt").is_file():
            return None
        return self.folder / "policy.pt"

    def trained_against(self) -> tuple[str, ...] | None:
        """Names of the opponents this member trained against (its ``member.json``: those of its mixture
        with a positive probability, every listed one when no probabilities are recorded), None if
        unrecorded."""
        record = self.folder / "member.json" if self.folder is not None else None
        if record is None or not record.is_file():
            return None
        fields = json.loads(record.read_text(encoding="utf-8"))
        opponents, probabilities = fields.get("opponents"), fields.get("probabilities")
        if not isinstance(opponents, list):
            return None
        if isinstance(probabilities, list) and len(probabilities) == len(opponents):
            return tuple(str(name) for name, p in zip(opponents, probabilities, strict=True) if float(p) > 0)
        return tuple(str(name) for name in opponents)


def retained_opponents(warm_start: Any | None, opponents: Sequence[Any]) -> tuple[int, ...] | None:
    """Indices of ``opponents`` the warm-start member trained against (``PPOConfig.retention_coef``):
    from its record when it is a stored member, None (every opponent) when nothing records it."""
    record = getattr(warm_start, "trained_against", None)
    names = record() if callable(record) else None
    if names is None:
        return None
    return tuple(index for index, opponent in enumerate(opponents)
                 if getattr(opponent, "name", None) in names)
