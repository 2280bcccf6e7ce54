"""The ``Policy`` protocol every learned and handcrafted controller implements, and the two roles.

A policy is batched: ``act`` maps observations ``(N, 24)`` to actions ``(N, 4)`` in ``[-1, 1]``
(normalized body rates and collective thrust, see ``skyduel.dynamics``). Stateful policies (trajectory
followers, MPC warm starts) keep state per game slot, address it with ``act(obs, index)`` and clear it in
``reset(mask, rng)`` (``skyduel.slots.SlotState`` holds those rules for all of them). Given its seed (or
the ``rng`` passed to ``reset``) a policy is deterministic. The module imports neither the game nor any
oracle, so both can import it.
"""

from __future__ import annotations

import enum
from typing import Any, Protocol, runtime_checkable

__all__ = ["ROLES", "Policy", "PolicySource", "Role", "as_policy", "opposite"]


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

    def act(self, obs: Any, index: Any | None = None) -> Any:
        """Return actions ``(M, 4)`` for observations ``(M, 24)`` (numpy or torch, same as ``obs``).

        ``index`` (M,) int says which of the policy's N game slots the rows are (None: all N slots in
        order). Stateless policies ignore it; stateful ones keep per-slot state and read ``state[index]``.
        """
        ...

    def reset(self, mask: Any | None = None, rng: Any | None = None) -> None:
        """Start new episodes in the game slots where ``mask`` (N,) is true.

        ``mask=None`` resets every slot (a stateful policy then sizes its state from the next ``act``).
        ``rng`` (a ``np.random.Generator``) supplies per-episode randomness, such as a trajectory
        evader's sampled path, so that callers can make results independent of batch layout.
        """
        ...


@runtime_checkable
class PolicySource(Protocol):
    """A population member that builds fresh policy instances (``skyduel.oracles.StoredMember``)."""

    name: str

    def policy(self, num_envs: int | None, seed: int | None) -> Any:
        """A fresh instance of the member's policy for ``num_envs`` game slots."""
        ...


def as_policy(member: Any, num_envs: int | None, seed: int | None) -> Policy:
    """A fresh policy of a population member for ``num_envs`` game slots: ``member.policy(num_envs, seed)``
    for a ``PolicySource`` (``skyduel.oracles.StoredMember``); a plain ``Policy`` as is."""
    return member.policy(num_envs, seed) if isinstance(member, PolicySource) else member
