"""``skyduel sweep``: run every point of a sweep grid (method x seed x gamma_h x eta_h ...) as its own run."""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> None:
    """Register the ``sweep`` verb."""
    from skyduel.distributed.cli_options import add_executor_arguments

    parser = subparsers.add_parser(
        "sweep", help="run a grid of runs (seeds, methods, Hedge gamma_h/eta_h), locally or on Ray",
        description="Run every grid point of a sweep file as a normal run directory <out>/<name>,\n"
                    "concurrently on a Ray cluster (--executor ray or --ray-address) or one after another\n"
                    "locally. Finished runs are skipped and unfinished ones resumed, so rerunning\n"
                    "continues the sweep. File format: docs/distributed.md.",
        epilog="examples:\n"
               "  skyduel sweep papers/amspbh/ablation.toml --list\n"
               "  skyduel sweep papers/amspbh/ablation.toml --ray-address auto",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sweep", help="sweep file (TOML), e.g. papers/amspbh/ablation.toml")
    parser.add_argument("--out", help="folder of the run directories (overrides sweep.out)")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these grid points")
    parser.add_argument("--list", action="store_true", help="list the runs and their progress, run nothing")
    parser.add_argument("--poll", type=float, default=10.0, help="seconds between progress lines (ray)")
    add_executor_arguments(parser)
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Load the sweep, then list it or run it; exit 1 if any run failed."""
    from skyduel.distributed.cli_options import close_executor, make_executor
    from skyduel.distributed.sweep import load_sweep
    from skyduel.distributed.sweep_runner import format_status, run_sweep

    sweep = load_sweep(args.sweep, args.out)
    if args.task_cpus is not None or args.task_gpus is not None:
        sweep = dataclasses.replace(
            sweep, num_cpus=sweep.num_cpus if args.task_cpus is None else args.task_cpus,
            num_gpus=sweep.num_gpus if args.task_gpus is None else args.task_gpus)
    print(f"skyduel sweep: {sweep.name}, {len(sweep.points)} runs -> {sweep.out}", flush=True)
    if args.list:
        for point in sweep.points:
            print(format_status(point))
        return 0
    executor = make_executor(args)
    try:
        results = run_sweep(sweep, executor, only=args.only, echo=lambda line: print(line, flush=True),
                            poll_seconds=args.poll)
    finally:
        close_executor(executor)
    return 0 if all(result["status"] == "finished" for result in results) else 1
