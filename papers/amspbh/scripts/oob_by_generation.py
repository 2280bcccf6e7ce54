"""Each member's win rate and own flights out of the arena against the final evaluation's opponents.

Usage::

    python papers/amspbh/scripts/oob_by_generation.py RUN [--role pursuer|evader] [--opponents A B ...]

Reads ``RUN/game/outcomes.parquet`` (the run's final evaluation, evaluation condition) and prints two
tables, one row per member of ``--role`` (default pursuer) and the handcrafted reference of that role:
its win rate against each handcrafted, unseen or held-out opponent, and the share of those games that
ended with its own flight out of the arena. Shows whether a lineage's flights out grow generation by
generation while its games against the population are won.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from _common import read_outcomes

from skyduel.errors import ConfigError
from skyduel.game.outcome import OUTCOME_NAMES, OWN_OUT_OF_BOUNDS, WINNING_OUTCOMES
from skyduel.policy import Role

LEARNED_PREFIX = {Role.PURSUER: "P-gen", Role.EVADER: "E-gen"}


def member_tables(outcomes: pd.DataFrame, role: Role,
                  opponents: list[str] | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(win rate, own flights out share) per member of ``role`` (rows) and opponent (columns)."""
    other = "evader" if role is Role.PURSUER else "pursuer"
    frame = outcomes[outcomes["condition"] == "evaluation"]
    if opponents is None:
        learned = tuple(LEARNED_PREFIX.values())
        opponents = sorted({name for name in frame[other].astype(str) if not name.startswith(learned)})
    frame = frame[frame[other].isin(opponents)]
    wins = sum(frame[OUTCOME_NAMES[int(code)]] for code in WINNING_OUTCOMES[role])
    own = frame[OUTCOME_NAMES[int(OWN_OUT_OF_BOUNDS[role])]]
    frame = frame.assign(win_rate=wins / frame["episodes"], own_out=own / frame["episodes"])
    rates = frame.pivot_table(index=role.value, columns=other, values="win_rate")
    exits = frame.pivot_table(index=role.value, columns=other, values="own_out")
    return rates[opponents], exits[opponents]


def main() -> int:
    """Print the two tables of one run."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--role", choices=("pursuer", "evader"), default="pursuer")
    parser.add_argument("--opponents", nargs="+", help="default: every handcrafted opponent played")
    args = parser.parse_args()
    try:
        outcomes = read_outcomes(args.run)
    except ConfigError as error:
        parser.error(str(error))
    rates, exits = member_tables(outcomes, Role(args.role), args.opponents)
    print(f"{args.role} win rate (final evaluation, evaluation condition)")
    print(rates.round(2).to_string())
    print(f"\nshare of those games ending with the {args.role}'s own flight out of the arena")
    print(exits.round(2).to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
