"""The report's NashConv-by-generation section (skyduel.reports.convergence) from a hand-built game."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from skyduel.reports import build_report
from skyduel.reports.convergence import run_populations
from tests.reports.test_run_report import _game, _summary


def test_the_report_writes_the_nash_conv_table(tmp_path: Path) -> None:
    """The NashConv section over the final populations: one row per generation, 0 for the Nash of every
    member (the last row) and a positive value earlier (the later generations win)."""
    folder = tmp_path / "report"
    markdown = build_report(_game(), _summary(), folder, replays=False).read_text()
    assert "## NashConv by generation" in markdown
    table = pd.read_csv(folder / "tables" / "nash_conv.csv", index_col=0)
    assert list(table.index) == [0, 1, 2]
    assert table.loc[2, "restricted_nash_vs_final"] == pytest.approx(0.0, abs=1e-7)
    assert table.loc[0, "restricted_nash_vs_final"] > 0.5
    assert list(table["evader_members"]) == [2, 3, 4]  # hover (a pursuer mixture's opponent) in every row


def test_without_agents_the_populations_are_the_learned_members_and_the_mixtures_handcrafted_ones() -> None:
    """A run from before agents: every learned member, and hover (a pursuer mixture's opponent); frpn,
    played only for evaluation here, stays out."""
    populations = run_populations(_summary())
    assert populations == {"pursuer": ["hawk", "falcon", "eagle"],
                           "evader": ["hover", "sparrow", "finch", "wren"]}
