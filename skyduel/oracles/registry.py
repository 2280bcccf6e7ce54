"""Registries by name: handcrafted policies (``make_policy``) and oracles (``make_oracle``).

New policies register with ``@register_policy("name", role)`` on a class or factory taking
``(num_envs, config, seed, **kwargs)``; new oracles with ``@register_oracle("name")`` on a factory taking
``(argument, context)`` and returning an object with the ``skyduel.egta.Oracle`` method ``best_response``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from skyduel.errors import UnknownNameError
from skyduel.policy import Policy, Role

__all__ = ["OracleContext", "OracleEntry", "PolicyEntry", "make_oracle", "make_policy", "oracle_entry",
           "oracle_names", "policy_entry", "policy_names", "register_oracle", "register_policy"]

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


# ----- oracles by name ---------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class OracleContext:
    """What an oracle built by name may use: the game, the PPO and imitation settings, the device."""

    game: Any | None = None  # skyduel.game.GameConfig (None: the paper's)
    ppo: Any | None = None  # skyduel.oracles.ppo.PPOConfig (None: the "cpu" preset)
    imitation: Any | None = None  # skyduel.oracles.imitation_config.ImitationConfig (None: defaults)
    device: str = "cpu"
    progress: bool = False  # show training progress bars


OracleFactory = Callable[[str | None, OracleContext], Any]


@dataclasses.dataclass(frozen=True)
class OracleEntry:
    """A registered oracle: its name, the factory ``(argument, context) -> Oracle`` and what it does."""

    name: str
    factory: OracleFactory
    description: str = ""
    argument: str = ""  # what the part after ':' names ("" when the oracle takes none)


_ORACLES: dict[str, OracleEntry] = {}


def register_oracle(name: str, description: str = "", argument: str = "") -> Callable[[OracleFactory],
                                                                                    OracleFactory]:
    """Decorator that registers an oracle factory ``(argument, context) -> Oracle`` under ``name``.

    A run config then names it per role (``[oracles] pursuer = "name"`` or ``"name:argument"``). Example::

        @register_oracle("random-search", "hill climbing on a linear policy")
        def build(argument: str | None, context: OracleContext) -> MyOracle:
            return MyOracle(context.game)
    """
    if not isinstance(name, str) or not name or ":" in name:
        raise ValueError(f"an oracle name must be a non-empty string without ':', got {name!r}")

    def decorator(factory: OracleFactory) -> OracleFactory:
        if name in _ORACLES and _ORACLES[name].factory is not factory:
            raise ValueError(f"an oracle named {name!r} is already registered")
        lines = (factory.__doc__ or "").strip().splitlines()
        _ORACLES[name] = OracleEntry(name, factory, description or (lines[0] if lines else ""), argument)
        return factory

    return decorator


def oracle_names() -> list[str]:
    """Sorted names of every registered oracle."""
    _load_builtin_oracles()
    return sorted(_ORACLES)


def oracle_entry(spec: str) -> tuple[OracleEntry, str | None]:
    """Return the entry and argument of an oracle spec ``name`` or ``name:argument``."""
    _load_builtin_oracles()
    name, _, argument = str(spec).partition(":")
    if name not in _ORACLES:
        known = ", ".join(f"{n}:<{e.argument}>" if e.argument else n for n, e in sorted(_ORACLES.items()))
        raise UnknownNameError(f"unknown oracle {spec!r}; known oracles: {known}")
    entry = _ORACLES[name]
    if entry.argument and not argument:
        raise UnknownNameError(f"oracle {name!r} needs an argument: {name}:<{entry.argument}>")
    if not entry.argument and argument:
        raise UnknownNameError(f"oracle {name!r} takes no argument, got {spec!r}")
    return entry, argument or None


def make_oracle(spec: str, context: OracleContext | None = None) -> Any:
    """Build the oracle named by ``spec`` (``ppo``, ``imitation:frpn``, ``frozen:apf``, a user's own)."""
    entry, argument = oracle_entry(spec)
    return entry.factory(argument, context or OracleContext())


def _load_builtin_oracles() -> None:
    """Register the built-in oracles (their module imports torch lazily)."""
    from skyduel.oracles import best_responses  # noqa: F401  (registers ppo, imitation, frozen)
