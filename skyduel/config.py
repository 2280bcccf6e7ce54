"""Frozen-dataclass configs to and from TOML, with errors that name the dotted path of the bad key.

Every config in skyduel (``GameConfig``, ``PPOConfig``, ``RunConfig``, ...) is a frozen dataclass whose
fields are plain values (bool, int, float, str, str-valued Enum), tuples of those, or nested config
dataclasses. ``from_dict`` validates keys and types; each class may add range checks in
``__post_init__`` by raising ``ConfigError``.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import sys
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import tomli_w

from skyduel.errors import ConfigError
from skyduel.io import atomic_write_text

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = ["ConfigError", "from_dict", "load_toml", "read_toml", "replace", "save_toml", "to_dict", "to_toml"]

ConfigT = TypeVar("ConfigT")


def to_dict(config: Any) -> dict[str, Any]:
    """Return a TOML-ready dict of a config dataclass: every field written out, enums as their values."""
    if not dataclasses.is_dataclass(config) or isinstance(config, type):
        raise TypeError(f"to_dict expects a dataclass instance, got {type(config).__name__}")
    result: dict[str, Any] = {}
    for field in dataclasses.fields(config):
        if not field.init:
            continue
        value = _plain(getattr(config, field.name))
        if value is not None:
            result[field.name] = value
    return result


def _plain(value: Any) -> Any:
    """Turn one field value into TOML-compatible data."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return to_dict(value)
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, tuple | list):
        return [_plain(item) for item in value]
    if isinstance(value, Mapping):
        return {str(key): _plain(item) for key, item in value.items()}
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return value.item()
    return value


def to_toml(config: Any) -> str:
    """Serialize a config dataclass to TOML text."""
    return tomli_w.dumps(to_dict(config))


def save_toml(config: Any, path: str | Path) -> None:
    """Write a config dataclass to ``path`` as TOML, atomically."""
    atomic_write_text(path, to_toml(config))


def read_toml(path: str | Path, label: str = "config file") -> dict[str, Any]:
    """Read a TOML file into a dict; a missing or malformed file raises ``ConfigError`` naming it."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{label} {path} does not exist")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"{label} {path} is not valid TOML: {error}") from error


def load_toml(cls: type[ConfigT], path: str | Path) -> ConfigT:
    """Read a TOML file into config class ``cls``; bad keys and values raise ``ConfigError``."""
    return from_dict(cls, read_toml(path))


def replace(config: ConfigT, **changes: Any) -> ConfigT:
    """Return a copy of a frozen config with ``changes`` applied and validated."""
    merged = to_dict(config)
    merged.update({key: _plain(value) for key, value in changes.items()})
    return from_dict(type(config), merged)


def from_dict(cls: type[ConfigT], data: Mapping[str, Any], path: str = "") -> ConfigT:
    """Build config class ``cls`` from a mapping; unknown keys and wrong types name their dotted path."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path or cls.__name__}: expected a table, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {field.name: field for field in dataclasses.fields(cls) if field.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        where = f" in [{path}]" if path else ""
        names = ", ".join(_join(path, key) for key in unknown)
        raise ConfigError(f"unknown config key{'s' if len(unknown) > 1 else ''} {names}{where}; "
                          f"known keys: {', '.join(sorted(fields))}")
    values = {name: _convert(hints[name], data[name], _join(path, name)) for name in fields if name in data}
    try:
        return cls(**values)
    except ConfigError as error:
        if path and not str(error).startswith(path):
            raise ConfigError(f"{path}.{error}") from error
        raise
    except TypeError as error:
        raise ConfigError(f"{path or cls.__name__}: {error}") from error


def _join(path: str, key: str) -> str:
    """Join a dotted path and a key."""
    return f"{path}.{key}" if path else key


def _convert(hint: Any, value: Any, path: str) -> Any:
    """Check and convert one value against its type hint."""
    origin = typing.get_origin(hint)
    arguments = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in arguments:
            return None
        errors = []
        for option in arguments:
            if option is type(None):
                continue
            try:
                return _convert(option, value, path)
            except ConfigError as error:
                errors.append(str(error))
        raise ConfigError(errors[0] if errors else f"{path}: unsupported value {value!r}")
    if origin is typing.Literal:
        if value not in arguments:
            raise ConfigError(f"{path}: {value!r} is not one of {', '.join(map(repr, arguments))}")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}: expected a list, got {type(value).__name__} {value!r}")
        if len(arguments) == 2 and arguments[1] is Ellipsis:
            return tuple(_convert(arguments[0], item, f"{path}[{i}]") for i, item in enumerate(value))
        if len(arguments) != len(value):
            raise ConfigError(f"{path}: expected {len(arguments)} values, got {len(value)}")
        return tuple(_convert(option, item, f"{path}[{i}]")
                     for i, (option, item) in enumerate(zip(arguments, value, strict=True)))
    if origin in (dict, Mapping) or hint is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{path}: expected a table, got {type(value).__name__}")
        value_hint = arguments[1] if len(arguments) == 2 else Any
        return {key: _convert(value_hint, item, f"{path}.{key}") for key, item in value.items()}
    if hint is Any:
        return value
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        if dataclasses.is_dataclass(value) and isinstance(value, hint):
            return value
        return from_dict(hint, value, path)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        if isinstance(value, hint):
            return value
        try:
            return hint(value)
        except ValueError:
            known = ", ".join(repr(member.value) for member in hint)
            raise ConfigError(f"{path}: {value!r} is not one of {known}") from None
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        if not math.isfinite(value):  # TOML has nan and inf; no config field means either
            raise ConfigError(f"{path}: expected a finite number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return value
    return value
