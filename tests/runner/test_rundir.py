"""Run directories: layout, no silent overwrite, refusal of another config, atomic progress."""

from __future__ import annotations

import json
import re

import pytest

from skyduel.errors import ConfigError
from skyduel.runner import RunDirectory, config_differences
from skyduel.runner.lock import LOCK_NAME
from skyduel.runner.progress import Progress
from skyduel.runner.rundir import refuse_existing
from tests.runner.conftest import build_toy_config


def test_create_writes_the_layout(tmp_path, toy_config) -> None:
    directory = RunDirectory.create(tmp_path / "run", toy_config)
    for folder in ("game", "members/pursuer", "members/evader", "report"):
        assert (directory.root / folder).is_dir()
    assert RunDirectory.open(directory.root).config == toy_config


def test_an_existing_run_is_never_overwritten(tmp_path, toy_config) -> None:
    RunDirectory.create(tmp_path / "run", toy_config)
    with pytest.raises(ConfigError, match="--resume"):
        RunDirectory.create(tmp_path / "run", toy_config)
    other = build_toy_config("amspb")
    with pytest.raises(ConfigError, match=re.escape("method.meta_solver.name: 'hedge' -> 'uniform'")):
        RunDirectory.create(tmp_path / "run", other)
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not empty"):
        RunDirectory.create(tmp_path / "busy", toy_config)
    assert (tmp_path / "busy" / "notes.txt").read_text() == "mine"
    (tmp_path / "a-file").write_text("mine")
    with pytest.raises(ConfigError, match="is a file, not a folder"):
        RunDirectory.create(tmp_path / "a-file", toy_config)
    assert (tmp_path / "a-file").read_text() == "mine"


def test_a_folder_holding_only_the_writers_lock_takes_a_new_run(tmp_path, toy_config) -> None:
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / LOCK_NAME).write_text("")
    refuse_existing(tmp_path / "run", toy_config)  # the lock a writer takes before creating the run
    assert RunDirectory.create(tmp_path / "run", toy_config).config == toy_config


def test_open_refuses_another_config_naming_the_difference(tmp_path, toy_config) -> None:
    RunDirectory.create(tmp_path / "run", toy_config)
    with pytest.raises(ConfigError, match=r"seed: 0 -> 7"):
        RunDirectory.open(tmp_path / "run", build_toy_config(seed=7))
    with pytest.raises(ConfigError, match="not a run directory"):
        RunDirectory.open(tmp_path / "elsewhere")


def test_config_differences_lists_dotted_keys(toy_config) -> None:
    other = build_toy_config(generations=3)
    assert config_differences(toy_config, other) == ["generations: 2 -> 3"]
    assert config_differences(toy_config, toy_config) == []


def test_progress_is_persisted_after_each_step(tmp_path) -> None:
    progress = Progress(tmp_path / "progress.json")
    progress.complete("a", 1.0)
    progress.complete("b")
    progress.complete("a")
    reloaded = Progress(tmp_path / "progress.json")
    assert reloaded.completed == ["a", "b"] and reloaded.last == "b" and reloaded.done("a")
    assert json.loads((tmp_path / "progress.json").read_text())["last_completed"] == "b"
    assert not list(tmp_path.glob(".*.tmp"))


def test_corrupt_progress_is_reported(tmp_path) -> None:
    (tmp_path / "progress.json").write_text("{not json")
    with pytest.raises(ConfigError, match=re.escape("progress.json")):
        Progress(tmp_path / "progress.json")
