"""``skyduel run --executor process|ray`` on the toy world: the same run directory as a local run."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from skyduel.cli import main
from skyduel.runner import RunDirectory
from tests.runner.conftest import build_toy_config


def _config_file(tmp_path: Path, method: str = "amspbh", generations: int = 2) -> Path:
    path = tmp_path / f"{method}.toml"
    path.write_text(build_toy_config(method, generations=generations).to_toml())
    return path


def _run(config: Path, out: Path, *extra: str) -> RunDirectory:
    assert main(["run", str(config), "--out", str(out), "--quiet", "--no-report", *extra]) == 0
    return RunDirectory.open(out)


def _member_files(root: Path) -> dict[str, bytes]:
    return {str(path.relative_to(root)): path.read_bytes()
            for path in sorted((root / "members").rglob("*")) if path.is_file()}


def _assert_same_run(first: RunDirectory, second: RunDirectory) -> None:
    key = ["pursuer", "evader", "condition"]
    pd.testing.assert_frame_equal(first.outcomes.frame.sort_values(key).reset_index(drop=True),
                                  second.outcomes.frame.sort_values(key).reset_index(drop=True))
    pd.testing.assert_frame_equal(first.mixtures.frame, second.mixtures.frame)
    assert first.progress.completed == second.progress.completed
    files = _member_files(first.root)
    assert files and files == _member_files(second.root)


def test_process_executor_run_equals_the_local_run(tmp_path, capsys) -> None:
    config = _config_file(tmp_path, generations=1)
    local = _run(config, tmp_path / "local")
    pooled = _run(config, tmp_path / "pool", "--executor", "process", "--workers", "2", "--chunk-size", "3")
    _assert_same_run(local, pooled)
    assert "vs hover" in capsys.readouterr().out


def test_contradictory_executor_options_write_nothing(tmp_path, capsys) -> None:
    out = tmp_path / "never"
    assert main(["run", str(_config_file(tmp_path)), "--out", str(out), "--quiet", "--executor", "local",
                 "--ray-address", "auto"]) == 2
    assert "--ray-address needs --executor ray" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.ray
@pytest.mark.parametrize("method", ["amspbh", "amsdrl"])
def test_ray_executor_run_equals_the_local_run(ray_instance, tmp_path, method: str) -> None:
    config = _config_file(tmp_path, method)
    local = _run(config, tmp_path / "local")
    remote = _run(config, tmp_path / "ray", "--executor", "ray", "--chunk-size", "5")
    _assert_same_run(local, remote)
    assert ray_instance.is_initialized()


@pytest.mark.ray
def test_ray_resume_of_a_finished_run_changes_nothing(ray_instance, tmp_path) -> None:
    run = _run(_config_file(tmp_path, generations=1), tmp_path / "run")
    before = _member_files(run.root)
    assert main(["run", "--resume", str(run.root), "--quiet", "--no-report", "--executor", "ray"]) == 0
    assert _member_files(run.root) == before
