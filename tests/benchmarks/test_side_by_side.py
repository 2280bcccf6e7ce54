"""benchmarks/side_by_side.py: the ratio of two runs' wall times and the check that they did the same work."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from tests.benchmarks import load_benchmark


def _run(folder: Path, wall: float, steps: dict[str, float], captures: int) -> Path:
    """A run directory with its progress and a two-row outcome table."""
    (folder / "game").mkdir(parents=True)
    (folder / "progress.json").write_text(json.dumps({"wall_seconds": wall, "times": steps}))
    pd.DataFrame({"pursuer": ["P-gen00", "frpn"], "evader": ["E-gen00", "E-gen00"],
                  "condition": ["evaluation"] * 2, "episodes": [10, 10], "capture": [captures, 3]}
                 ).to_parquet(folder / "game" / "outcomes.parquet")
    return folder


def test_ratio_and_same_outcomes(tmp_path: Path) -> None:
    steps = {"gen00/pursuer/train": 100.0, "gen00/evader/train": 80.0, "gen01/pursuer/train": 50.0,
             "gen01/evader/train": 60.0}
    old = _run(tmp_path / "old", 600.0, steps, captures=7)
    new = _run(tmp_path / "new", 450.0, {key: value / 2 for key, value in steps.items()}, captures=7)
    changed = _run(tmp_path / "changed", 300.0, steps, captures=6)
    table = load_benchmark("side_by_side").side_by_side([old, old], [new, changed])
    assert table["ratio"].tolist() == pytest.approx([0.75, 0.5])
    assert table["same outcomes"].tolist() == [True, False]
    assert table.loc[0, "old gen0_s"] == 100.0 and table.loc[0, "new gen1_s"] == 30.0


def test_unequal_pairs_are_refused(tmp_path: Path) -> None:
    run = _run(tmp_path / "run", 1.0, {}, captures=1)
    with pytest.raises(SystemExit, match="as many --old runs as --new runs"):
        load_benchmark("side_by_side").side_by_side([run], [run, run])
