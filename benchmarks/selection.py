"""Games spent by sequential vs full checkpoint scoring, and the checkpoints they keep (no timings).

Constructed learning curves stand in for a best response's checkpoints: each checkpoint has a true win
rate, and one round of scoring draws binomial games of it under two conditions (``RoundResult`` of
``skyduel.oracles.ppo.sequential``). Full scoring plays every round of every checkpoint (the quick
default: 4 rounds of 64 = 256 games per condition); sequential scoring (``selection_sequential``) stops a
checkpoint once it is resolved worse than the best open one by more than the tolerance (every checkpoint's
first round, then the further rounds raced, all after training). Over ``--trials``
seeded repetitions it prints, per curve: the games each spends, how often both keep the same checkpoint,
and the mean true win rate of the kept checkpoint (its regret against the truly best one), the measure
that matters when near-equal checkpoints make "the same checkpoint" a coin flip for full scoring too.

Run: ``.venv/bin/python benchmarks/selection.py [--trials 400]``
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np

from skyduel.oracles.ppo.sequential import SequentialScorer

CURVES: dict[str, tuple[float, ...]] = {
    # 16 checkpoints that climb and level off near 0.9 (a pursuer learning against a fixed mixture)
    "rising": (0.10, 0.35, 0.55, 0.68, 0.76, 0.81, 0.84, 0.86, 0.87, 0.88, 0.885, 0.89, 0.89, 0.895,
               0.90, 0.90),
    # a warm-started member: near its level from the start, with two collapses (seen in the quick runs)
    "plateau": (0.86, 0.88, 0.87, 0.89, 0.40, 0.88, 0.90, 0.89, 0.88, 0.15, 0.89, 0.90, 0.91, 0.90, 0.89,
                0.90),
    # an evader that keeps improving: the last checkpoints are the best, clearly
    "steady": tuple(float(rate) for rate in np.linspace(0.2, 0.8, 16)),
}
ROUNDS, ROUND_GAMES, CONDITIONS = 4, 64, 2


def round_games(rates: tuple[float, ...], trial: int) -> Callable[[int, int], tuple]:
    """``play_round(checkpoint, round)``: binomial games of the checkpoint's true rate, two conditions (the
    same draws whatever the scorer, so full and sequential scoring see the same games)."""
    def play_round(checkpoint: int, index: int) -> tuple:
        rng = np.random.default_rng([trial, checkpoint, index])
        wins = rng.binomial(ROUND_GAMES, rates[checkpoint], size=(CONDITIONS, 1)).astype(np.float64)
        return wins, np.full((CONDITIONS, 1), float(ROUND_GAMES))
    return play_round


def play(rates: tuple[float, ...], tolerance: float, trial: int) -> tuple[int, int]:
    """Score the curve's checkpoints as the oracle does (every first round, then the race); return
    the kept one's index (the best open score) and the games played."""
    scorer = SequentialScorer(ROUNDS, [1.0], tolerance)
    play_round = round_games(rates, trial)
    for checkpoint in range(len(rates)):
        scorer.add(play_round(checkpoint, 0))
    scorer.race(play_round)
    records = [scorer.record(checkpoint) for checkpoint in range(len(rates))]
    scores = [-np.inf if record["resolved_worse"] else record["score"] for record in records]
    return int(np.argmax(scores)), scorer.games


def main() -> None:
    """Print games, agreement and the kept checkpoints' true win rates per curve."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=400)
    parser.add_argument("--tolerance", type=float, default=0.05, help="selection_tolerance (quick default)")
    args = parser.parse_args()
    print(f"{len(next(iter(CURVES.values())))} checkpoints, {CONDITIONS} conditions, {ROUNDS} rounds of "
          f"{ROUND_GAMES} games, tolerance {args.tolerance}, {args.trials} trials (mixture rule)")
    for name, rates in CURVES.items():
        truth = np.asarray(rates)
        full = [play(rates, 1.0, trial) for trial in range(args.trials)]  # tolerance 1: nobody stops
        sequential = [play(rates, args.tolerance, trial) for trial in range(args.trials)]
        same = np.mean([a[0] == b[0] for a, b in zip(full, sequential, strict=True)])
        full_games, sequential_games = np.mean([g for _, g in full]), np.mean([g for _, g in sequential])
        full_rate = np.mean([truth[k] for k, _ in full])
        sequential_rate = np.mean([truth[k] for k, _ in sequential])
        print(f"  {name:>8}: games full {full_games:,.0f}, sequential {sequential_games:,.0f} "
              f"({1 - sequential_games / full_games:.0%} fewer); same checkpoint {same:.0%}; true win rate "
              f"of the kept one: full {full_rate:.3f}, sequential {sequential_rate:.3f} "
              f"(best {truth.max():.3f})")


if __name__ == "__main__":
    main()
