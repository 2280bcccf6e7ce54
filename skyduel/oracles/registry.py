"""Registries by name: handcrafted policies (``make_policy``) and oracles (``make_oracle``).

New policies register with ``@register_policy("name", role)`` on a class or factory taking
``(num_envs, config, seed, **kwargs)``; new oracles with ``@register_oracle("name")`` on a factory taking
``(argument, context)`` and returning an object with the ``skyduel.egta.Oracle`` method ``best_response``.
Installed packages add both through entry points (groups ``skyduel.policies`` and ``skyduel.oracles``,
``skyduel.plugins``), loaded on first use in every process. The built-in oracles register themselves in
``skyduel.oracles.best_responses``, which ``skyduel.oracles`` imports; this module imports none of them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from skyduel import plugins
from skyduel.errors import UnknownNameError
from skyduel.policy import Policy, Role

__all__ = ["OracleContext", "OracleEntry", "PolicyEntry", "make_oracle", "make_policy", "oracle_entries",
           "oracle_entry", "oracle_names", "policy_entry", "policy_names", "register_oracle",
           "register_policy"]

PolicyFactory = Callable[..., Policy]


@dataclasses.dataclass(frozen=True)
class PolicyEntry:
    """A registered policy: its name, the role it plays and the factory that builds it."""

    name: str
    role: Role
    factory: PolicyFactory
    description: str = ""
    source: str = "built-in"  # where it was registered: built-in, an entry point, a plugin module


_REGISTRY: dict[str, PolicyEntry] = {}


def _same(registered: Any, factory: Any) -> bool:
    """Whether ``factory`` is the registered one, or its module imported again (``__main__`` aside)."""
    if registered is factory:
        return True
    module = getattr(factory, "__module__", None)
    return module not in (None, "__main__") and (module, getattr(factory, "__qualname__", None)) == (
        getattr(registered, "__module__", None), getattr(registered, "__qualname__", None))


def register_policy(name: str, role: Role | str,
                    description: str = "") -> Callable[[PolicyFactory], PolicyFactory]:
    """Decorator that registers a policy class or factory ``(num_envs, config, seed, **kwargs) -> Policy``."""
    role = Role(role)

    def decorator(factory: PolicyFactory) -> PolicyFactory:
        if name in _REGISTRY and not _same(_REGISTRY[name].factory, factory):
            raise ValueError(f"a policy named {name!r} is already registered")
        lines = (factory.__doc__ or "").strip().splitlines()
        doc = description or (lines[0] if lines else "")
        _REGISTRY[name] = PolicyEntry(name, role, factory, doc, plugins.describe_source(factory))
        return factory

    return decorator


def _register_policy_entry_point(name: str, obj: Any) -> None:
    """Register an entry point naming a policy class or factory; it declares its role as ``role``."""
    role = getattr(obj, "role", None)
    if role is None:
        raise UnknownNameError(f"policy entry point {name!r}: {obj!r} declares no role (give it a 'role' "
                               "attribute, or name a module that uses @register_policy)")
    register_policy(name, role)(obj)


def _load_policy_plugins() -> None:
    """The installed policies (entry-point group ``skyduel.policies``), once per process."""
    plugins.load_entry_points("policies", _register_policy_entry_point, _REGISTRY.__contains__)


def policy_names() -> list[str]:
    """Sorted names of every registered policy."""
    _load_policy_plugins()
    return sorted(_REGISTRY)


def policy_entry(name: str) -> PolicyEntry:
    """Return the entry of ``name``; unknown names raise ``UnknownNameError`` listing the known ones."""
    _load_policy_plugins()
    try:
        return _REGISTRY[name]
    except KeyError:
        known = ", ".join(f"{n} ({e.source})" for n, e in sorted(_REGISTRY.items()))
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
    source: str = "built-in"  # where it was registered: built-in, an entry point, a plugin module

    @property
    def label(self) -> str:
        """``name`` or ``name:<argument>``, with its source: ``imitation:<teacher> (built-in)``."""
        spec = f"{self.name}:<{self.argument}>" if self.argument else self.name
        return f"{spec} ({self.source})"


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
        if name in _ORACLES and not _same(_ORACLES[name].factory, factory):
            raise ValueError(f"an oracle named {name!r} is already registered")
        lines = (factory.__doc__ or "").strip().splitlines()
        _ORACLES[name] = OracleEntry(name, factory, description or (lines[0] if lines else ""), argument,
                                     plugins.describe_source(factory))
        return factory

    return decorator


def _load_oracle_plugins() -> None:
    """The installed oracles (entry-point group ``skyduel.oracles``: factories or modules), once a process."""
    plugins.load_entry_points("oracles", lambda name, factory: register_oracle(name)(factory),
                              _ORACLES.__contains__)


def oracle_names() -> list[str]:
    """Sorted names of every registered oracle."""
    _load_oracle_plugins()
    return sorted(_ORACLES)


def oracle_entries() -> list[OracleEntry]:
    """Every registered oracle's entry, by name (with where each came from, ``OracleEntry.source``)."""
    _load_oracle_plugins()
    return [entry for _, entry in sorted(_ORACLES.items())]


def oracle_entry(spec: str) -> tuple[OracleEntry, str | None]:
    """Return the entry and argument of an oracle spec ``name`` or ``name:argument``; an unknown name
    raises ``UnknownNameError`` listing every registered oracle with its source."""
    _load_oracle_plugins()
    name, _, argument = str(spec).partition(":")
    if name not in _ORACLES:
        known = ", ".join(entry.label for entry in oracle_entries())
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

