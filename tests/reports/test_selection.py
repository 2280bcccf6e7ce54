"""The report's checkpoint-selection section: per-opponent checkpoint scores, their spread, the loader."""

from __future__ import annotations

from pathlib import Path

import pytest
from matplotlib.figure import Figure

from skyduel.reports import RunMember
from skyduel.reports.run import RunSummary
from skyduel.reports.selection import selection_frame, selection_items, selection_spread


def _record(kept: int, scores: list[dict[str, float]]) -> dict:
    """A selection record with checkpoints 1M frames apart; ``kept`` indexes the kept checkpoint."""
    candidates = [{"frames": (k + 1) * 1_000_000, "win_rate": sum(s.values()) / len(s),
                   "worst_win_rate": min(s.values()), "opponents": s} for k, s in enumerate(scores)]
    return {"frames": candidates[kept]["frames"], "rule": "mixture_then_worst", "candidates": candidates}


MEMBERS = (RunMember("E-gen01", "evader", 1), RunMember("P-gen01", "pursuer", 1),
           RunMember("frpn", "pursuer", 0, "handcrafted"))
RECORDS = {
    # lost frpn while it learned P-gen00: 0.9 at first, 0.2 when kept
    "E-gen01": _record(2, [{"frpn": 0.9, "P-gen00": 0.3}, {"frpn": 0.3, "P-gen00": 0.5},
                           {"frpn": 0.2, "P-gen00": 0.8}]),
    # the plain mixture rule keeps no per-opponent scores: no rows
    "P-gen01": {"frames": 1_000_000, "candidates": [{"frames": 1_000_000, "win_rate": 0.7}]},
}


def test_frame_has_one_row_per_checkpoint_and_opponent() -> None:
    frame = selection_frame(RECORDS, MEMBERS)
    assert len(frame) == 6 and set(frame["member"]) == {"E-gen01"}
    kept = frame[frame["kept"]]
    assert list(kept["checkpoint"].unique()) == [2] and kept["frames"].iloc[0] == 3_000_000
    assert frame.loc[(frame["checkpoint"] == 0) & (frame["opponent"] == "frpn"), "win_rate"].item() == 0.9


def test_an_opponent_without_games_at_a_checkpoint_gives_no_row() -> None:
    record = _record(0, [{"frpn": 0.5, "P-gen00": float("nan")}, {"frpn": 0.6, "P-gen00": 0.4}])
    frame = selection_frame({"E-gen01": record}, MEMBERS)
    assert len(frame) == 3 and frame["win_rate"].notna().all()


def test_spread_gives_first_kept_range_and_largest_step() -> None:
    spread = selection_spread(selection_frame(RECORDS, MEMBERS))
    frpn = spread.loc[("E-gen01", "frpn")]
    assert frpn["first"] == 0.9 and frpn["kept"] == 0.2 and frpn["min"] == 0.2 and frpn["max"] == 0.9
    assert frpn["largest step"] == pytest.approx(0.6)
    assert spread.loc[("E-gen01", "P-gen00"), "largest step"] == pytest.approx(0.3)


def test_items_name_the_widest_range_and_draw_one_panel_per_member() -> None:
    records = {**RECORDS, "P-gen01": _record(0, [{"trajectories": 1.0}, {"trajectories": 0.95}])}
    text, (name, figure), table = selection_items(records, MEMBERS)
    assert "consecutive checkpoints: E-gen01 against frpn, 0.60 (its checkpoints range over 0.20-0.90)" \
        in text
    assert "first checkpoint to the kept one: E-gen01 against frpn, 0.90 -> 0.20" in text
    assert name == "checkpoint_selection" and isinstance(figure, Figure)
    assert len([ax for ax in figure.axes if ax.get_visible()]) == 2
    assert table.attrs["name"] == "selection_spread" and len(table) == 3


def test_no_per_opponent_scores_means_no_section() -> None:
    assert selection_items({"P-gen01": RECORDS["P-gen01"]}, MEMBERS) == []
    assert selection_items({}, MEMBERS) == []


def test_one_scored_checkpoint_gives_no_step() -> None:
    text = selection_items({"E-gen01": _record(0, [{"frpn": 0.5}])}, MEMBERS)[0]
    assert "Largest step" not in text and "No member's kept checkpoint does worse" in text


def test_a_member_that_kept_every_opponent_is_said_to() -> None:
    records = {"E-gen01": _record(1, [{"frpn": 0.5}, {"frpn": 0.9}])}
    text = selection_items(records, MEMBERS)[0]
    assert "No member's kept checkpoint does worse against an opponent than its first did." in text


def test_report_shows_the_section_when_the_summary_has_records(tmp_path: Path) -> None:
    from tests.reports.test_run_report import _game, _summary

    members = _summary().members
    name = next(member.name for member in members if member.role == "evader" and member.generation == 1)
    summary: RunSummary = _summary(selections={name: RECORDS["E-gen01"]})
    from skyduel.reports import build_report

    markdown = build_report(_game(), summary, tmp_path / "report", replays=False).read_text()
    assert "## Checkpoint selection" in markdown
    assert (tmp_path / "report" / "figures" / "checkpoint_selection.png").is_file()
    assert (tmp_path / "report" / "tables" / "selection_spread.csv").is_file()
    plain = build_report(_game(), _summary(), tmp_path / "plain", replays=False).read_text()
    assert "Checkpoint selection" not in plain


def test_loader_reads_records_from_checkpoints_and_skips_members_without_one(tmp_path: Path) -> None:
    from skyduel.oracles.ppo import PPOConfig
    from skyduel.oracles.ppo.algorithm import PPO
    from skyduel.oracles.ppo.checkpoint import save_agent
    from skyduel.runner.summary import load_selection_records

    agent = PPO(24, 4, PPOConfig(actor_hidden=(8,), critic_hidden=(8,)))
    with_record, without_record = tmp_path / "E-gen01", tmp_path / "E-gen02"
    for folder in (with_record, without_record):
        folder.mkdir()
    save_agent(with_record / "policy.pt", agent, "evader", metadata={"selection": RECORDS["E-gen01"]})
    save_agent(without_record / "policy.pt", agent, "evader")
    members = (RunMember("E-gen01", "evader", 1, folder=with_record),
               RunMember("E-gen02", "evader", 2, folder=without_record),
               RunMember("E-gen03", "evader", 3, folder=tmp_path / "missing"), MEMBERS[2])
    records = load_selection_records(members)
    assert list(records) == ["E-gen01"] and records["E-gen01"]["frames"] == 3_000_000
