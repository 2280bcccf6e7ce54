"""The ``Policy`` protocol every learned and handcrafted controller implements, and the two roles.

A policy is batched: ``act`` maps observations ``(N, 24)`` to actions ``(N, 4)`` in ``[-1, 1]``
(normalized body rates and collective thrust, see ``skyduel.dynamics``). Stateful policies (trajectory
followers, MPC warm starts) clear their per-game state in ``reset(mask)``. Given its seed a policy is
deterministic. The module imports neither the game nor any oracle, so both can import it.
"""

from __future__ import annotations

import enum
from typing import Any, Protocol, runtime_checkable

__all__ = ["ROLES", "Policy", "Role", "opposite"]


class Role(str, enum.Enum):
    """The two players of the pursuit-evasion game."""

    PURSUER = "pursuer"
    EVADER = "evader"

    def __str__(self) -> str:
        """Return the plain role name."""
        return self.value


ROLES: tuple[Role, Role] = (Role.PURSUER, Role.EVADER)


def opposite(role: Role | str) -> Role:
    """Return the other role."""
    return Role.EVADER if Role(role) is Role.PURSUER else Role.PURSUER


@runtime_checkable
class Policy(Protocol):
    """A batched controller for one role: observations ``(N, 24)`` -> actions ``(N, 4)`` in [-1, 1]."""

    name: str
    role: Role

    def act(self, obs: Any) -> Any:
        """Return actions ``(N, 4)`` for observations ``(N, 24)`` (numpy or torch, same as ``obs``)."""
        ...

    def reset(self, mask: Any | None = None) -> None:
        """Clear per-game state of the games where ``mask`` (N,) is true (all games when None)."""
        ...
