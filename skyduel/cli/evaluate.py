"""``skyduel evaluate``: play a pursuer against an evader and print outcome counts, win rates and statistics.

Each side is a registered handcrafted policy name (``frpn``, ``hover``, ``apf``, ``mpc_pursuer``, ...) or a
path to a learned policy (a ``policy.pt`` file or a run/member folder), loaded lazily through
``skyduel.oracles.ppo.load_policy``. Games are played by ``skyduel.game.play_matchup`` (the one matchup
engine and seeding scheme), in blocks of ``--batch-size`` that are jobs of ``--executor``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from skyduel.cli._help import policy_option_help
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.policy import Policy, Role

__all__ = ["add_parser", "load_any_policy", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``evaluate`` verb."""
    parser = subparsers.add_parser(
        "evaluate", help="play a pursuer against an evader and print outcome counts and win rates",
        description="Play a pursuer against an evader for --episodes games and print the outcome counts\n"
                    "(capture, escape, pursuer or evader out of bounds), both win rates and mean episode\n"
                    "statistics. Each side is a handcrafted policy name (pursuers: frpn, pure_pursuit,\n"
                    "mpc_pursuer; evaders: hover, circle, lemniscate, trajectories, apf, mpc_evader) or\n"
                    "the path of a learned policy.pt or member folder, or a run's deployable agent folder.",
        epilog="examples:\n"
               "  skyduel evaluate --pursuer frpn --evader circle --episodes 256 --seed 0\n"
               "  skyduel evaluate --pursuer runs/p0/policy.pt --evader hover --json",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pursuer", required=True, help=policy_option_help("pursuer", "game"))
    parser.add_argument("--evader", required=True, help=policy_option_help("evader", "game"))
    parser.add_argument("--episodes", type=int, default=256, help="number of episodes (default 256)")
    parser.add_argument("--seed", type=int, default=0, help="seed of spawns and policy randomness")
    parser.add_argument("--condition", choices=("evaluation", "training"), default="evaluation",
                        help="evaluation: fixed spawn, no domain randomization (default); training: random "
                             "spawn and Table I randomization")
    parser.add_argument("--config", type=Path, default=None, help="GameConfig TOML file (default: paper)")
    parser.add_argument("--batch-size", type=int, default=1024,
                        help="games stepped at once (default 1024); each batch is one seeded matchup block, "
                             "so with --batch-size >= --episodes the counts equal skyduel run's for the seed")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    from skyduel.distributed.cli_options import add_executor_arguments

    add_executor_arguments(parser)  # each block of --batch-size games is one job
    parser.set_defaults(handler=run)
    return parser


def load_any_policy(spec: str, role: Role, num_envs: int, config: Any | None, seed: int) -> Policy:
    """Build a registered policy by name, or load a learned one from a path; check its role."""
    from skyduel.oracles import make_policy, policy_entry, policy_names
    from skyduel.oracles.mixture_policy import is_agent_folder, load_agent_policy

    path = Path(spec)
    if is_agent_folder(path):
        policy = load_agent_policy(path, num_envs, config, seed)
    elif path.exists():
        try:
            from skyduel.oracles.ppo import load_policy
        except ImportError as error:
            raise ConfigError(f"cannot load {spec}: the PPO policy loader is not available "
                              f"({error})") from error
        import torch

        torch.set_num_threads(1)
        policy = load_policy(path, role)
    else:
        if any(sep in spec for sep in ("/", "\\")) or spec.endswith((".pt", ".onnx")):
            raise ConfigError(f"--{role.value}: {spec} does not exist")
        try:
            entry = policy_entry(spec)
        except UnknownNameError:
            raise UnknownNameError(f"--{role.value}: {spec!r} is neither a file nor a known policy; known "
                                   f"policies: {', '.join(policy_names())}") from None
        if entry.role is not role:
            raise ConfigError(f"--{role.value}: {spec!r} plays the {entry.role.value}")
        policy = make_policy(spec, num_envs, config, seed)
    if Role(policy.role) is not role:
        raise ConfigError(f"--{role.value}: {spec} plays the {Role(policy.role).value}")
    return policy


def _format_text(summary: dict[str, Any]) -> str:
    """Human-readable report of a matchup summary."""
    lines = [f"{summary['pursuer']} (pursuer) vs {summary['evader']} (evader): "
             f"{summary['episodes']} episodes, condition {summary['condition']}, seed {summary['seed']}",
             "outcomes:"]
    for name, count in summary["counts"].items():
        lines.append(f"  {name:<12} {count:>7}  {count / summary['episodes']:6.1%}")
    lines.append(f"win rate: pursuer {summary['pursuer_win_rate']:.1%}, "
                 f"evader {summary['evader_win_rate']:.1%}")
    lines.append("mean episode statistics:")
    for key, value in summary["statistics"].items():
        lines.append(f"  {key:<24} {value:10.3f}" if math.isfinite(value) else f"  {key:<24} {'n/a':>10}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the matchup and print the report; returns the exit code."""
    from skyduel.config import load_toml
    from skyduel.distributed.cli_options import close_executor, executor_name, make_executor
    from skyduel.game import GameConfig, play_matchup

    if args.episodes < 1:
        raise ConfigError(f"--episodes must be at least 1, got {args.episodes}")
    if args.batch_size < 1:
        raise ConfigError(f"--batch-size must be at least 1, got {args.batch_size}")
    if args.seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {args.seed}")
    executor_name(args)  # a contradictory --executor/--ray-address fails before any policy is loaded
    config = load_toml(GameConfig, args.config) if args.config is not None else GameConfig()
    num_envs = min(args.episodes, args.batch_size)
    pursuer = load_any_policy(args.pursuer, Role.PURSUER, num_envs, config, args.seed)
    evader = load_any_policy(args.evader, Role.EVADER, num_envs, config, args.seed + 1)
    executor = make_executor(args)
    try:
        result = play_matchup(pursuer, evader, args.episodes, seed=args.seed, condition=args.condition,
                              config=config, batch_size=num_envs, executor=executor)
    finally:
        close_executor(executor)
    summary = result.to_dict()
    summary.update(condition=args.condition, seed=args.seed)
    if args.json:
        # JSON has no NaN: statistics without data (e.g. closing speed when nothing was captured) are null.
        summary["statistics"] = {key: (value if math.isfinite(value) else None)
                                 for key, value in summary["statistics"].items()}
        json.dump(summary, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(_format_text(summary))
    return 0
