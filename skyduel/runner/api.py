"""Starting and resuming runs: the functions behind ``skyduel run``.

Both hold the run directory's write lock (``skyduel.runner.lock``) for the whole run, so a second writer
is refused with the holder named. ``start_run`` checks everything the run needs first
(``skyduel.runner.preflight``) and builds the world before anything of the run is written: a run that
cannot start leaves nothing behind. ``resume_run`` checks every file the remaining steps need
(``skyduel.runner.integrity``) before it writes anything.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

from skyduel.io import atomic_write_with
from skyduel.runner.config import RunConfig
from skyduel.runner.integrity import check_run_files
from skyduel.runner.lock import RunLock
from skyduel.runner.loop import GenerationLoop
from skyduel.runner.preflight import check_run
from skyduel.runner.rollouts import representative_rollouts
from skyduel.runner.rundir import RunDirectory
from skyduel.runner.world import World, make_world

__all__ = ["default_run_name", "resume_run", "start_run"]


def default_run_name(config: RunConfig) -> Path:
    """Return ``runs/<method>-seed<seed>``."""
    return Path("runs") / f"{config.method.name}-seed{config.seed}"


def _execute(directory: RunDirectory, world: World, report: bool, bar: bool,
             log: Callable[[str], None] | None) -> RunDirectory:
    """Run the remaining steps of ``directory``."""
    loop = GenerationLoop(directory, world, log=log)

    def build_report() -> None:
        from skyduel.runner.summary import write_run_report

        rollouts = representative_rollouts(loop, world)
        atomic_write_with(directory.report_folder / "tables" / "rollouts.parquet",
                          lambda path: rollouts.to_parquet(path, index=False))
        write_run_report(directory.root)

    loop.run(report=build_report if report else None, bar=bar)
    return directory


def _missing_folders(path: Path) -> list[Path]:
    """The folders of ``path`` (itself included) that do not exist yet, innermost first."""
    missing = []
    while not path.exists() and path.parent != path:
        missing.append(path)
        path = path.parent
    return missing


def _remove_created(root: Path, created: list[Path], before: set[Path]) -> None:
    """Undo a failed start: remove what it wrote in ``root`` (absent from ``before``) and the folders it made
    (``created``, innermost first, ``root`` itself first when it did not exist)."""
    if root.is_dir():
        for path in set(root.iterdir()) - before:  # only this call wrote there (it held the lock)
            if path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
    for folder in created:
        if folder.is_dir() and not any(folder.iterdir()):
            folder.rmdir()


def start_run(config: RunConfig, out: str | Path, *, world: World | None = None, report: bool = True,
              bar: bool = False, log: Callable[[str], None] | None = None) -> RunDirectory:
    """Create the run directory ``out`` for ``config`` (refusing an existing run) and run it to the end.

    Everything the run needs is checked first (``check_run``); if the run cannot start, the folders this
    call created are removed again. Once the first step runs, the directory stays (``resume_run``).
    """
    out = Path(out)
    check_run(config, out)
    created = _missing_folders(out)
    before = set(out.iterdir()) if out.is_dir() else set()
    lock = RunLock(out, "skyduel run")
    try:
        lock.acquire()
        world = world or make_world(config, out / "members", progress=bar)
        directory = RunDirectory.create(out, config)
    except BaseException:
        if lock.info is not None:  # only a start that holds the lock removes what it created
            lock.release()
            _remove_created(out, created, before)
        raise
    try:
        return _execute(directory, world, report, bar, log)
    finally:
        lock.release()


def resume_run(out: str | Path, config: RunConfig | None = None, *, world: World | None = None,
               report: bool = True, bar: bool = False,
               log: Callable[[str], None] | None = None) -> RunDirectory:
    """Continue the run in ``out`` from its last completed step (``config`` must match if given).

    Refused while another process writes ``out``; every file the resume depends on is checked before
    anything is written, and a broken one is named with what to do.
    """
    directory = RunDirectory.open(out, config)
    check_run(directory.config, out, new=False)
    with RunLock(out, "skyduel run --resume"):
        directory = RunDirectory.open(out, config)  # read again under the lock
        check_run_files(directory)
        directory.clear_staging()
        world = world or make_world(directory.config, directory.root / "members", progress=bar)
        return _execute(directory, world, report, bar, log)
