"""``skyduel run``: population training (AMSPBH by default) into a run directory, with resume."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from skyduel.errors import ConfigError

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> None:
    """Register the ``run`` verb."""
    parser = subparsers.add_parser(
        "run", help="train pursuer and evader populations (AMSPBH, AMSPB, AMSDRL, ...) and write a report",
        description="Train a pursuer population and an evader population against each other with PSRO and\n"
                    "write a run directory (config, outcome tables, members, mixtures) with a report in\n"
                    "DIR/report/report.md and report.html. Without CONFIG it runs the embedded quick\n"
                    "default (AMSPBH with small networks: 17-19 minutes on 2 idle CPU cores for the\n"
                    "generations, then 8-14 for hardening the pursuer agent; the README has the measured\n"
                    "times); --minutes M sizes its frames to M minutes on this machine instead. A stopped\n"
                    "run continues with --resume DIR; an existing run directory is never overwritten.",
        epilog="examples:\n"
               "  skyduel run --out runs/quick\n"
               "  skyduel run --resume runs/quick\n"
               "  skyduel run --minutes 60 --out runs/hour\n"
               "  skyduel run --method amspb --fork runs/quick --out runs/quick-amspb\n"
               "  skyduel run papers/amspbh/configs/full/amspbh.toml --seed 1 --device cuda",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", nargs="?", help="run config TOML (see papers/amspbh/configs)")
    parser.add_argument("--method", help="amspbh, amspb, amsdrl or a meta-solver name (overrides CONFIG)")
    parser.add_argument("--seed", type=int, help="run seed (overrides CONFIG)")
    parser.add_argument("--out", help="run directory to create (default runs/<method>-seed<seed>)")
    parser.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its last step")
    parser.add_argument("--world", "--backend", dest="world", choices=("quadrotor", "toy"),
                        help="override the config's world: the quadrotor game or the toy stand-in "
                             "(--backend: the earlier name)")
    parser.add_argument("--device", help="torch device (overrides CONFIG), e.g. cuda")
    parser.add_argument("--no-report", action="store_true", help="skip building the report at the end")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.add_argument("--minutes", type=float, default=None,
                        help="size the frames per generation and of the pretraining so the run plans to take "
                             "about this many minutes on this machine, from a short throughput probe "
                             "(skyduel.runner.budget); machine-dependent: the frames it picks are in the "
                             "run's config.toml")
    parser.add_argument("--fork", metavar="RUN",
                        help="start from RUN's generations 0..--fork-generation instead of training them "
                             "(skyduel.runner.fork): the result equals a fresh run of this config; at "
                             "generation 0 only the method, later budgets and evaluation may differ")
    parser.add_argument("--fork-generation", type=int, default=0, metavar="K",
                        help="the last generation taken from --fork RUN (default 0, the pretraining)")
    from skyduel.distributed.cli_options import add_executor_arguments

    add_executor_arguments(parser, auto_workers=True)
    parser.set_defaults(handler=run)


def _config_from_args(args: argparse.Namespace) -> Any:
    """Build the run config that the arguments describe (None when resuming without overrides)."""
    from skyduel.runner import load_run_config, method_preset, quick_default

    overrides = any(value is not None for value in (args.config, args.method, args.seed, args.world,
                                                    args.device))
    if args.resume and not overrides:
        return None
    if args.config:
        config = load_run_config(args.config)
    elif args.resume:
        config = load_run_config(Path(args.resume) / "config.toml")  # overrides must match it, too
    else:
        config = quick_default()
    changes: dict[str, Any] = {}
    if args.method:
        changes["method"] = method_preset(args.method)
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.world:
        changes["world"] = args.world
    if args.device:
        changes["device"] = args.device
    return config.with_changes(**changes) if changes else config


def run(args: argparse.Namespace) -> int:
    """Start or resume a run; print where it is and the final win rates."""
    from skyduel.distributed.cli_options import close_executor, executor_name, make_run_world, worker_count
    from skyduel.runner import default_run_name, load_run_config, resume_run, start_run

    if args.resume and args.out:
        raise ConfigError("give either --out (new run) or --resume DIR, not both")
    if args.resume and not (Path(args.resume) / "config.toml").is_file():
        raise ConfigError(f"{args.resume} is not a run directory (no config.toml)")
    if args.fork and (args.resume or args.minutes is not None):
        raise ConfigError("--fork starts a new run from another run's generations; it takes neither "
                          "--resume nor --minutes (the copied generations keep their frames)")
    config = _config_from_args(args)
    start = time.perf_counter()
    out = Path(args.resume) if args.resume else (Path(args.out) if args.out else default_run_name(config))
    executor = executor_name(args)  # contradictory --executor/--ray-address fail before anything is written
    plan = _size_to_minutes(args, config, out, 1 if executor == "local" else worker_count(args))
    if plan is not None:
        config = plan[0]
    world_name = (config or load_run_config(Path(args.resume) / "config.toml")).world
    if world_name == "quadrotor":
        import torch

        torch.set_num_threads(1)  # one thread per process: two spinning threads on 2 cores collapse 4x
    log = None if args.quiet else (lambda line: print(line, flush=True))
    workers = f" x {worker_count(args)} workers" if executor == "process" else ""
    if not args.resume:
        print(f"skyduel run: {config.method.name} seed {config.seed} -> {out} (executor {executor}{workers})",
              flush=True)
    # A new run's directory does not exist yet: the world is given the config (it only needs the root).
    world = make_run_world(args, out, config)
    try:
        if args.resume or args.fork:
            if args.fork:
                _fork(args, config, out)
            directory = resume_run(out, config, report=not args.no_report, bar=not args.quiet,
                                   log=log, world=world)
        else:
            directory = start_run(config, out, report=not args.no_report, bar=not args.quiet, log=log,
                                  world=world)
    finally:
        if world is not None:
            close_executor(world.executor)
    seconds = time.perf_counter() - start
    if plan is not None:
        import json

        from skyduel.io import atomic_write_text

        record = plan[1].record(seconds)
        atomic_write_text(directory.root / "minutes_plan.json", json.dumps(record, indent=2))
        print(f"--minutes {record['minutes']:g}: planned {record['planned_minutes']:.1f} min, took "
              f"{seconds / 60:.1f} (the plan: {directory.root / 'minutes_plan.json'})")
    _print_summary(directory, seconds)
    return 0


def _fork(args: argparse.Namespace, config: Any, out: Path) -> None:
    """With ``--fork RUN``: create ``out`` holding RUN's first generations (``skyduel.runner.fork``)."""
    from skyduel.runner.fork import fork_run

    fork_run(args.fork, config, out, args.fork_generation)
    print(f"skyduel run: forked generation {args.fork_generation} of {Path(args.fork)} into {out}",
          flush=True)


