"""``skyduel report DIR``: rebuild a run's report (figures, tables, report.md, report.html)."""

from __future__ import annotations

import argparse
from typing import Any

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
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Rebuild the report and print its path."""
    from skyduel.egta.reports import build_report

    path = build_report(args.directory)
    print(f"report: {path} (and {path.with_suffix('.html')})")
    return 0
