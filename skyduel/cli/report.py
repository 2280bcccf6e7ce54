"""``skyduel report DIR``: rebuild a run's report (figures, tables, report.md, report.html)."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> None:
    """Register the ``report`` verb."""
    parser = subparsers.add_parser("report", help="rebuild the report of a run directory")
    parser.add_argument("directory", metavar="DIR", help="run directory")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Rebuild the report (holding the run's lock; damaged inputs named) and print its path."""
    from skyduel.egta.reports import build_report
    from skyduel.runner.lock import run_lock
    from skyduel.runner.rundir import RunDirectory

    directory = RunDirectory.open(args.directory)  # reads progress and outcomes: damage is named here
    with run_lock(directory.root, "skyduel report"):
        path = build_report(directory.root)
    partial = "finished" if directory.progress.done("final/evaluate") else "PARTIAL (run not finished)"
    print(f"report: {path} (and {path.with_suffix('.html')}), {partial}")
    return 0
