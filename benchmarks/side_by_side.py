"""Wall times of the same runs made by two commits, side by side, and whether they came out the same.

    python benchmarks/side_by_side.py --old OLD_RUN... --new NEW_RUN... [--out FILE.csv]

Pairs the i-th ``--old`` run directory with the i-th ``--new`` one (same config and seed, made by an old
and a new commit on one machine, one run at a time) and prints per pair: each run's wall time
(``progress.json`` ``wall_seconds``), each generation's train step (the slower role's, as the roles train
at once), the ratio new / old, and whether the two runs' outcome tables (``game/outcomes.parquet``: every
matchup's counts, training and final evaluation) are equal. Equal tables mean the new commit did the same
work, so the ratio is the speed-up alone. How the runs of ``papers/amspbh/results/speed-side-by-side`` were
made: that folder's ``plan.md`` and ``chain.sh``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

OUTCOME_KEY = ["pursuer", "evader", "condition"]


def run_times(run: Path) -> dict[str, float]:
    """Wall minutes and each generation's train step in seconds (the slower role) of one run directory."""
    progress = json.loads((run / "progress.json").read_text(encoding="utf-8"))
    times = progress["times"]
    row = {"wall_min": progress["wall_seconds"] / 60.0}
    generation = 0
    while f"gen{generation:02d}/pursuer/train" in times:
        row[f"gen{generation}_s"] = max(times.get(f"gen{generation:02d}/{role}/train", 0.0)
                                        for role in ("pursuer", "evader"))
        generation += 1
    return row


def same_outcomes(old: Path, new: Path) -> bool:
    """True when the two runs' outcome tables hold the same rows (order aside)."""
    frames = [pd.read_parquet(run / "game" / "outcomes.parquet") for run in (old, new)]
    frames = [frame.sort_values(OUTCOME_KEY).reset_index(drop=True) for frame in frames]
    return frames[0].equals(frames[1])


def side_by_side(old_runs: list[Path], new_runs: list[Path]) -> pd.DataFrame:
    """One row per pair: the old and new times, the wall-time ratio new / old and the outcome check."""
    if len(old_runs) != len(new_runs):
        raise SystemExit(f"give as many --old runs as --new runs ({len(old_runs)} vs {len(new_runs)})")
    rows = []
    for old, new in zip(old_runs, new_runs, strict=True):
        for run in (old, new):
            if not (run / "progress.json").is_file():
                raise SystemExit(f"{run} is not a run directory (no progress.json)")
        before, after = run_times(old), run_times(new)
        row = {"old": old.name, "new": new.name}
        row.update({f"old {key}": value for key, value in before.items()})
        row.update({f"new {key}": value for key, value in after.items()})
        row["ratio"] = after["wall_min"] / before["wall_min"]
        row["same outcomes"] = same_outcomes(old, new)
        rows.append(row)
    return pd.DataFrame(rows)


def main() -> None:
    """Print the table (and write it with ``--out``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", nargs="+", type=Path, required=True,
                        help="run directories of the old commit")
    parser.add_argument("--new", nargs="+", type=Path, required=True, help="the same runs by the new commit")
    parser.add_argument("--out", type=Path, help="also write the table as CSV")
    args = parser.parse_args()
    table = side_by_side(args.old, args.new)
    print(table.round(3).to_string(index=False))
    ratio = table["ratio"]
    print(f"ratio new / old: min {ratio.min():.3f}, mean {ratio.mean():.3f}, max {ratio.max():.3f}; "
          f"same outcomes in {int(table['same outcomes'].sum())} of {len(table)} pairs")
    if args.out:
        table.round(4).to_csv(args.out, index=False)


if __name__ == "__main__":
    main()
