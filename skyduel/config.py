"""Frozen-dataclass configs: declared ranges, checks, and TOML in and out, with errors naming dotted paths.

Every config in skyduel (``GameConfig``, ``PPOConfig``, ``RunConfig``, ...) is a frozen dataclass whose
fields are plain values (bool, int, float, str, str-valued Enum), tuples of those, nested config
dataclasses, or a registry entry chosen by name (``named``). A field declares its accepted values once,
in its metadata, and the class checks them at construction by inheriting ``Checked``::

    @dataclasses.dataclass(frozen=True)
    class Example(Checked):
        rate: float = bounded(0.1, 0, 1, low_open=True)   # = field(default=0.1, metadata=bounds(...))
        mode: str = choice("fast", "fast", "slow")
        layers: tuple[int, ...] = bounded((64, 64), 1, nonempty=True)   # each item >= 1

``Example(rate=0)`` raises ``ConfigError("rate: must be > 0 and <= 1, got 0")``; loaded from TOML under
``[run.example]`` the same problem reads ``run.example.rate: must be > 0 and <= 1, got 0``. Checks that
relate several fields stay short explicit code in the class's ``__post_init__`` (after
``super().__post_init__()``), raising ``ConfigError.at(field, problem)`` so the loader can prefix the
path. ``from_dict`` checks keys and types: an unknown key names its dotted path and the accepted keys.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import numbers
import sys
import types
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import tomli_w

from skyduel.errors import ConfigError, UnknownNameError
from skyduel.io import atomic_write_text

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "Checked",
    "ConfigError",
    "OneOf",
    "Range",
    "bounded",
    "bounds",
    "check_fields",
    "choice",
    "from_dict",
    "load_toml",
    "named",
    "non_negative",
    "one_of",
    "positive",
    "read_toml",
    "replace",
    "save_toml",
    "to_dict",
    "to_toml",
]

ConfigT = TypeVar("ConfigT")

CHECK = "skyduel.check"
"""Field-metadata key of a field's declared ``Range`` or ``OneOf``."""
NAMED = "skyduel.named"
"""Field-metadata key of a registry lookup: the field holds the registered dataclass chosen by name."""


