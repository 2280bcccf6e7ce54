"""``load_run_summary``: a run directory read into the report's ``RunSummary`` and ``EmpiricalGame``."""

from __future__ import annotations

import pytest

from skyduel.cli import main
from skyduel.errors import ConfigError
from skyduel.runner.summary import load_evaluation_game, load_run_summary, write_run_report
from tests.runner.conftest import build_toy_config


def test_summary_of_a_toy_run(tmp_path) -> None:
    config = tmp_path / "toy.toml"
    config.write_text(build_toy_config("amspbh", generations=2, seed=4).to_toml())
    root = tmp_path / "run"
    assert main(["run", str(config), "--out", str(root), "--quiet", "--no-report"]) == 0
    game = load_evaluation_game(root)
    summary = load_run_summary(root, game)
    assert (summary.method, summary.seed, summary.generations, summary.finished) == ("amspbh", 4, 2, True)
    learned = {(m.role, m.generation) for m in summary.members if m.learned}
    assert learned == {(role, g) for role in ("pursuer", "evader") for g in range(3)}
    assert all(m.folder is not None and (m.folder / "member.json").is_file() for m in summary.members
               if m.learned)
    handcrafted = {m.name for m in summary.members if not m.learned}
    assert handcrafted and handcrafted <= set(game.names("pursuer")) | set(game.names("evader"))
    assert summary.final_member("evader").generation == 2
    assert set(summary.mixtures["role"]) == {"pursuer", "evader"}
    assert set(summary.training_logs["generation"]) == {0, 1, 2}
    assert summary.completed[-1] == "final/evaluate" and summary.wall_seconds > 0
    path = write_run_report(root, replays=False)
    assert path == root / "report" / "report.md"
    assert (root / "report" / "tables" / "final_scores.csv").is_file()


def test_a_folder_that_is_no_run_is_named(tmp_path) -> None:
    with pytest.raises(ConfigError, match="not a run directory"):
        load_run_summary(tmp_path)
    with pytest.raises(ConfigError, match="not a run directory"):
        write_run_report(tmp_path)
