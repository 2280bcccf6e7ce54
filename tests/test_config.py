"""Tests of the TOML config layer and atomic writes shared by every skyduel config."""

from __future__ import annotations

import dataclasses
import enum
import os
from pathlib import Path

import pytest

from skyduel.config import from_dict, load_toml, replace, save_toml, to_dict
from skyduel.errors import ConfigError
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
