"""Tests of the TOML config layer and atomic writes shared by every skyduel config."""

from __future__ import annotations

import dataclasses
import enum
import os
from pathlib import Path
from typing import Any, ClassVar

import pytest

from skyduel.config import (
    Checked,
    bounded,
    choice,
    from_dict,
    load_toml,
    named,
    positive,
    replace,
    save_toml,
    to_dict,
)
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.io import atomic_write_text


class _Mode(str, enum.Enum):
    FAST = "fast"
    SLOW = "slow"


@dataclasses.dataclass(frozen=True)
class _Inner:
    gain: float = 1.0
    layers: tuple[int, ...] = (64, 64)

    def __post_init__(self) -> None:
        if self.gain < 0:
            raise ConfigError(f"gain must be >= 0, got {self.gain}")


@dataclasses.dataclass(frozen=True)
class _Outer:
    name: str = "run"
    seed: int = 0
    mode: _Mode = _Mode.FAST
    enabled: bool = True
    limit: float | None = None
    inner: _Inner = dataclasses.field(default_factory=_Inner)


def test_round_trip_through_toml(tmp_path: Path) -> None:
    config = _Outer(name="x", seed=3, mode=_Mode.SLOW, limit=2.5, inner=_Inner(gain=0.5, layers=(8, 4, 2)))
    save_toml(config, tmp_path / "config.toml")
    assert load_toml(_Outer, tmp_path / "config.toml") == config


def test_every_default_is_written_out() -> None:
    data = to_dict(_Outer())
    assert data == {"name": "run", "seed": 0, "mode": "fast", "enabled": True,
                    "inner": {"gain": 1.0, "layers": [64, 64]}}


def test_unknown_key_names_its_dotted_path() -> None:
    with pytest.raises(ConfigError, match=r"inner\.gian"):
        from_dict(_Outer, {"inner": {"gian": 2.0}})


def test_wrong_type_names_its_path() -> None:
    with pytest.raises(ConfigError, match=r"seed: expected an integer"):
        from_dict(_Outer, {"seed": "three"})
    with pytest.raises(ConfigError, match=r"enabled: expected true or false"):
        from_dict(_Outer, {"enabled": 1})
    with pytest.raises(ConfigError, match=r"mode: 'medium' is not one of"):
        from_dict(_Outer, {"mode": "medium"})
    with pytest.raises(ConfigError, match=r"inner\.layers\[1\]"):
        from_dict(_Outer, {"inner": {"layers": [1, "a"]}})


def test_range_check_of_nested_class_is_prefixed() -> None:
    with pytest.raises(ConfigError, match=r"inner\.gain must be >= 0"):
        from_dict(_Outer, {"inner": {"gain": -1.0}})


def test_replace_validates() -> None:
    assert replace(_Outer(), seed=7).seed == 7
    with pytest.raises(ConfigError):
        replace(_Outer(), seed=1.5)


def test_bad_file_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        load_toml(_Outer, tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("seed = = 3")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_toml(_Outer, tmp_path / "bad.toml")


def test_atomic_write_keeps_old_file_when_writer_fails(tmp_path: Path) -> None:
    target = tmp_path / "table.txt"
    atomic_write_text(target, "old")
    from skyduel.io import atomic_path

    with pytest.raises(RuntimeError), atomic_path(target) as temporary:
        temporary.write_text("half-written")
        raise RuntimeError("killed")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["table.txt"]


# ----- declared ranges ---------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class _Declared(Checked):
    config_label: ClassVar[str] = "declared."

    rate: float = bounded(0.5, 0, 1, low_open=True)
    count: int = bounded(1, 1)
    mode: str = choice("fast", "fast", "slow")
    widths: tuple[int, ...] = bounded((8,), 1, nonempty=True)
    tags: tuple[str, ...] = choice(("a",), "a", "b")
    low: float = 0.0
    high: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.low > self.high:
            raise ConfigError.at("low", f"{self.low} exceeds high ({self.high})", self.config_label)


@dataclasses.dataclass(frozen=True)
class _Named(Checked):
    strength: float = positive(1.0)
    name: ClassVar[str] = "named"


def _lookup(name: str) -> type:
    if name != "named":
        raise UnknownNameError(f"unknown solver {name!r}; known: named")
    return _Named


@dataclasses.dataclass(frozen=True)
class _Holder:
    declared: _Declared = dataclasses.field(default_factory=_Declared)
    solver: Any = dataclasses.field(default_factory=_Named, metadata=named(_lookup))


@pytest.mark.parametrize(("changes", "message"), [
    ({"rate": 0}, "declared.rate: must be > 0 and <= 1, got 0"),
    ({"rate": float("nan")}, "declared.rate: must be a finite number, got nan"),
    ({"rate": "x"}, "declared.rate: expected a number, got 'x'"),
    ({"count": 0}, "declared.count: must be >= 1, got 0"),
    ({"mode": "medium"}, "declared.mode: unknown value 'medium'; known: 'fast', 'slow'"),
    ({"widths": ()}, "declared.widths: needs at least one value, each >= 1"),
    ({"widths": (8, 0)}, "declared.widths[1]: must be >= 1, got 0"),
    ({"tags": ("a", "c")}, "declared.tags[1]: unknown value 'c'; known: 'a', 'b'"),
    ({"low": 2.0}, "declared.low: 2.0 exceeds high (1.0)"),
])
def test_declared_ranges_are_checked_at_construction(changes: dict, message: str) -> None:
    with pytest.raises(ConfigError) as caught:
        _Declared(**changes)
    assert str(caught.value) == message


def test_a_loaded_table_names_the_dotted_path_instead_of_the_label() -> None:
    with pytest.raises(ConfigError) as caught:
        from_dict(_Holder, {"declared": {"widths": [8, -1]}})
    assert str(caught.value) == "declared.widths[1]: must be >= 1, got -1"
    with pytest.raises(ConfigError, match=r"^run\.declared\.low: 3\.0 exceeds high"):
        from_dict(_Holder, {"declared": {"low": 3.0}}, "run")
    with pytest.raises(ConfigError, match=r"^count: must be >= 1, got 0$"):
        from_dict(_Declared, {"count": 0})


def test_a_named_field_is_chosen_by_name_and_written_with_it() -> None:
    assert from_dict(_Holder, {"solver": "named"}).solver == _Named()
    holder = from_dict(_Holder, {"solver": {"name": "named", "strength": 2.0}})
    assert holder.solver == _Named(strength=2.0)
    assert to_dict(holder)["solver"] == {"name": "named", "strength": 2.0}
    assert from_dict(_Holder, to_dict(holder)) == holder
    with pytest.raises(UnknownNameError, match=r"solver\.name: unknown solver 'other'"):
        from_dict(_Holder, {"solver": "other"})
    with pytest.raises(ConfigError, match=r"solver: expected a name or a table with a 'name' key"):
        from_dict(_Holder, {"solver": {"strength": 2.0}})
    with pytest.raises(ConfigError, match=r"solver\.strength: must be > 0"):
        from_dict(_Holder, {"solver": {"name": "named", "strength": 0.0}})
    with pytest.raises(ConfigError, match=r"unknown config key solver\.bogus.*known keys: strength"):
        from_dict(_Holder, {"solver": {"name": "named", "bogus": 1}})
