"""Plugins: a user's oracles, meta-solvers and policies, found in every process that builds them.

Two ways in, both read by the registries (``skyduel.oracles.register_oracle``,
``skyduel.meta_solvers.register_meta_solver``, ``skyduel.oracles.register_policy``):

- An installed package declares entry points; each registry loads its group on first use, in every process
  (the CLI, ``skyduel run --workers N``'s worker processes, Ray workers)::

      [project.entry-points."skyduel.oracles"]
      random-search = "mypackage.oracles:build_random_search"   # a factory (argument, context) -> Oracle
      [project.entry-points."skyduel.meta_solvers"]
      softmax = "mypackage.solvers:Softmax"                      # a frozen dataclass of its parameters
      [project.entry-points."skyduel.policies"]
      zigzag = "mypackage.policies"                              # a module that registers on import

  An entry point names either the object to register under the entry point's name, or a module whose
  import registers its own names (with the decorators).
- Code that is not installed: a run config's ``plugins = ["mypackage.oracles"]`` names modules that the run
  imports (on ``sys.path``: the working directory, ``PYTHONPATH``) in the parent, in each worker and in
  each Ray worker before anything is built.

Every registered name keeps where it came from (``source``), and an unknown name lists them all.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.metadata
import types
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from skyduel.errors import ConfigError

__all__ = ["GROUPS", "current_source", "describe_source", "load_entry_points", "load_plugins"]

GROUPS = {registry: f"skyduel.{registry}" for registry in ("oracles", "meta_solvers", "policies")}
"""Entry-point group of each registry: ``skyduel.oracles``, ``skyduel.meta_solvers``, ``skyduel.policies``."""

_LOADED_GROUPS: set[str] = set()
_LOADED_MODULES: set[str] = set()
_SOURCE: list[str] = []  # the source being loaded (innermost last)


def current_source() -> str | None:
    """Where the registrations happening now come from (an entry point or a plugin module), else None."""
    return _SOURCE[-1] if _SOURCE else None


def describe_source(obj: Any) -> str:
    """The source of a registration of ``obj``: the plugin being loaded, ``built-in`` or its module."""
    loading = current_source()
    if loading is not None:
        return loading
    module = str(getattr(obj, "__module__", "") or "")
    if module == "skyduel" or module.startswith("skyduel."):
        return "built-in"
    return f"module {module}" if module else "unknown"


@contextlib.contextmanager
def _loading(source: str) -> Iterator[None]:
    """Attribute the registrations made inside to ``source``."""
    _SOURCE.append(source)
    try:
        yield
    finally:
        _SOURCE.pop()


def _entry_source(entry_point: importlib.metadata.EntryPoint) -> str:
    """``entry point NAME = VALUE (DIST VERSION)``."""
    dist = getattr(entry_point, "dist", None)
    package = f" ({dist.metadata['Name']} {dist.version})" if dist is not None else ""
    return f"entry point {entry_point.name} = {entry_point.value}{package}"


def load_entry_points(registry: str, register: Callable[[str, Any], None],
                      registered: Callable[[str], bool]) -> None:
    """Load the entry points of ``registry``'s group once per process.

    ``register(name, obj)`` registers an entry point that names an object; an entry point naming a module
    (or an object that registered itself on import, ``registered(name)``) needs nothing more.
    """
    group = GROUPS[registry]
    if group in _LOADED_GROUPS:
        return
    _LOADED_GROUPS.add(group)  # first: a plugin that asks its registry while loading does not loop
    for entry_point in importlib.metadata.entry_points(group=group):
        source = _entry_source(entry_point)
        with _loading(source):
            try:
                obj = entry_point.load()
            except Exception as error:
                raise ConfigError(f"plugin {source}: cannot load it "
                                  f"({type(error).__name__}: {error})") from error
            if not isinstance(obj, types.ModuleType) and not registered(entry_point.name):
                register(entry_point.name, obj)


def load_plugins(modules: Sequence[str]) -> None:
    """Import the plugin ``modules`` (a run config's ``plugins``) once a process, for their registrations."""
    for name in modules:
        if name in _LOADED_MODULES:
            continue
        with _loading(f"plugin module {name}"):
            try:
                importlib.import_module(name)
            except ModuleNotFoundError as error:
                raise ConfigError(f"plugins: cannot import {name!r} ({error}); put its folder on PYTHONPATH "
                                  "or run from it, or install it as a package") from error
        _LOADED_MODULES.add(name)
