"""How fast a pursuer made from nothing (random weights) captures hovering evaders, per seed.

Two routes, on one core each and one after another (run on an otherwise idle machine for the wall times):

- ``dagger``: the quick default's generation-0 pursuer oracle without its PPO part, a DAgger clone of FRPN
  (``skyduel.oracles.imitation.ImitationOracle``, default ``ImitationConfig``) trained against the
  trajectory evaders;
- ``ppo`` (``--ppo``): plain PPO (``cpu`` preset, 512 games, checkpoint selection as in the quick default)
  against the trajectory evaders for ``--ppo-frames`` frames.

Each result is scored on 256 evaluation games (evaluation spawn, nominal dynamics, deterministic actor)
against hover, circle and lemniscate evaders. Run:
``OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/pursuer_from_scratch.py [--ppo]``
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import time

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import torch

from skyduel.oracles import make_policy, play_matchup
from skyduel.oracles.imitation import ImitationOracle
from skyduel.oracles.ppo import PPOOracle, preset

EVADERS = ("hover", "circle", "lemniscate")


def scores(pursuer) -> dict[str, float]:
    """Capture rate of ``pursuer`` over 256 evaluation games against each trajectory evader."""
    return {name: play_matchup(pursuer, make_policy(name, 256, None, 7), 256, seed=7).pursuer_win_rate
            for name in EVADERS}


def dagger(seed: int) -> tuple[object, float]:
    """A DAgger clone of FRPN against the trajectory evaders; the policy and the wall seconds it took."""
    opponents = [make_policy("trajectories", 512, None, seed + 1)]
    start = time.perf_counter()
    pursuer, _ = ImitationOracle("frpn", ppo_config=preset("cpu")).train("pursuer", opponents, [1.0],
                                                                         seed=seed)
    return pursuer, time.perf_counter() - start


def ppo(seed: int, frames: int) -> tuple[object, float]:
    """Plain PPO against the trajectory evaders; the policy and the wall seconds it took."""
    config = dataclasses.replace(preset("cpu"), frames=frames, num_envs=512, selection_points=4,
                                 selection_games=128, selection_conditions=("training", "evaluation"))
    learner = PPOOracle(config, progress=False, tensorboard=False)
    opponents = [make_policy("trajectories", config.num_envs, None, seed + 1)]
    judges = [make_policy("trajectories", config.selection_games, None, seed + 1)]
    start = time.perf_counter()
    pursuer = learner.train("pursuer", opponents, [1.0], seed=seed, selection_opponents=judges)
    return pursuer, time.perf_counter() - start


def main() -> None:
    """Run the routes on each seed and print one line per run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--ppo", action="store_true", help="also train plain PPO from scratch")
    parser.add_argument("--ppo-frames", type=int, default=2_500_000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"torch {torch.__version__}, load average {os.getloadavg()[0]:.2f}")
    routes = [("dagger", dagger)] + ([("ppo", lambda seed: ppo(seed, args.ppo_frames))] if args.ppo else [])
    for name, route in routes:
        for seed in args.seeds:
            pursuer, seconds = route(seed)
            rates = scores(pursuer)
            text = "  ".join(f"{evader} {rate:.2f}" for evader, rate in rates.items())
            print(f"{name:6s} seed {seed}: {seconds:6.1f} s  {text}", flush=True)


if __name__ == "__main__":
    main()