def _size_to_minutes(args: argparse.Namespace, config: Any, out: Path,
                     workers: int) -> tuple[Any, Any] | None:
    """With ``--minutes``: the config sized to it and its plan (``skyduel.runner.budget``), else None."""
    if args.minutes is None:
        return None
    if args.resume:
        raise ConfigError("--minutes sizes a new run; a resumed run keeps the frames it started with")
    from skyduel.runner.budget import size_to_minutes
    from skyduel.runner.rundir import refuse_existing

    refuse_existing(out, config)  # before the probe, which takes seconds

    print(f"skyduel run: probing this machine for --minutes {args.minutes:g} ...", flush=True)
    sized, plan = size_to_minutes(config, args.minutes, workers)
    print(f"skyduel run: {plan.describe()}", flush=True)
    return sized, plan


def _print_summary(directory: Any, seconds: float) -> None:
    """Print the final learned members' win rates against the handcrafted opponents, each opponent once
    (the trajectory evaders in one pooled row, as in the report)."""
    from skyduel.policy import Role
    from skyduel.reports import baseline_scores
    from skyduel.reports.writer import _merged_scores as merged_scores
    from skyduel.runner.members import learned_name

    final = directory.config.generations
    scores = merged_scores(baseline_scores(directory.outcomes.frame, learned_name(Role.PURSUER, final),
                                           learned_name(Role.EVADER, final)))
    print(f"finished in {seconds / 60:.1f} min (this session): {directory.root}")
    for row in scores.itertuples(index=False):
        print(f"  {row.role:8s} vs {row.opponent:14s} win rate {row.win_rate:.2f} ({row.episodes} episodes)")
    from skyduel.reports.agents import hardening_curve
    from skyduel.runner.hardening import hardened_records

    for role, record in hardened_records(directory.root).items():
        mixture = ", ".join(f"{name} {p:.2f}" for name, p in zip(record["members"], record["probabilities"],
                                                                  strict=True) if p >= 0.005)
        curve = hardening_curve(record["hardening"]["rounds"])[0]
        print(f"  hardened {role} agent: {mixture} (its hardening exploiters won {curve}): "
              f"{directory.root / 'agents' / (role + '-hardened')}")
    report = directory.report_folder / "report.md"
    if report.is_file():
        print(f"report: {report} (and report.html)")
