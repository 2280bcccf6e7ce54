"""The bfloat16 screen's table and decision: the float32 baseline arm against the bfloat16 arm.

    python papers/amspbh/scripts/precision_screen.py BASE ARM [--seeds 0 1 2] [--out FILE.csv]

BASE and ARM are folders of finished runs named ``quick-s<seed>`` (``ppo.update_precision`` "float32" and
"bfloat16"). Per run: the retention screen's quality columns (``retention_screen.arm_table``: the
goal-table columns, each generation against the handcrafted opponents, the newest-opponent rate, the
mixture gains) and the seconds of the run's train steps (``progress.json``: every ``genGG/<role>/train``
step summed).

Then the rule of ``papers/amspbh/results/bf16-screen/plan.md`` (written before any run):
P vs hover / circle / lemniscate minimum >= min(goal, baseline minimum) - 0.02 (goals 0.98 / 0.95 / 0.90);
E vs FRPN mean >= the baseline's - 0.05 and minimum >= min(0.80, baseline minimum) - 0.05; forgetting
margin mean and newest-opponent mean >= the baseline's - 0.05; each seed's train seconds <= 0.85 of the
baseline's (the plan's paired profile is the other half of its speed condition, run apart).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd
from retention_screen import arm_table as quality_table

POOL_GOALS = {"P vs hover": 0.98, "P vs circle": 0.95, "P vs lemniscate": 0.90}
EVADER_GOAL = 0.80
SPEED_LIMIT = 0.85


def train_seconds(folder: Path) -> float:
    """Seconds of the run's train steps (both roles, every generation), from ``progress.json``."""
    times = json.loads((folder / "progress.json").read_text(encoding="utf-8"))["times"]
    return float(sum(seconds for step, seconds in times.items() if step.endswith("/train")))


def arm_table(folder: Path, seeds: list[int]) -> pd.DataFrame:
    """The retention screen's table (one row per seed, then min and mean) with the train seconds beside."""
    table = quality_table(folder, seeds)
    seconds = pd.Series([train_seconds(folder / f"quick-s{seed}") for seed in seeds])
    table["train seconds"] = [*seconds, seconds.min(), seconds.mean()]
    return table


def rule(base: pd.DataFrame, arm: pd.DataFrame) -> dict[str, bool]:
    """Each condition of the written rule for ``arm`` against ``base`` (tables from ``arm_table``)."""
    seeds = [row for row in base.index if row.startswith("seed ")]
    checks = {
        "P vs hover/circle/lemniscate min >= min(goal, base min) - 0.02": all(
            arm.loc["min", column] >= min(goal, base.loc["min", column]) - 0.02
            for column, goal in POOL_GOALS.items()),
        "E vs FRPN mean >= base - 0.05, min >= min(0.80, base min) - 0.05": (
            arm.loc["mean", "E vs frpn"] >= base.loc["mean", "E vs frpn"] - 0.05
            and arm.loc["min", "E vs frpn"] >= min(EVADER_GOAL, base.loc["min", "E vs frpn"]) - 0.05),
        "forgetting margin mean >= base - 0.05": (
            arm.loc["mean", "forgetting margin"] >= base.loc["mean", "forgetting margin"] - 0.05),
        "newest-opponent mean >= base - 0.05": (
            arm.loc["mean", "newest-opponent mean"] >= base.loc["mean", "newest-opponent mean"] - 0.05),
        f"train seconds <= {SPEED_LIMIT} x base on every seed": all(
            arm.loc[seed, "train seconds"] <= SPEED_LIMIT * base.loc[seed, "train seconds"]
            for seed in seeds),
    }
    return {name: bool(value) for name, value in checks.items()}


def main() -> int:
    """Print both tables, the speed ratios and the rule's verdict; write both tables to ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", type=Path, help="the float32 arm's folder (quick-s<seed> runs)")
    parser.add_argument("arm", type=Path, help="the bfloat16 arm's folder")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", type=Path, help="CSV of both tables")
    args = parser.parse_args()
    base, arm = arm_table(args.base, args.seeds), arm_table(args.arm, args.seeds)
    for name, table in ((f"{args.base.name} (baseline)", base), (args.arm.name, arm)):
        print(f"== {name}\n{table.round(2).to_string()}\n")
    seeds = [f"seed {seed}" for seed in args.seeds]
    ratios = arm.loc[seeds, "train seconds"] / base.loc[seeds, "train seconds"]
    print("train seconds, arm / base: " + ", ".join(f"{row} {value:.2f}" for row, value in ratios.items())
          + f"; mean of the seeds' ratios {ratios.mean():.2f}")
    verdict = rule(base, arm)
    for name, ok in verdict.items():
        print(f"  {'pass' if ok else 'FAIL'}  {name}")
    print(f"  -> {'passes' if all(verdict.values()) else 'does not pass'} the rule")
    if args.out is not None:
        pd.concat({args.base.name: base, args.arm.name: arm}, names=["arm", "row"]).round(4).to_csv(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
