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
from _common import evaluation_win_rates, markdown_table

from skyduel.runner import load_run_config

EVADERS = ("hover", "circle", "lemniscate", "apf")
SETTINGS = ("num_envs", "desired_kl", "rollout_steps", "num_mini_batches", "learning_rate", "init_std",
            "entropy_coef", "gamma")


def run_row(folder: Path) -> dict[str, object] | None:
    """Settings, final-evaluation win rates and step times of one finished pretraining-only run (None: not
    a finished run)."""
    progress, config_path = folder / "progress.json", folder / "config.toml"
    if not progress.is_file() or not config_path.is_file():
        return None
    times = json.loads(progress.read_text())["times"]
    if "final/evaluate" not in times:
        return None
    config = load_run_config(config_path)
    row: dict[str, object] = {"run": folder.name, "seed": config.seed}
    row.update({name: getattr(config.ppo, name) for name in SETTINGS})
    rates = evaluation_win_rates(folder)
    for name in EVADERS:
        row[f"P vs {name}"] = float(rates.loc["P-gen00", name])
    row["E vs frpn"] = 1.0 - float(rates.loc["frpn", "E-gen00"])
    row["P train min"] = times["gen00/pursuer/train"] / 60.0
    row["E train min"] = times["gen00/evader/train"] / 60.0
    row["frames"] = config.pretrain_frames
    return row


def table(runs: Path, group: list[str]) -> pd.DataFrame:
    """One row per finished run under ``runs``; with ``group``, min and mean rows per setting."""
    rows = [row for folder in sorted(runs.iterdir()) if (row := run_row(folder)) is not None]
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


def main() -> int:
    """Print and write the sweep's table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, help="the sweep's output folder (one run directory per point)")
    parser.add_argument("--group", nargs="*", default=[], help="settings to group seeds by (min, mean)")
    args = parser.parse_args()
    frame = table(args.runs, args.group)
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    settings = [name for name in SETTINGS if name in frame.columns]  # print as given, not as 2-decimal rates
    text = markdown_table(frame.astype({name: str for name in [*settings, "frames"] if name in frame}),
                          index=False)
    (args.runs / "sweep_table.md").write_text(f"Machine: {machine}\n\n{text}\n")
    frame.to_csv(args.runs / "sweep_table.csv", index=False)
    print(f"Machine: {machine}")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