# ----- declared ranges ---------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Range:
    """Accepted interval of a number, or of every number of a tuple field (``nonempty``: at least one)."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    nonempty: bool = False

    def describe(self) -> str:
        """The interval in words: ``> 0``, ``>= 0 and <= 1``, ``finite``."""
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {self.low}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {self.high}")
        return " and ".join(parts) or "finite"

    def problem(self, value: Any) -> str | None:
        """Say what is wrong with one number (None: nothing)."""
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return f"expected a number, got {value!r}"
        if not math.isfinite(value):
            return f"must be a finite number, got {value!r}"
        below = self.low is not None and (value <= self.low if self.low_open else value < self.low)
        above = self.high is not None and (value >= self.high if self.high_open else value > self.high)
        return f"must be {self.describe()}, got {value!r}" if below or above else None


@dataclasses.dataclass(frozen=True)
class OneOf:
    """Accepted values of a field, or of every item of a tuple field (``nonempty``: at least one)."""

    choices: tuple[Any, ...]
    nonempty: bool = False

    def describe(self) -> str:
        """The choices in words."""
        return "one of " + ", ".join(map(repr, self.choices))

    def problem(self, value: Any) -> str | None:
        """Say what is wrong with one value (None: nothing)."""
        known = ", ".join(map(repr, self.choices))
        return None if value in self.choices else f"unknown value {value!r}; known: {known}"


def bounds(low: float | None = None, high: float | None = None, *, low_open: bool = False,
           high_open: bool = False, nonempty: bool = False) -> dict[str, Any]:
    """Field metadata: the value (each item of a tuple) lies in ``[low, high]`` (open ends on request)."""
    return {CHECK: Range(low, high, low_open, high_open, nonempty)}


def one_of(*choices: Any, nonempty: bool = False) -> dict[str, Any]:
    """Field metadata: the value (each item of a tuple) is one of ``choices``."""
    return {CHECK: OneOf(tuple(choices), nonempty)}


def bounded(default: Any = dataclasses.MISSING, low: float | None = None, high: float | None = None, *,
            low_open: bool = False, high_open: bool = False, nonempty: bool = False) -> Any:
    """A dataclass field with ``default`` (none: required) whose value (each item of a tuple) lies in
    ``[low, high]``."""
    return dataclasses.field(default=default, metadata=bounds(low, high, low_open=low_open,
                                                              high_open=high_open, nonempty=nonempty))


def positive(default: Any = dataclasses.MISSING) -> Any:
    """A dataclass field with ``default`` whose value (each item of a tuple) is finite and > 0."""
    return bounded(default, 0, low_open=True)


def non_negative(default: Any = dataclasses.MISSING) -> Any:
    """A dataclass field with ``default`` whose value (each item of a tuple) is finite and >= 0."""
    return bounded(default, 0)


def choice(default: Any, *choices: Any, nonempty: bool = False) -> Any:
    """A dataclass field with ``default`` whose value (each item of a tuple) is one of ``choices``."""
    return dataclasses.field(default=default, metadata=one_of(*choices, nonempty=nonempty))


def named(lookup: Callable[[str], type]) -> dict[str, Any]:
    """Field metadata: the field holds an instance of the dataclass ``lookup(name)`` returns.

    In TOML the field is either the bare name (``meta_solver = "hedge"``, the class's defaults) or a table
    whose ``name`` key picks the class and whose other keys are its fields
    (``[method.meta_solver]`` ``name = "hedge"`` ``gamma = 0.5``); ``to_dict`` writes the table form.
    The class names itself with a ``name`` class attribute.
    """
    return {NAMED: lookup}


def check_fields(config: Any) -> None:
    """Raise ``ConfigError`` naming the first field of ``config`` outside its declared range or choices."""
    label = getattr(type(config), "config_label", "")
    for field in dataclasses.fields(config):
        spec = field.metadata.get(CHECK)
        if spec is None:
            continue
        value = getattr(config, field.name)
        if isinstance(value, tuple | list):
            if spec.nonempty and not value:
                raise ConfigError.at(field.name, f"needs at least one value, each {spec.describe()}", label)
            for index, item in enumerate(value):
                problem = spec.problem(item)
                if problem:
                    raise ConfigError.at(f"{field.name}[{index}]", problem, label)
            continue
        problem = spec.problem(value)
        if problem:
            raise ConfigError.at(field.name, problem, label)


class Checked:
    """Base of config dataclasses: construction checks every field's declared range (``check_fields``).

    ``config_label`` (optional class attribute, e.g. ``"imitation."``) prefixes the key in messages of a
    config built directly in Python; a loader replaces it with the dotted path of the TOML table.
    """

    config_label: ClassVar[str] = ""

    def __post_init__(self) -> None:
        """Check the declared ranges; a subclass adds cross-field checks after ``super().__post_init__()``."""
        check_fields(self)


def to_dict(config: Any) -> dict[str, Any]:
    """Return a TOML-ready dict of a config dataclass: every field written out, enums as their values."""
    if not dataclasses.is_dataclass(config) or isinstance(config, type):
        raise TypeError(f"to_dict expects a dataclass instance, got {type(config).__name__}")
    result: dict[str, Any] = {}
    for field in dataclasses.fields(config):
        if not field.init:
            continue
        value = _plain(getattr(config, field.name))
        if NAMED in field.metadata and isinstance(value, dict):
            value = {"name": getattr(config, field.name).name, **value}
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
    """Build config class ``cls`` from a mapping; unknown keys and wrong types name their dotted path.

    A class with a ``resolve_table(data, path)`` classmethod gets to expand its raw table first (presets,
    older spellings of a key); the result is then checked like any other table.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path or cls.__name__}: expected a table, got {type(data).__name__}")
    resolve = getattr(cls, "resolve_table", None)
    if resolve is not None:  # a class may expand presets or older spellings of its table first
        data = resolve(data, path)
    hints = typing.get_type_hints(cls)
    fields = {field.name: field for field in dataclasses.fields(cls) if field.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        where = f" in [{path}]" if path else ""
        names = ", ".join(_join(path, key) for key in unknown)
        raise ConfigError(f"unknown config key{'s' if len(unknown) > 1 else ''} {names}{where}; "
                          f"known keys: {', '.join(sorted(fields))}")
    values = {name: _convert_field(fields[name], hints[name], data[name], _join(path, name))
              for name in fields if name in data}
    try:
        return cls(**values)
    except ConfigError as error:
        if error.key is not None:
            raise ConfigError.at(_join(path, error.key), error.problem) from error
        if path and not str(error).startswith(path):
            raise ConfigError(f"{path}.{error}") from error
        raise
    except TypeError as error:
        raise ConfigError(f"{path or cls.__name__}: {error}") from error


def _join(path: str, key: str) -> str:
    """Join a dotted path and a key."""
    return f"{path}.{key}" if path else key


def _convert_field(field: dataclasses.Field, hint: Any, value: Any, path: str) -> Any:
    """Convert one field's value; a ``named`` field builds the registered class its table names."""
    lookup = field.metadata.get(NAMED)
    if lookup is None or dataclasses.is_dataclass(value):
        return _convert(hint, value, path)
    if isinstance(value, str):
        value = {"name": value}
    if not isinstance(value, Mapping) or not isinstance(value.get("name"), str):
        raise ConfigError(f"{path}: expected a name or a table with a 'name' key, got {value!r}")
    try:
        cls = lookup(value["name"])
    except UnknownNameError as error:
        raise UnknownNameError(f"{path}.name: {error}") from None
    return from_dict(cls, {key: item for key, item in value.items() if key != "name"}, path)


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
