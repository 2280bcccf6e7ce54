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
    assert summary.completed[-1] == "final/agents" and summary.wall_seconds > 0
    path = write_run_report(root, replays=False)
    assert path == root / "report" / "report.md"
    assert (root / "report" / "tables" / "final_scores.csv").is_file()
    assert (summary.meta_solver, dict(summary.meta_params)) == ("hedge", {"gamma": 0.7, "eta": 2.0})
    assert "meta-solver hedge (gamma 0.7, eta 2.0)" in path.read_text(encoding="utf-8")


def test_the_report_names_a_role_that_trains_on_its_own_game_count(tmp_path) -> None:
    config = tmp_path / "toy.toml"
    text = build_toy_config("amspbh", generations=0, seed=4).to_toml()
    config.write_text(text.replace("evader_num_envs = 0", "evader_num_envs = 4"), encoding="utf-8")
    root = tmp_path / "run"
    assert main(["run", str(config), "--out", str(root), "--quiet", "--no-report"]) == 0
    summary = load_run_summary(root)
    assert summary.role_num_envs == {"evader": 4}
    report = write_run_report(root, replays=False).read_text(encoding="utf-8")
    assert "frames per oracle on 8 environments, the evader's on 4" in report


def test_a_folder_that_is_no_run_is_named(tmp_path) -> None:
    with pytest.raises(ConfigError, match="not a run directory"):
        load_run_summary(tmp_path)
    with pytest.raises(ConfigError, match="not a run directory"):
        write_run_report(tmp_path)
