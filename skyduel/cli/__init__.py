"""The ``skyduel`` command line: one subcommand module per verb, each with ``add_parser`` and ``run``."""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from collections.abc import Sequence

from skyduel.errors import SkyduelError

__all__ = ["main"]

DESCRIPTION = """\
Train quadrotor pursuers and evaders against each other with game-theoretic population training
(PSRO / AMSPBH), evaluate and compare the policies, read the reports, and fly them on Crazyflies or
simulated ones. Run `skyduel VERB --help` for what each verb does, its options and an example."""

EPILOG = """\
examples:
  skyduel run --out runs/quick                             quick AMSPBH run on the CPU, with a report
  skyduel evaluate --pursuer frpn --evader circle          play two handcrafted policies
  skyduel fly --pursuer frpn --evader hover --sim --trials 3 --out runs/fly

documentation: docs/ (build the site with `mkdocs serve`), README.md"""

# Every module skyduel/cli/<verb>.py defines add_parser(subparsers), which registers the verb and sets
# ``handler`` (args -> exit code) with ``parser.set_defaults(handler=...)``. Modules are found by name,
# so adding a verb touches no shared file.


def _configure_threads() -> None:
    """One torch thread and passive OpenMP waiting: two spinning threads on 2 shared cores collapse 4x."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    os.environ.setdefault("OMP_NUM_THREADS", "1")


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every available subcommand."""
    parser = argparse.ArgumentParser(prog="skyduel", description=DESCRIPTION, epilog=EPILOG,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    subparsers = parser.add_subparsers(dest="command", required=True, title="verbs", metavar="VERB")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda item: item.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        module.add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the skyduel CLI; user errors print one line on stderr and exit with status 2."""
    _configure_threads()
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except SkyduelError as error:
        print(f"skyduel {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"skyduel {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
