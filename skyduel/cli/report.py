"""``skyduel report DIR``: rebuild a run's report (figures, tables, report.md, report.html)."""

from __future__ import annotations

import argparse
from typing import Any

from skyduel.errors import ConfigError

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> None:
    """Register the ``report`` verb."""
    parser = subparsers.add_parser(
        "report", help="rebuild the report of a run directory",
        description="Rebuild DIR/report (report.md, report.html with embedded figures, figures/*.png and\n"
                    "tables/*.csv) from the results saved in the run directory DIR, for example after a\n"
                    "run with --no-report.",
        epilog="example:\n"
               "  skyduel report runs/quick",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("directory", metavar="DIR", help="run directory")
    parser.add_argument("--scorecard", type=int, default=None, metavar="EPISODES",
                        help="score the final members (`skyduel scorecard`, EPISODES games per opponent, "
                             "FRPN/MPC reference rows) and cache the result in report/scorecard")
    parser.add_argument("--no-replays", action="store_true", help="leave the GIF replays out")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Rebuild the report (holding the run's lock; damaged inputs named) and print its path."""
    from skyduel.runner.lock import run_lock
    from skyduel.runner.rundir import RunDirectory
    from skyduel.runner.summary import write_run_report

    if args.scorecard is not None and args.scorecard < 1:
        raise ConfigError(f"--scorecard must be at least 1, got {args.scorecard}")
    directory = RunDirectory.open(args.directory)  # reads progress and outcomes: damage is named here
    with run_lock(directory.root, "skyduel report"):
        path = write_run_report(directory.root, scorecard_episodes=args.scorecard,
                                replays=not args.no_replays)
    partial = "finished" if directory.progress.done("final/evaluate") else "PARTIAL (run not finished)"
    print(f"report: {path} (and {path.with_suffix('.html')}), {partial}")
    return 0
