"""Wall time of one sequential-scoring round of K checkpoints: one game per checkpoint vs one batched game.

Sequential scoring (``ppo.selection_sequential``) races the open checkpoints after training, one round of
``selection_round_games`` games per condition at a time. ``PPOOracle._play_rounds`` plays a round of every
open checkpoint in one env (``skyduel.oracles.ppo.selection.batched_condition_outcomes``: each
checkpoint's actor on its own rows, each opponent and the simulator stepping once for all of them); the
one-by-one path plays a separate env per checkpoint. Both are timed here in the same process on the same
games, and the outcomes are checked equal (so the batched race keeps the checkpoint the one-by-one race
keeps). The checkpoints are copies of one policy (a run member folder, ``--pursuer`` / ``--evader``, or a
handcrafted name), against the quick default's first opponents: the trajectory evaders for the pursuer,
FRPN for the evader; both scoring conditions, 64 games each (the quick default's round).

Run: ``OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/selection_rounds.py
[--pursuer RUN/members/pursuer/P-gen01] [--evader RUN/members/evader/E-gen01] [--checkpoints 4 16]``
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np
import torch

from skyduel.oracles import make_policy
from skyduel.oracles.ppo import PPOConfig, PPOOracle
from skyduel.policy import Role
from skyduel.scorecard import resolve_policy

CONDITIONS = ("training", "evaluation")
OPPONENTS = {Role.PURSUER: ("trajectories",), Role.EVADER: ("frpn",)}


def time_round(spec: str, role: Role, checkpoints: int, games: int, seed: int) -> tuple[float, float]:
    """Seconds of one round of ``checkpoints`` copies of ``spec``: one by one, then batched."""
    config = PPOConfig(selection_conditions=CONDITIONS, selection_rule="mixture_then_worst",
                       selection_sequential=True, selection_round_games=games)
    oracle = PPOOracle(config, progress=False, tensorboard=False)
    opponents = [make_policy(name, games, None, 10 + k) for k, name in enumerate(OPPONENTS[role])]
    probabilities = np.full(len(opponents), 1.0 / len(opponents))
    actors = [resolve_policy(spec, role, games * len(CONDITIONS), None, seed) for _ in range(checkpoints)]
    start = time.perf_counter()
    alone = [oracle._play_round(actor, role, opponents, probabilities, seed, 1) for actor in actors]
    one_by_one = time.perf_counter() - start
    start = time.perf_counter()
    batched = oracle._play_rounds(actors, role, opponents, probabilities, seed, 1)
    together = time.perf_counter() - start
    for (wins, played), (alone_wins, alone_played) in zip(batched, alone, strict=True):
        if not (np.array_equal(wins, alone_wins) and np.array_equal(played, alone_played)):
            raise SystemExit("batched and one-by-one rounds differ: the benchmark's premise fails")
    return one_by_one, together


def main() -> None:
    """Print, per role and checkpoint count, both wall times and their ratio."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pursuer", default="frpn", help="the pursuer checkpoints (member folder or name)")
    parser.add_argument("--evader", default="apf", help="the evader checkpoints (member folder or name)")
    parser.add_argument("--checkpoints", type=int, nargs="+", default=[4, 16])
    parser.add_argument("--games", type=int, default=64, help="games per condition (selection_round_games)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"one round, {args.games} games x {len(CONDITIONS)} conditions per checkpoint; torch threads "
          f"{torch.get_num_threads()}")
    for role, spec in ((Role.PURSUER, args.pursuer), (Role.EVADER, args.evader)):
        for count in args.checkpoints:
            one_by_one, together = time_round(spec, role, count, args.games, args.seed)
            print(f"  {role.value:>7} {spec} x {count:>2}: one by one {one_by_one:6.1f} s, batched "
                  f"{together:6.1f} s, ratio {together / one_by_one:.2f} (same outcomes)")


if __name__ == "__main__":
    main()
