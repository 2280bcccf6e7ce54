"""``skyduel compare DIR...``: evaluate the final members of several runs against each other and baselines."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> None:
    """Register the ``compare`` verb."""
    parser = subparsers.add_parser(
        "compare", help="play the final members of finished runs against each other",
        description="Play the final pursuers and evaders of several finished runs against each other and\n"
                    "against the handcrafted baselines, then print and write to --out a cross-method\n"
                    "table with each method's mean and spread over its seeds, and a report.",
        epilog="example:\n"
               "  skyduel compare runs/amspbh-seed0 runs/amspbh-seed1 runs/amsdrl-seed0 --out"
               " runs/compare",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("directories", nargs="+", metavar="DIR", help="finished run directories")
    parser.add_argument("--out", default="runs/compare", help="output folder (default runs/compare)")
    parser.add_argument("--episodes", type=int, help="episodes per matchup (default: final_episodes)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the comparison and print the cross-method table."""
    from pathlib import Path

    from skyduel.errors import ConfigError
    from skyduel.reports import cross_method_summary
    from skyduel.reports.tables import summary_with_intervals
    from skyduel.runner import load_run_config
    from skyduel.runner.cross_method import compare_runs

    first = Path(args.directories[0]) / "config.toml"
    if first.is_file() and load_run_config(first).world == "quadrotor":
        import torch

        torch.set_num_threads(1)  # one thread per process on the shared cores
    if args.episodes is not None and args.episodes < 1:
        raise ConfigError(f"--episodes: {args.episodes} must be >= 1")
    result = compare_runs(args.directories, args.out, episodes=args.episodes, bar=not args.quiet)
    summary = cross_method_summary(result.scores)
    print(summary_with_intervals(summary).to_string())
    print("mean over seeds [95% bootstrap interval over seeds; none with one seed]")
    print(f"report: {result.folder / 'report.md'}")
    return 0
