"""The table of a learning-test sweep (``papers/amspbh/sweeps/sample_efficiency.toml``): one row per run.

    python papers/amspbh/scripts/sweep_table.py RUNS [--group KEY ...]

Columns: the swept values read from each run's ``config.toml`` (``num_envs``, ``ppo.*``, seed), the
pretrained pursuer's final-evaluation win rate against hover, circle, lemniscate and APF evaders, the
pretrained evader's win rate against FRPN (evaluation spawn, nominal dynamics, deterministic actors), and
the wall time of each role's training step (``gen00/<role>/train``, checkpoint selection included).
``--group`` adds min and mean rows over the seeds of each setting. Writes ``RUNS/sweep_table.csv`` and
``RUNS/sweep_table.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path

import pandas as pd

from skyduel.runner import load_run_config
from skyduel.runner.store import pursuer_win_rate

EVADERS = ("hover", "circle", "lemniscate", "apf")
SETTINGS = ("num_envs", "desired_kl", "rollout_steps", "num_mini_batches", "learning_rate", "init_std",
            "entropy_coef", "gamma")


def run_row(folder: Path) -> dict[str, object]:
    """Settings, final-evaluation win rates and step times of one finished pretraining-only run."""
    config = load_run_config(folder / "config.toml")
    row: dict[str, object] = {"run": folder.name, "seed": config.seed}
    row.update({name: str(getattr(config.ppo, name)) for name in SETTINGS})  # settings print as given
    frame = pd.read_parquet(folder / "game" / "outcomes.parquet")
    frame = frame[frame["condition"] == "evaluation"]
    rates = frame.assign(win=pursuer_win_rate(frame)).pivot(index="pursuer", columns="evader", values="win")
    for name in EVADERS:
        row[f"P vs {name}"] = float(rates.loc["P-gen00", name])
    row["E vs frpn"] = 1.0 - float(rates.loc["frpn", "E-gen00"])
    times = json.loads((folder / "progress.json").read_text())["times"]
    row["P train min"] = times["gen00/pursuer/train"] / 60.0
    row["E train min"] = times["gen00/evader/train"] / 60.0
    row["frames"] = str(config.pretrain_frames)
    return row


def table(runs: Path, group: list[str]) -> pd.DataFrame:
    """One row per finished run under ``runs``; with ``group``, min and mean rows per setting."""
    rows = [run_row(folder) for folder in sorted(runs.iterdir())
            if (folder / "progress.json").is_file() and (folder / "config.toml").is_file()
            and "final/evaluate" in json.loads((folder / "progress.json").read_text()).get("times", {})]
    if not rows:
        raise SystemExit(f"{runs}: no finished run directories")
    frame = pd.DataFrame(rows)
    varying = [name for name in SETTINGS if frame[name].nunique() > 1]
    frame = frame.drop(columns=[name for name in SETTINGS if name not in varying])
    if group:
        metrics = [column for column in frame.columns if column.startswith(("P ", "E "))]
        grouped = frame.groupby(group)[metrics]
        summary = pd.concat({"min": grouped.min(), "mean": grouped.mean()}, names=["over seeds"])
        return summary.reset_index()
    return frame.sort_values([*varying, "seed"]).reset_index(drop=True)


def markdown(frame: pd.DataFrame) -> str:
    """A markdown table of ``frame``: floats with two decimals, other values as text."""
    def cell(value: object) -> str:
        return f"{value:.2f}" if isinstance(value, float) else str(value)

    lines = ["| " + " | ".join(map(str, frame.columns)) + " |", "|---" * len(frame.columns) + "|"]
    lines += ["| " + " | ".join(cell(value) for value in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join(lines)


def main() -> int:
    """Print and write the sweep's table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, help="the sweep's output folder (one run directory per point)")
    parser.add_argument("--group", nargs="*", default=[], help="settings to group seeds by (min, mean)")
    args = parser.parse_args()
    frame = table(args.runs, args.group)
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    text = markdown(frame)
    (args.runs / "sweep_table.md").write_text(f"Machine: {machine}\n\n{text}\n")
    frame.to_csv(args.runs / "sweep_table.csv", index=False)
    print(f"Machine: {machine}")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
