"""The retention screen's table and decision: baseline arm against each retention arm on the same seeds.

    python papers/amspbh/scripts/retention_screen.py BASE ARM [ARM ...] [--seeds 0 1 2] [--out FILE.csv]

Each of BASE and ARM is a folder of finished runs named ``quick-s<seed>`` (``ppo.retention_coef`` = 0 for
BASE). Per run it reads the final evaluation (evaluation spawn, 256 games per matchup here) and reports:

- the goal-table columns the rule reads (``goal_table.seed_cells``): the forgetting margin, the deployable
  evader against FRPN and the deployable pursuer against hover, circle and lemniscate;
- each generation's evader against FRPN (escape rate) and pursuer against the trajectory evaders (capture
  rate), which show where forgetting happens;
- the newest-opponent rate: the last generation's members against the opponent each was newest against
  (pursuer ``P-gen<G>`` vs ``E-gen<G-1>``, evader ``E-gen<G>`` vs ``P-gen<G-1>``), mean over the two
  roles: does retention keep a new member from learning its new opponent?
- the mixture gain (no rule): the last generation's member against its own training mixture minus its
  predecessor's rate against the same mixture, both on the final evaluation's games. The newest opponent
  differs between arms (it trained under the same arm's setting), the mixture gain compares like with like.

Then the rule of ``papers/amspbh/results/retention-screen/plan.md`` (written before any run), arm by arm:
forgetting-margin minimum up by >= 0.05 with its mean not lower; E vs FRPN minimum and mean >= the
baseline's - 0.02; P vs hover, circle and lemniscate minimum >= the baseline's - 0.02; newest-opponent
mean >= the baseline's - 0.05.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd
from _common import evaluation_win_rates
from goal_table import seed_cells

from skyduel.runner import load_run_config

RULE_COLUMNS = ("forgetting margin", "E vs frpn", "P vs hover", "P vs circle", "P vs lemniscate")


def run_row(folder: Path) -> dict[str, float]:
    """The screen's numbers of one finished run directory."""
    config = load_run_config(folder / "config.toml")
    rates = evaluation_win_rates(folder)
    cells = seed_cells(folder)
    row = {name: cells[name][0] for name in RULE_COLUMNS if name in cells}
    last = config.generations
    for generation in range(last + 1):
        row[f"E-gen{generation:02d} vs frpn"] = 1.0 - float(rates.loc["frpn", f"E-gen{generation:02d}"])
        row[f"P-gen{generation:02d} vs trajectories"] = float(rates.loc[f"P-gen{generation:02d}",
                                                                        "trajectories"])
    pursuer_newest = float(rates.loc[f"P-gen{last:02d}", f"E-gen{last - 1:02d}"])
    evader_newest = 1.0 - float(rates.loc[f"P-gen{last - 1:02d}", f"E-gen{last:02d}"])
    row["P newest"], row["E newest"] = pursuer_newest, evader_newest
    row["newest-opponent mean"] = (pursuer_newest + evader_newest) / 2.0
    for role, prefix in (("pursuer", "P"), ("evader", "E")):
        row[f"{prefix} mixture gain"] = mixture_gain(folder, rates, role, last)
    return row


def mixture_gain(folder: Path, rates: pd.DataFrame, role: str, generation: int) -> float:
    """How much better the generation's member answers its own training mixture than its predecessor
    does, on the final evaluation's games (the mixture and weights of its ``member.json``)."""
    prefix = "P" if role == "pursuer" else "E"
    member = f"{prefix}-gen{generation:02d}"
    record = json.loads((folder / "members" / role / member / "member.json").read_text(encoding="utf-8"))
    weights = dict(zip(record["opponents"], record["probabilities"], strict=True))

    def answer(name: str) -> float:
        if role == "pursuer":
            return sum(p * float(rates.loc[name, opponent]) for opponent, p in weights.items())
        return sum(p * (1.0 - float(rates.loc[opponent, name])) for opponent, p in weights.items())

    return answer(member) - answer(f"{prefix}-gen{generation - 1:02d}")


def arm_table(folder: Path, seeds: list[int]) -> pd.DataFrame:
    """One row per seed, then min and mean."""
    table = pd.DataFrame({f"seed {seed}": run_row(folder / f"quick-s{seed}") for seed in seeds}).T
    table.loc["min"] = table.iloc[:len(seeds)].min()
    table.loc["mean"] = table.iloc[:len(seeds)].mean()
    return table


def rule(base: pd.DataFrame, arm: pd.DataFrame) -> dict[str, bool]:
    """Each condition of the written rule for ``arm`` against ``base`` (tables from ``arm_table``)."""
    checks = {
        "forgetting min +0.05, mean not lower": (
            arm.loc["min", "forgetting margin"] >= base.loc["min", "forgetting margin"] + 0.05
            and arm.loc["mean", "forgetting margin"] >= base.loc["mean", "forgetting margin"]),
        "E vs FRPN min and mean >= base - 0.02": all(
            arm.loc[row, "E vs frpn"] >= base.loc[row, "E vs frpn"] - 0.02 for row in ("min", "mean")),
        "P vs hover/circle/lemniscate min >= base - 0.02": all(
            arm.loc["min", column] >= base.loc["min", column] - 0.02
            for column in ("P vs hover", "P vs circle", "P vs lemniscate")),
        "newest-opponent mean >= base - 0.05": (
            arm.loc["mean", "newest-opponent mean"] >= base.loc["mean", "newest-opponent mean"] - 0.05),
    }
    return {name: bool(value) for name, value in checks.items()}


def main() -> int:
    """Print each arm's table and the rule's verdict; write every table to ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", type=Path, help="the baseline arm's folder (quick-s<seed> runs)")
    parser.add_argument("arms", type=Path, nargs="+", help="retention arms' folders")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", type=Path, help="CSV of every arm's table")
    args = parser.parse_args()
    base = arm_table(args.base, args.seeds)
    tables = {args.base.name: base}
    print(f"== {args.base.name} (baseline)\n{base.round(2).to_string()}\n")
    for folder in args.arms:
        arm = arm_table(folder, args.seeds)
        tables[folder.name] = arm
        print(f"== {folder.name}\n{arm.round(2).to_string()}")
        verdict = rule(base, arm)
        for name, ok in verdict.items():
            print(f"  {'pass' if ok else 'FAIL'}  {name}")
        print(f"  -> {'passes' if all(verdict.values()) else 'does not pass'} the rule\n")
    if args.out is not None:
        pd.concat(tables, names=["arm", "row"]).round(4).to_csv(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
