"""A run report from an ``EmpiricalGame`` and a ``RunSummary``: no run directory, no member-name rules."""

from __future__ import annotations

import ast
from pathlib import Path

import pandas as pd
import pytest

import skyduel.reports
from skyduel.egta import EmpiricalGame
from skyduel.game import PURSUIT_EVASION
from skyduel.reports import RunMember, RunSummary, build_report

# Learned members named freely: the report must take generations from the member list, not from names.
PURSUERS = ("hawk", "falcon", "eagle")
EVADERS = ("sparrow", "finch", "wren")


def _game() -> EmpiricalGame:
    """Three learned generations per role, later ones winning, plus two handcrafted opponents."""
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for generation, name in enumerate(PURSUERS):
        game.add_member(name=name, role="pursuer", generation=generation)
    game.add_member(name="frpn", role="pursuer", kind="handcrafted")
    for generation, name in enumerate(EVADERS):
        game.add_member(name=name, role="evader", generation=generation)
    game.add_member(name="hover", role="evader", kind="handcrafted")
    for i, pursuer in enumerate(PURSUERS):
        for j, evader in enumerate(EVADERS):
            capture = 18 if i > j else (2 if i < j else 10)
            game.record(pursuer, evader, episodes=20, outcomes={"capture": capture, "escape": 20 - capture})
        game.record(pursuer, "hover", episodes=20, outcomes={"capture": 15, "evader_oob": 3, "escape": 2})
    for evader in EVADERS:
        game.record("frpn", evader, episodes=20, outcomes={"capture": 5, "escape": 15})
    return game


def _summary(**changes) -> RunSummary:
    members = tuple(RunMember(name, role, generation) for role, names in (("pursuer", PURSUERS),
                                                                        ("evader", EVADERS))
                    for generation, name in enumerate(names))
    mixtures = pd.DataFrame({"generation": [0, 1, 1], "role": "pursuer",
                             "opponent": ["hover", "hover", "sparrow"], "probability": [1.0, 0.5, 0.5],
                             "win_rate": float("nan"), "episodes": 0})
    handcrafted = (RunMember("frpn", "pursuer", 0, "handcrafted"),
                   RunMember("hover", "evader", 0, "handcrafted"))
    fields = {"name": "demo", "method": "amspbh", "seed": 3, "generations": 2,
              "members": (*members, *handcrafted), "mixtures": mixtures,
              "completed": ("gen00/pursuer/train", "final/evaluate"), "finished": True}
    return RunSummary(**{**fields, **changes})


def test_report_labels_generations_from_the_member_list(tmp_path: Path) -> None:
    path = build_report(_game(), _summary(), tmp_path / "report", replays=False)
    assert path == tmp_path / "report" / "report.md"
    markdown = path.read_text()
    assert markdown.startswith("# skyduel run report: amspbh, seed 3\n") and "PARTIAL" not in markdown
    matrix = pd.read_csv(tmp_path / "report" / "tables" / "generation_win_rates.csv", index_col=0)
    assert list(matrix.index) == ["Pre", "#1", "#2"] and list(matrix.columns) == ["Pre", "#1", "#2"]
    assert matrix.loc["#2", "Pre"] == pytest.approx(0.9)
    scores = pd.read_csv(tmp_path / "report" / "tables" / "final_scores.csv").set_index(["role", "opponent"])
    assert {"win_rate", "episodes", "low", "high"} <= set(scores.columns)
    assert scores.loc[("pursuer", "hover"), "win_rate"] == pytest.approx(0.9)  # capture + evader oob
    assert scores.loc[("evader", "frpn"), "win_rate"] == pytest.approx(0.75)
    assert scores.loc[("pursuer", "evader #2"), "win_rate"] == pytest.approx(0.5)
    assert (scores["low"] <= scores["win_rate"]).all() and (scores["win_rate"] <= scores["high"]).all()
    mixture = pd.read_csv(tmp_path / "report" / "tables" / "mixture_pursuer.csv", index_col=0)
    assert list(mixture.columns) == ["hover", "Pre"]
    assert "final pursuer #2 and evader #2" in markdown
    # tables that follow each other carry their caption in both formats
    assert "**Opponents of the pursuer training**" in markdown
    page = (tmp_path / "report" / "report.html").read_text()
    assert "<caption>Opponents of the pursuer training</caption>" in page


def test_unfinished_run_gets_a_partial_report(tmp_path: Path) -> None:
    summary = _summary(finished=False, completed=("gen00/pursuer/train",), resume_command="resume me")
    markdown = build_report(_game(), summary, tmp_path, replays=False).read_text()
    assert "(PARTIAL: run not finished)" in markdown.splitlines()[0]
    assert "1 steps are recorded (last: gen00/pursuer/train)" in markdown and "`resume me`" in markdown


def test_reports_package_knows_no_run_directory() -> None:
    # Layering: skyduel.reports sits below the runner, and the run directory's files are the runner's.
    folder = Path(skyduel.reports.__file__).parent
    for path in folder.glob("*.py"):
        source = path.read_text(encoding="utf-8")
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            assert not any(name.startswith(("skyduel.runner", "skyduel.replay")) for name in names), path
        for layout in ("config.toml", "progress.json", "mixtures.parquet", "outcomes.parquet", "member.json",
                       "train_log.csv", "rollouts.parquet"):
            assert layout not in source, f"{path.name} names the run file {layout}"
