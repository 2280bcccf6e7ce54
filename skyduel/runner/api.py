"""Starting and resuming runs: the functions behind ``skyduel run``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from skyduel.io import atomic_write_with
from skyduel.runner.backend import Backend, make_backend
from skyduel.runner.config import RunConfig
from skyduel.runner.loop import GenerationLoop
from skyduel.runner.rollouts import representative_rollouts
from skyduel.runner.rundir import RunDirectory

__all__ = ["default_run_name", "resume_run", "start_run"]


def default_run_name(config: RunConfig) -> Path:
    """Return ``runs/<method>-seed<seed>``."""
    return Path("runs") / f"{config.method.name}-seed{config.seed}"


def _execute(directory: RunDirectory, backend: Backend | None, report: bool, bar: bool,
             log: Callable[[str], None] | None) -> RunDirectory:
    """Run the remaining steps of ``directory``."""
    backend = backend or make_backend(directory.config, directory.root / "members", progress=bar)
    loop = GenerationLoop(directory, backend, log=log)

    def build_report() -> None:
        from skyduel.egta.reports import build_report as write_report

        rollouts = representative_rollouts(loop, backend)
        atomic_write_with(directory.report_folder / "tables" / "rollouts.parquet",
                          lambda path: rollouts.to_parquet(path, index=False))
        write_report(directory.root)

    loop.run(report=build_report if report else None, bar=bar)
    return directory


def start_run(config: RunConfig, out: str | Path, *, backend: Backend | None = None, report: bool = True,
              bar: bool = False, log: Callable[[str], None] | None = None) -> RunDirectory:
    """Create the run directory ``out`` for ``config`` (refusing an existing run) and run it to the end."""
    directory = RunDirectory.create(out, config)
    return _execute(directory, backend, report, bar, log)


def resume_run(out: str | Path, config: RunConfig | None = None, *, backend: Backend | None = None,
               report: bool = True, bar: bool = False,
               log: Callable[[str], None] | None = None) -> RunDirectory:
    """Continue the run in ``out`` from its last completed step (``config`` must match if given)."""
    directory = RunDirectory.open(out, config)
    return _execute(directory, backend, report, bar, log)
