"""``skyduel report DIR``: rebuild a run's report (figures, tables, report.md, report.html)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from skyduel.errors import ConfigError

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> None:
    """Register the ``report`` verb."""
    parser = subparsers.add_parser(
        "report", help="rebuild the report of a run directory",
        description="Rebuild DIR/report (report.md, report.html with embedded figures, figures/*.png and\n"
                    "tables/*.csv) from the results saved in the run directory DIR, for example after a\n"
                    "run with --no-report. --exploit adds an Exploitability section over the exploits\n"
                    "that `skyduel exploit` cached under DIR/exploit (it reads them and never trains).",
        epilog="example:\n"
               "  skyduel report runs/quick\n"
               "  skyduel report runs/quick --exploit pursuer-agent",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("directory", metavar="DIR", help="run directory")
    parser.add_argument("--scorecard", type=int, default=None, metavar="EPISODES",
                        help="score the final members (`skyduel scorecard`, EPISODES games per opponent, "
                             "FRPN/MPC reference rows) and cache the result in report/scorecard")
    parser.add_argument("--no-replays", action="store_true", help="leave the GIF replays out")
    parser.add_argument("--exploit", nargs="*", default=None, metavar="LABEL",
                        help="show the exploits cached under DIR/exploit (`skyduel exploit`): every one, or "
                             "those LABEL names (a cache folder, e.g. pursuer-agent or "
                             "pursuer-agent-4000000); reads only, trains nothing. Put it after DIR: "
                             "its labels would take DIR too")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Rebuild the report (holding the run's lock; damaged inputs named) and print its path."""
    from skyduel.runner.lock import run_lock
    from skyduel.runner.rundir import RunDirectory
    from skyduel.runner.summary import write_run_report

    if args.scorecard is not None and args.scorecard < 1:
        raise ConfigError(f"--scorecard must be at least 1, got {args.scorecard}")
    directory = RunDirectory.open(args.directory)  # reads progress and outcomes: damage is named here
    if args.exploit is not None:
        _announce_exploits(directory.root, args.exploit, directory.config.frames_per_oracle)
    with run_lock(directory.root, "skyduel report"):
        path = write_run_report(directory.root, scorecard_episodes=args.scorecard,
                                replays=not args.no_replays, exploit_labels=args.exploit)
    partial = "finished" if directory.progress.done("final/evaluate") else "PARTIAL (run not finished)"
    print(f"report: {path} (and {path.with_suffix('.html')}), {partial}")
    return 0


def _announce_exploits(root: Path, labels: list[str], frames: int) -> None:
    """Check the requested exploit cache before the report is built (a bad label or a damaged file stops
    here, naming it) and say on stderr what the Exploitability section will show."""
    from skyduel.reports.exploit import missing_exploits_message
    from skyduel.runner.summary import load_exploits

    exploits = load_exploits(root, labels)
    if not exploits:
        print(f"report: {missing_exploits_message(str(root), frames)}", file=sys.stderr)
        return
    names = ", ".join(dict.fromkeys(entry.label for entry in exploits))
    print(f"report: exploitability of {len(exploits)} cached exploits ({names})", file=sys.stderr)
