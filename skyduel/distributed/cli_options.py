"""Shared ``--executor local|process|ray`` / ``--ray-address`` options for the evaluate, run and sweep verbs.

``add_executor_arguments(parser)`` adds the options; ``make_executor(args)`` returns the executor they
describe (Ray is imported only when asked for); ``make_run_world(args, run_root, config)`` returns the
world ``skyduel run`` should pass to ``start_run``/``resume_run`` (None: the runner's own, in-process).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from skyduel.egta.executor import Executor, LocalExecutor, ProcessExecutor
from skyduel.errors import ConfigError

__all__ = ["EXECUTORS", "add_executor_arguments", "available_cores", "close_executor", "executor_name",
           "make_executor", "make_run_world", "worker_count"]

EXECUTORS = ("local", "process", "ray")


def available_cores() -> int:
    """CPU cores this process may run on (its affinity mask where the OS has one)."""
    affinity = getattr(os, "sched_getaffinity", None)
    return len(affinity(0)) if callable(affinity) else (os.cpu_count() or 1)


def add_executor_arguments(parser: argparse.ArgumentParser, auto_workers: bool = False) -> None:
    """Add ``--executor``, ``--ray-address``, ``--workers``, ``--task-cpus``, ``--task-gpus``,
    ``--chunk-size`` and ``--shared-fs`` to ``parser``.

    With ``auto_workers`` (``skyduel run``) the default is a pool of ``min(2, available cores)`` worker
    processes when that is more than one, and in-process execution otherwise."""
    group = parser.add_argument_group("execution (see docs/distributed.md)")
    default = ("process with --workers min(2, cores) when 2 cores are available, else local"
               if auto_workers else "local")
    group.add_argument("--executor", choices=EXECUTORS, default=None,
                       help=f"where jobs run: local (in this process), process (a pool on this machine) or "
                            f"ray (a Ray cluster; needs pip install 'skyduel[ray]'); default: {default}")
    group.add_argument("--ray-address", metavar="ADDR", default=None,
                       help="Ray cluster to join: 'auto' (the one `ray start` runs here) or HOST:PORT; "
                            "implies --executor ray; without it a local Ray instance is started")
    group.add_argument("--workers", type=int, default=None,
                       help="process pool size (--executor process; default " +
                            ("min(2, available cores); 1 runs everything in this process)"
                             if auto_workers else "2)"))
    parser.set_defaults(auto_workers=auto_workers)
    group.add_argument("--task-cpus", type=float, default=None,
                       help="CPUs each Ray task reserves (default 1; sweeps: the file's sweep.num_cpus)")
    group.add_argument("--task-gpus", type=float, default=None,
                       help="GPUs each Ray task reserves, fractions allowed (default 0; sweeps: the "
                            "file's sweep.num_gpus)")
    group.add_argument("--chunk-size", type=int, default=4,
                       help="matchups per evaluation job (default %(default)s)")
    group.add_argument("--shared-fs", action="store_true",
                       help="workers read member folders from the run directory (a path every node sees) "
                            "instead of receiving them with each job")


def worker_count(args: argparse.Namespace) -> int:
    """The process pool size the arguments ask for (``--workers``, else the verb's default)."""
    workers = getattr(args, "workers", None)
    if workers is None:
        return min(2, available_cores()) if getattr(args, "auto_workers", False) else 2
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"--workers: must be an integer >= 1, got {workers!r}")
    return workers


def executor_name(args: argparse.Namespace) -> str:
    """The executor the arguments ask for (``--ray-address`` alone means ray; for ``skyduel run`` no
    option means a process pool when it gets more than one worker)."""
    name = getattr(args, "executor", None)
    address = getattr(args, "ray_address", None)
    if name is None:
        if address:
            return "ray"
        if getattr(args, "auto_workers", False) and worker_count(args) > 1:
            return "process"
        return "local"
    if address and name != "ray":
        raise ConfigError(f"--ray-address needs --executor ray (got --executor {name})")
    return name


def make_executor(args: argparse.Namespace) -> Executor:
    """Return the executor the arguments describe; close it with ``close_executor`` when done."""
    name = executor_name(args)
    if name == "local":
        return LocalExecutor()
    if name == "process":
        # skyduel run (the verb with automatic workers) shows its workers' training unless --quiet
        progress = bool(getattr(args, "auto_workers", False)) and not getattr(args, "quiet", False)
        return ProcessExecutor(max_workers=worker_count(args), progress=progress)
    from skyduel.distributed.ray_executor import RayExecutor

    cpus = getattr(args, "task_cpus", None)
    gpus = getattr(args, "task_gpus", None)
    return RayExecutor(getattr(args, "ray_address", None), num_cpus=1.0 if cpus is None else cpus,
                       num_gpus=0.0 if gpus is None else gpus)


def close_executor(executor: Any) -> None:
    """Shut down what ``make_executor`` started (a process pool, a local Ray instance)."""
    close = getattr(executor, "close", None)
    if callable(close):
        close()


def make_run_world(args: argparse.Namespace, run_root: str | Path, config: Any = None) -> Any:
    """World for ``start_run``/``resume_run`` of the run in ``run_root``: None for ``--executor local``
    (the runner builds its own), else an ``ExecutorWorld`` over the chosen executor; ``config`` None
    means the config stored in ``run_root``. Close it with ``close_executor(world.executor)``."""
    if executor_name(args) == "local":
        return None
    from skyduel.distributed.executor_world import ExecutorWorld
    from skyduel.runner import load_run_config

    root = Path(run_root)
    if config is None:
        config = load_run_config(root / "config.toml")
    return ExecutorWorld(config, root / "members", make_executor(args),
                           chunk_size=getattr(args, "chunk_size", 4),
                           shared_filesystem=getattr(args, "shared_fs", False))
