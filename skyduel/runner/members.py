"""Population members: handcrafted policies by name and learned policies stored in the run directory."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from skyduel.io import atomic_write_text
from skyduel.policy import Role

__all__ = ["HANDCRAFTED_GENERATION", "Member", "handcrafted_role", "learned_name", "read_member",
           "write_member_json"]

HANDCRAFTED_GENERATION = -1
"""Generation recorded for handcrafted members: they belong to every population from the start."""


@dataclasses.dataclass(frozen=True)
class Member:
    """One frozen policy of a population: handcrafted (by policy name) or learned (a checkpoint folder)."""

    role: Role
    name: str  # unique across roles: "P-gen03" / "E-gen03" for learned members, the policy name otherwise
    kind: str  # "handcrafted" or "learned"
    generation: int  # HANDCRAFTED_GENERATION for handcrafted members

    @property
    def learned(self) -> bool:
        """True for a trained member."""
        return self.kind == "learned"

    @property
    def label(self) -> str:
        """Short label for figures: ``#k`` for learned, ``Pre`` for generation 0, the name otherwise."""
        if not self.learned:
            return self.name
        return "Pre" if self.generation == 0 else f"#{self.generation}"

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict."""
        return {"role": self.role.value, "name": self.name, "kind": self.kind, "generation": self.generation}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Member:
        """Build a member from ``to_dict`` output."""
        return cls(Role(data["role"]), str(data["name"]), str(data["kind"]), int(data["generation"]))

    @classmethod
    def handcrafted(cls, role: Role, name: str) -> Member:
        """Return a handcrafted member."""
        return cls(Role(role), name, "handcrafted", HANDCRAFTED_GENERATION)


def learned_name(role: Role, generation: int) -> str:
    """Return the member name of ``role`` at ``generation`` (``P-gen00``, ``E-gen03``: unique)."""
    return f"{'P' if Role(role) is Role.PURSUER else 'E'}-gen{generation:02d}"


def write_member_json(folder: Path, member: Member, extra: dict[str, Any] | None = None) -> None:
    """Write ``member.json`` (the completion marker of a member folder) atomically."""
    atomic_write_text(folder / "member.json", json.dumps({**member.to_dict(), **(extra or {})}, indent=2))


def read_member(folder: Path) -> Member | None:
    """Return the member stored in ``folder``, or None when the folder is incomplete."""
    path = folder / "member.json"
    if not path.is_file():
        return None
    return Member.from_dict(json.loads(path.read_text(encoding="utf-8")))


_HANDCRAFTED_PURSUERS = ("frpn", "mpc_pursuer")


def handcrafted_role(name: str) -> Role:
    """Return the role a handcrafted policy plays (FRPN and the MPC pursuer pursue; the rest evade)."""
    from skyduel import oracles

    if name in oracles.policy_names():
        return Role(oracles.policy_entry(name).role)
    return Role.PURSUER if name in _HANDCRAFTED_PURSUERS or name.startswith("mpc_p") else Role.EVADER
