"""Forking a run: a fork of another run's first generations equals a fresh run of its config; forks that
would change what the copied generations depend on are refused, naming the setting."""

from __future__ import annotations

import json
import re

import pandas as pd
import pytest

from skyduel.cli import main
from skyduel.errors import ConfigError
from skyduel.runner import RunDirectory, resume_run, start_run
from skyduel.runner.fork import FORK_FILE, fork_run
from tests.runner.conftest import build_toy_config


def _table(frame: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """``frame`` in a fixed row order (a fork stores the copied rows first)."""
    return frame.sort_values(keys).reset_index(drop=True)


def _same_run(left: RunDirectory, right: RunDirectory) -> None:
    """Assert that two finished runs measured the same outcomes and trained on the same mixtures (both as
    stored on disk)."""
    left, right = RunDirectory.open(left.root), RunDirectory.open(right.root)
    pd.testing.assert_frame_equal(_table(left.outcomes.frame, ["pursuer", "evader", "condition"]),
                                  _table(right.outcomes.frame, ["pursuer", "evader", "condition"]))
    pd.testing.assert_frame_equal(_table(left.mixtures.frame, ["generation", "role", "opponent"]),
                                  _table(right.mixtures.frame, ["generation", "role", "opponent"]))


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> RunDirectory:
    """A finished AMSPBH toy run of three generations."""
    return start_run(build_toy_config("amspbh", generations=3), tmp_path_factory.mktemp("fork") / "source",
                     report=False)


def test_a_fork_of_the_pretraining_equals_a_fresh_run_of_another_method(source, tmp_path) -> None:
    other = build_toy_config("amspb", generations=3)
    fresh = start_run(other, tmp_path / "fresh", report=False)
    forked = fork_run(source.root, other, tmp_path / "forked", generation=0)
    assert forked.progress.completed == ["gen00/pursuer/mixture", "gen00/evader/mixture",
                                         "gen00/pursuer/train", "gen00/evader/train"]
    record = json.loads((forked.root / FORK_FILE).read_text())
    assert record["generation"] == 0 and record["steps"] == forked.progress.completed
    assert any(line.startswith("method.meta_solver.name") for line in record["config_differences"])
    member = "members/pursuer/P-gen00/member.json"
    assert (forked.root / member).read_text() == (source.root / member).read_text()
    _same_run(resume_run(forked.root, report=False), fresh)
    assert (forked.root / "members/pursuer/P-gen01").is_dir()  # trained by the fork, not copied


def test_a_fork_through_a_later_generation_continues_the_same_config(source, tmp_path) -> None:
    forked = fork_run(source.root, source.config, tmp_path / "forked", generation=1)
    assert not (forked.root / "members/evader/E-gen02").exists()
    _same_run(resume_run(forked.root, report=False), source)


def test_forks_that_change_what_the_copied_generations_depend_on_are_refused(source, tmp_path) -> None:
    with pytest.raises(ConfigError, match=re.escape("seed: 0 -> 1")):
        fork_run(source.root, build_toy_config("amspbh", generations=3, seed=1), tmp_path / "a")
    with pytest.raises(ConfigError, match=re.escape("method.meta_solver.name")):
        fork_run(source.root, build_toy_config("amspb", generations=3), tmp_path / "b", generation=1)
    longer = source.config.with_changes(pretrain={"frames": 400_000})
    with pytest.raises(ConfigError, match=re.escape("pretrain.frames")):
        fork_run(source.root, longer, tmp_path / "c")
    with pytest.raises(ConfigError, match="has 1 generations"):
        fork_run(source.root, build_toy_config("amspbh", generations=1), tmp_path / "d", generation=2)
    with pytest.raises(ConfigError, match="non-negative integer"):
        fork_run(source.root, source.config, tmp_path / "e", generation=-1)
    assert not any((tmp_path / name).exists() for name in "abcde")  # a refused fork writes nothing
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="refusing to overwrite"):
        fork_run(source.root, source.config, tmp_path / "busy")
    assert (tmp_path / "busy" / "notes.txt").read_text() == "mine"


def test_retention_may_differ_from_the_pretraining_on_but_not_from_a_later_generation() -> None:
    import dataclasses

    from skyduel.runner.config import quick_default
    from skyduel.runner.fork import allowed_fork_differences

    source = quick_default()
    retaining = dataclasses.replace(source, ppo=dataclasses.replace(source.ppo, retention_coef=1.0))
    assert allowed_fork_differences(source, retaining, 0) == ["ppo.retention_coef: 0.0 -> 1.0"]
    with pytest.raises(ConfigError, match=re.escape("ppo.retention_coef")):
        allowed_fork_differences(source, retaining, 1)


def test_an_unfinished_generation_cannot_be_forked(source, tmp_path) -> None:
    partial = tmp_path / "partial"
    fork_run(source.root, source.config, partial, generation=1)
    with pytest.raises(ConfigError, match=r"has not finished generation 2.*gen02/pursuer/mixture"):
        fork_run(partial, source.config, tmp_path / "again", generation=2)


def test_the_run_verb_forks_and_finishes(source, tmp_path, capsys) -> None:
    config = tmp_path / "amspb.toml"
    config.write_text(build_toy_config("amspb", generations=3).to_toml())
    out = tmp_path / "forked"
    assert main(["run", str(config), "--fork", str(source.root), "--out", str(out), "--quiet",
                 "--no-report"]) == 0
    assert f"forked generation 0 of {source.root}" in capsys.readouterr().out
    assert RunDirectory.open(out).progress.done("final/agents")
    assert main(["run", str(config), "--fork", str(source.root), "--fork-generation", "1", "--out",
                 str(tmp_path / "refused"), "--quiet"]) == 2
    assert "cannot fork through generation 1" in capsys.readouterr().err
