"""The quick default on several seeds: run ``skyduel run --seed S`` for each seed, then print per seed and the
minimum and mean over seeds what the learning goals are judged on.

    python papers/amspbh/scripts/quick_seeds.py OUT [--seeds 0 1 2] [--config FILE] [--table-only]

Columns (final evaluation: evaluation spawn, nominal dynamics, deterministic actors; pursuer win = capture
or evader out of bounds, the paper's rule): the final pursuer against hover, circle, lemniscate and APF
evaders, the final evader against FRPN (evader win rate), the triangularity index of the learned
generation-by-generation matrix, the lowest win rate of any learned pursuer generation against the
pretrained evader, the FRPN pursuer against the same evaders for reference, and the run's wall time.
Writes ``OUT/quick_seeds.csv`` and ``OUT/quick_seeds.md``; a run folder that exists is read, not re-run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
from _common import evaluation_win_rates, write_machine_table

from skyduel.meta_solvers import triangularity_index
from skyduel.runner import load_run_config

EVADERS = ("hover", "circle", "lemniscate", "apf")
GOALS = {"P vs hover": 0.98, "P vs circle": 0.95, "P vs lemniscate": 0.90, "P vs apf": 0.80,
         "E vs frpn": 0.80, "triangularity": 0.9, "learned P vs E-gen00 (min)": 0.9}


def run_seed(out: Path, seed: int, config: str | None) -> None:
    """Run the quick default (or ``config``) for ``seed`` into ``out/quick-s<seed>`` unless it is there."""
    folder = out / f"quick-s{seed}"
    if (folder / "progress.json").is_file():
        return
    command = [sys.executable, "-m", "skyduel.cli", "run", "--seed", str(seed), "--out", str(folder),
               "--quiet"]
    if config:
        command.insert(4, config)
    env = {**os.environ, "OMP_WAIT_POLICY": "PASSIVE", "OMP_NUM_THREADS": "1"}
    subprocess.run(command, check=True, env=env)


def seed_row(folder: Path) -> dict[str, float]:
    """The goal metrics of one finished run directory."""
    rates = evaluation_win_rates(folder)
    generations = load_run_config(folder / "config.toml").generations
    pursuers = [f"P-gen{g:02d}" for g in range(generations + 1)]
    evaders = [f"E-gen{g:02d}" for g in range(generations + 1)]
    final_p, final_e = pursuers[-1], evaders[-1]
    row: dict[str, float] = {f"P vs {name}": rates.loc[final_p, name] for name in EVADERS}
    row["E vs frpn"] = 1.0 - rates.loc["frpn", final_e]
    row["triangularity"] = triangularity_index(rates.loc[pursuers, evaders].to_numpy())
    row["learned P vs E-gen00 (min)"] = float(rates.loc[pursuers[1:], evaders[0]].min())
    for name in EVADERS:
        row[f"FRPN vs {name}"] = rates.loc["frpn", name]
    progress = json.loads((folder / "progress.json").read_text())
    row["wall min"] = float(progress.get("wall_seconds") or sum(progress["times"].values())) / 60.0
    return row


def table(out: Path, seeds: list[int]) -> pd.DataFrame:
    """Per-seed rows plus min and mean rows."""
    rows = {f"seed {seed}": seed_row(out / f"quick-s{seed}") for seed in seeds}
    frame = pd.DataFrame(rows).T
    frame.loc["min"] = frame.min()
    frame.loc["mean"] = frame.iloc[: len(seeds)].mean()
    frame.loc["goal"] = pd.Series(GOALS)
    return frame


def main() -> int:
    """Run the seeds and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="folder holding one run directory per seed")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--config", help="run config TOML (default: the embedded quick default)")
    parser.add_argument("--table-only", action="store_true", help="read existing runs, start none")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if not args.table_only:
        for seed in args.seeds:
            run_seed(out, seed, args.config)
    frame = table(out, args.seeds)
    frame.to_csv(out / "quick_seeds.csv")
    write_machine_table(frame, out / "quick_seeds.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
