"""Registry of handcrafted policies by name: ``make_policy(name, num_envs, config, seed)``.

New policies register with ``@register_policy("name", role)`` on a class or factory taking
``(num_envs, config, seed, **kwargs)``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from skyduel.errors import UnknownNameError
from skyduel.policy import Policy, Role

__all__ = ["PolicyEntry", "make_policy", "policy_entry", "policy_names", "register_policy"]

PolicyFactory = Callable[..., Policy]


@dataclasses.dataclass(frozen=True)
class PolicyEntry:
    """A registered policy: its name, the role it plays and the factory that builds it."""

    name: str
    role: Role
    factory: PolicyFactory
    description: str = ""


_REGISTRY: dict[str, PolicyEntry] = {}


def register_policy(name: str, role: Role | str,
                    description: str = "") -> Callable[[PolicyFactory], PolicyFactory]:
    """Decorator that registers a policy class or factory ``(num_envs, config, seed, **kwargs) -> Policy``."""
    role = Role(role)

    def decorator(factory: PolicyFactory) -> PolicyFactory:
        if name in _REGISTRY and _REGISTRY[name].factory is not factory:
            raise ValueError(f"a policy named {name!r} is already registered")
        lines = (factory.__doc__ or "").strip().splitlines()
        doc = description or (lines[0] if lines else "")
        _REGISTRY[name] = PolicyEntry(name, role, factory, doc)
        return factory

    return decorator


def policy_names() -> list[str]:
    """Sorted names of every registered policy."""
    return sorted(_REGISTRY)


def policy_entry(name: str) -> PolicyEntry:
    """Return the entry of ``name``; unknown names raise ``UnknownNameError`` listing the known ones."""
    try:
        return _REGISTRY[name]
    except KeyError:
        known = ", ".join(policy_names())
        raise UnknownNameError(f"unknown policy {name!r}; known policies: {known}") from None


def make_policy(name: str, num_envs: int | None = None, config: Any | None = None, seed: int | None = None,
                **kwargs: Any) -> Policy:
    """Build the registered policy ``name`` for ``num_envs`` game slots of a game with ``config``."""
    return policy_entry(name).factory(num_envs, config, seed, **kwargs)
