"""Fuzzed TOML configs for the loaders of ``run``, ``train``, ``evaluate``, ``sweep`` and ``fly``.

Each example starts from a valid config and mutates a few keys (unknown keys, wrong types, NaN/inf,
negative and huge numbers, nested tables where scalars belong, deletions). The loader must either accept
the file or raise a one-line ``SkyduelError`` (``ConfigError``/``UnknownNameError``) that names one of the
mutated keys; any other exception is a bug.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from skyduel import config as config_io
from skyduel.errors import SkyduelError

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

WEIRD_VALUES = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, -1, 0, -1e300, 1e300, 2**63 - 1, -(2**63), 10**18,
                     "", "nan", "cuda", True, False, [], [1, "a"], {}, {"x": 1}, -0.5, 3.5])
    | st.integers(-(2**63), 2**63 - 1) | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8) | st.lists(st.integers(-5, 5), max_size=3))


def _paths(data: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every key path of a nested table."""
    paths = []
    for key, value in data.items():
        paths.append((*prefix, key))
        if isinstance(value, dict):
            paths.extend(_paths(value, (*prefix, key)))
    return paths


@st.composite
def mutated(draw: st.DrawFn, base: dict[str, Any]) -> tuple[dict[str, Any], list[tuple[str, ...]]]:
    """``base`` with 1-3 mutations; returns the document and the mutated key paths."""
    import copy

    data = copy.deepcopy(base)
    changed = []
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        kind = draw(st.sampled_from(["value", "value", "unknown", "delete"]))
        path = draw(st.sampled_from(paths)) if paths else ("x",)
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        if kind == "unknown":
            table = parent[path[-1]] if isinstance(parent.get(path[-1]), dict) else parent
            prefix = path if table is not parent else path[:-1]
            name = draw(st.sampled_from(["bogus", "Seed", "frames ", "num-envs"]))
            table[name] = draw(WEIRD_VALUES)
            changed.append((*prefix, name))
        elif kind == "delete":
            del parent[path[-1]]
            changed.append(path)
        else:
            parent[path[-1]] = draw(WEIRD_VALUES)
            changed.append(path)
    return data, changed


def _write(tmp_path: Path, data: dict[str, Any]) -> Path:
    path = tmp_path / "fuzz.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def _assert_finite(value: Any, path: str = "") -> None:
    """A config that loads holds no NaN or infinite number (TOML can write both)."""
    if dataclasses.is_dataclass(value):
        for field in dataclasses.fields(value):
            _assert_finite(getattr(value, field.name), f"{path}.{field.name}")
    elif isinstance(value, dict):
        for key, item in value.items():
            _assert_finite(item, f"{path}.{key}")
    elif isinstance(value, list | tuple):
        for index, item in enumerate(value):
            _assert_finite(item, f"{path}[{index}]")
    elif isinstance(value, float):
        assert math.isfinite(value), f"{path} = {value} was accepted"


def _check(loader, tmp_path: Path, example) -> None:
    data, changed = example
    path = _write(tmp_path, data)
    try:
        _assert_finite(loader(path))
    except SkyduelError as error:
        message = str(error)
        assert message and "\n" not in message.strip(), message
        names = {part.strip() for key in changed for part in key} | {".".join(key) for key in changed}
        assert any(name and name in message for name in names), (message, changed)


# ----- run -------------------------------------------------------------------------------------------

def _run_base() -> dict[str, Any]:
    from tests.runner.conftest import build_toy_config

    data = config_io.to_dict(build_toy_config().with_changes(world="quadrotor"))
    data["ppo"] = {"learning_rate": 3e-4}
    data["game"] = {"capture_radius": 0.1}
    return data


def _load_run(path: Path) -> Any:
    from skyduel.runner import load_run_config

    return load_run_config(path)  # the game and ppo tables are typed (and checked) while loading


@SETTINGS
@given(example=mutated(_run_base()))
def test_run_configs(tmp_path, example) -> None:
    _check(_load_run, tmp_path, example)


# ----- train -----------------------------------------------------------------------------------------

def _train_base() -> dict[str, Any]:
    return {"ppo": {"learning_rate": 3e-4, "num_epochs": 5, "actor_hidden": [64, 64], "gamma": 0.99},
            "game": {"capture_radius": 0.1, "horizon_s": 10.0}}


def _load_train(path: Path) -> Any:
    from skyduel.cli.train import _resolve_configs

    args = argparse.Namespace(config=path, preset="cpu", frames=None, num_envs=None, device=None,
                              warm_start_mode=None)
    return _resolve_configs(args)


@SETTINGS
@given(example=mutated(_train_base()))
def test_train_configs(tmp_path, example) -> None:
    _check(_load_train, tmp_path, example)


# ----- evaluate --------------------------------------------------------------------------------------

def _game_base() -> dict[str, Any]:
    from skyduel.game import GameConfig

    return config_io.to_dict(GameConfig())


def _load_game(path: Path) -> Any:
    from skyduel.game import GameConfig

    return config_io.load_toml(GameConfig, path)


@SETTINGS
@given(example=mutated(_game_base()))
def test_evaluate_game_configs(tmp_path, example) -> None:
    _check(_load_game, tmp_path, example)


# ----- sweep -----------------------------------------------------------------------------------------

def _sweep_base() -> dict[str, Any]:
    import tomllib

    from tests.distributed.conftest import EXAMPLE_SWEEP

    return tomllib.loads(EXAMPLE_SWEEP.read_text())


@SETTINGS
@given(example=mutated(_sweep_base()))
def test_sweep_files(tmp_path, example) -> None:
    from skyduel.distributed.sweep import load_sweep

    _check(lambda path: [point.config for point in load_sweep(path, tmp_path / "out").points], tmp_path,
           example)


# ----- fly (the hardware-path configs) ---------------------------------------------------------------

FLY_CONFIGS = ["skyduel.hardware.runner:TrialConfig", "skyduel.hardware.safety:SafetyConfig",
               "skyduel.hardware.sim_link:FirmwareConfig", "skyduel.hardware.session:MocapNoise"]


def _fly_class(spec: str) -> type:
    import importlib

    module, name = spec.split(":")
    return getattr(importlib.import_module(module), name)


@pytest.mark.parametrize("spec", FLY_CONFIGS)
def test_fly_configs(tmp_path_factory, spec: str) -> None:
    cls = _fly_class(spec)
    base = {field.name: getattr(cls(), field.name) for field in dataclasses.fields(cls)}
    base = config_io.to_dict(cls()) if base else base

    @SETTINGS
    @given(example=mutated(base))
    def check(example) -> None:
        _check(lambda path: config_io.load_toml(cls, path), tmp_path_factory.mktemp("fly"), example)

    check()


# ----- command-line seeds (found by the fuzzing: a negative seed reached numpy as a traceback) ---------

@pytest.mark.parametrize("argv", [
    ["evaluate", "--pursuer", "frpn", "--evader", "hover", "--episodes", "2", "--seed", "-1"],
    ["fly", "--pursuer", "frpn", "--evader", "hover", "--sim", "--seed", "-1", "--out", "{tmp}/fly"],
    ["train", "--role", "pursuer", "--against", "hover", "--seed", "-1", "--out", "{tmp}/train"],
    ["run", "--backend", "toy", "--seed", "-1", "--out", "{tmp}/run"],
])
def test_negative_seeds_are_one_line_errors_that_leave_nothing(tmp_path, capsys, argv) -> None:
    from skyduel.cli import main

    assert main([part.format(tmp=tmp_path) for part in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "seed" in err and len(err.splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []
