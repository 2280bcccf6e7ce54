"""``skyduel harden RUN``: harden a finished run's deployable agents against fresh exploiters.

Each round trains ``--exploiters`` fresh best responses (default one; the run's own oracle for the
exploiter's role, no warm start, ``--frames`` frames, one seed each, at once on ``--workers`` processes)
against each agent's current mixture, plays it against every member of the agent's
population under the paper's evaluation protocol (``--games`` games per member), adds it to the agent's
opponents and re-solves the maximin mixture over the same population (``skyduel.egta.hardening``: the
double oracle with the agent's population fixed). The run's own agents stay as they are; the hardened ones
are written to ``RUN/agents/<role>-hardened`` (``scorecard``, ``replay``, ``fly`` and ``exploit`` take
them), the exploiters and their games to ``RUN/hardening/<frames>/`` (cached: a second call trains and
plays only what is missing, and more ``--rounds`` add rounds). Each round prints the exploiter's win rate
against the mixture it trained on: the agent's exploitability, round by round. Measure the hardened agent
with a fresh exploiter afterwards (``skyduel exploit RUN/agents/pursuer-hardened``): the rounds' own
exploiters are what it was hardened on.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from skyduel.cli._help import plain
from skyduel.errors import ConfigError

__all__ = ["add_parser", "run"]

EXAMPLE = "  skyduel harden runs/quick --role pursuer --rounds 2 --frames 4000000"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``harden`` verb."""
    parser = subparsers.add_parser("harden", help="harden a run's agents against fresh exploiters",
                                   description=plain(__doc__), epilog=f"example:\n{EXAMPLE}",
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", metavar="RUN", type=Path, help="a finished run directory")
    parser.add_argument("--role", choices=("pursuer", "evader", "both"), default="both",
                        help="which agent to harden (default both; both roles' exploiters train at once)")
    parser.add_argument("--rounds", type=int, default=2, help="hardening rounds (default 2)")
    parser.add_argument("--frames", type=int, default=None,
                        help="frames per exploiter (default: the run config's frames_per_oracle)")
    parser.add_argument("--games", type=int, default=None,
                        help="games per member and round (default: the config's evaluation.final_episodes)")
    parser.add_argument("--exploiters", type=int, default=None,
                        help="fresh exploiters per round and role, trained at once on the workers (default: "
                             "the config's evaluation.hardening_exploiters)")
    parser.add_argument("--agent-tolerance", type=float, default=None,
                        help="worst case the hardened agent gives up for the maximum-entropy mixture "
                             "(default: the config's evaluation.agent_tolerance); with every round cached, "
                             "only the agent is written again")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                        help="exploiters trained at once in worker processes (default min(2, cores))")
    parser.set_defaults(handler=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Harden the agents and print each round's exploitability and the hardened mixtures."""
    import torch

    from skyduel.distributed.executor_world import process_world
    from skyduel.runner.config import load_run_config
    from skyduel.runner.hardening import HARDENING_FOLDER, HardeningRequest, harden_run, hardened_agent_folder

    torch.set_num_threads(1)
    root = args.run_dir
    if not (root / "config.toml").is_file():
        raise ConfigError(f"{root}: not a run directory (no config.toml)")
    if args.workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {args.workers}")
    config = load_run_config(root / "config.toml")
    frames = args.frames if args.frames is not None else config.frames_per_oracle
    games = args.games if args.games is not None else config.evaluation.final_episodes
    roles = ("pursuer", "evader") if args.role == "both" else (args.role,)
    exploiters = args.exploiters if args.exploiters is not None else config.evaluation.hardening_exploiters
    tolerance = config.evaluation.agent_tolerance if args.agent_tolerance is None else args.agent_tolerance
    request = HardeningRequest(args.rounds, frames, games, roles, exploiters=exploiters, tolerance=tolerance)
    members = root / HARDENING_FOLDER / str(frames) / "members"
    with process_world(config, members, min(args.workers, len(roles) * exploiters)) as world:
        states = harden_run(root, request, world, config)
    for role, state in states.items():
        curve = ", ".join(f"round {r.round} ({r.exploiter}) {r.exploiter_win_rate:.2f}" for r in state.rounds)
        mixture, value, worst = state.agent(request.tolerance)
        support = ", ".join(f"{name} {p:.2f}" for name, p in zip(state.members, mixture, strict=True)
                            if p > 1e-6)
        print(f"{role.value}: exploiter win rate against the agent it trained on: {curve}")
        print(f"  hardened agent {hardened_agent_folder(root, role)}: {support}; worst case {value:.2f} "
              f"against {worst}")
        print(f"  measure it with a fresh exploiter: skyduel exploit {hardened_agent_folder(root, role)} "
              f"--frames {frames} --seeds 0", file=sys.stderr)
    return 0
