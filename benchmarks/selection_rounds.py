"""Wall time of scoring K checkpoints: one game each (the scoring before a15f363) vs one batched game.

Sequential scoring (``ppo.selection_sequential``) races the open checkpoints after training, one round of
``selection_round_games`` games per condition at a time. ``PPOOracle._play_rounds`` plays a round of every
open checkpoint in one env (``skyduel.oracles.ppo.selection.batched_condition_outcomes``: each
checkpoint's actor on its own rows, each opponent and the simulator stepping once for all of them); the
one-by-one path plays a separate env per checkpoint. Both are timed here in the same process on the same
games, and the outcomes are checked equal (so the batched race keeps the checkpoint the one-by-one race
keeps). The checkpoints are copies of one policy (a run member folder, ``--pursuer`` / ``--evader``, or a
handcrafted name), against the quick default's first opponents: the trajectory evaders for the pursuer,
FRPN for the evader; both scoring conditions. Two workloads: a sequential round (``--games`` 64 per
condition, the default round) and, with ``--full``, the quick default's full scoring (``PPOOracle._score``
one by one vs ``_score_many``: 256 games per condition per checkpoint, its 16 checkpoints).

Run: ``OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/selection_rounds.py
[--pursuer RUN/members/pursuer/P-gen01] [--evader RUN/members/evader/E-gen01] [--checkpoints 4 16]
[--full]``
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


def time_scoring(spec: str, role: Role, checkpoints: int, games: int, seed: int,
                 full: bool) -> tuple[float, float]:
    """Seconds to score ``checkpoints`` copies of ``spec`` (a sequential round, or in full): one by one,
    then batched; exits if any count differs."""
    config = PPOConfig(selection_conditions=CONDITIONS, selection_rule="mixture_then_worst",
                       selection_sequential=not full, selection_round_games=games, selection_games=games)
    oracle = PPOOracle(config, progress=False, tensorboard=False)
    opponents = [make_policy(name, games, None, 10 + k) for k, name in enumerate(OPPONENTS[role])]
    probabilities = np.full(len(opponents), 1.0 / len(opponents))
    actors = [resolve_policy(spec, role, games * len(CONDITIONS), None, seed) for _ in range(checkpoints)]
    start = time.perf_counter()
    if full:
        alone = [oracle._score(actor, role, opponents, probabilities, seed) for actor in actors]
    else:
        alone = [oracle._play_round(actor, role, opponents, probabilities, seed, 1) for actor in actors]
    one_by_one = time.perf_counter() - start
    start = time.perf_counter()
    if full:
        batched = oracle._score_many(actors, role, opponents, probabilities, seed)
    else:
        batched = oracle._play_rounds(actors, role, opponents, probabilities, seed, 1)
    together = time.perf_counter() - start
    same = (all(a == b for a, b in zip(batched, alone, strict=True)) if full else
            all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
                for a, b in zip(batched, alone, strict=True)))
    if not same:
        raise SystemExit("batched and one-by-one scorings differ: the benchmark's premise fails")
    return one_by_one, together


def main() -> None:
    """Print, per role and checkpoint count, both wall times and their ratio."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pursuer", default="frpn", help="the pursuer checkpoints (member folder or name)")
    parser.add_argument("--evader", default="apf", help="the evader checkpoints (member folder or name)")
    parser.add_argument("--checkpoints", type=int, nargs="+", default=None,
                        help="checkpoint counts (default 4 16; with --full 16)")
    parser.add_argument("--games", type=int, default=None,
                        help="games per condition (default 64, the round; with --full 256)")
    parser.add_argument("--full", action="store_true", help="time full scoring instead of a round")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    games = args.games or (256 if args.full else 64)
    counts = args.checkpoints or ([16] if args.full else [4, 16])
    what = "full scoring" if args.full else "one round"
    print(f"{what}, {games} games x {len(CONDITIONS)} conditions per checkpoint; torch threads "
          f"{torch.get_num_threads()}")
    for role, spec in ((Role.PURSUER, args.pursuer), (Role.EVADER, args.evader)):
        for count in counts:
            one_by_one, together = time_scoring(spec, role, count, games, args.seed, args.full)
            print(f"  {role.value:>7} {spec} x {count:>2}: one by one {one_by_one:6.1f} s, batched "
                  f"{together:6.1f} s, ratio {together / one_by_one:.2f} (same outcomes)")


if __name__ == "__main__":
    main()
