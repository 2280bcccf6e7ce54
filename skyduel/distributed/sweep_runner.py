"""Running a sweep's runs as concurrent executor jobs, with per-run progress read from each run directory."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from skyduel.distributed.ray_executor import RayExecutor
from skyduel.distributed.sweep import Sweep, SweepPoint, point_status, run_point
from skyduel.egta.executor import Executor, LocalExecutor

__all__ = ["format_status", "run_sweep"]


def format_status(point: SweepPoint) -> str:
    """One progress line of a run: ``name  done/total  last step``."""
    done, total, last = point_status(point)
    state = "finished" if done >= total else (last or "not started")
    return f"{point.name:40s} {done:3d}/{total:<3d} {state}"


def _run_on_ray(sweep: Sweep, points: list[SweepPoint], executor: RayExecutor, echo: Callable[[str], None],
                poll_seconds: float) -> list[dict[str, Any]]:
    """Submit one Ray task per run and print each run's progress whenever it changes."""
    view = executor.options(num_cpus=sweep.num_cpus, num_gpus=sweep.num_gpus, max_retries=sweep.max_retries)
    references = view.submit(run_point, points)
    pending = list(references)
    shown: dict[str, str] = {}
    while pending:
        _, pending = executor.wait(pending, timeout=poll_seconds)
        for point in points:
            line = format_status(point)
            if shown.get(point.name) != line:
                shown[point.name] = line
                echo(line)
    results = []
    for point, reference in zip(points, references, strict=True):
        try:
            results.append(executor.get(reference))
        except Exception as error:  # retries exhausted (worker kept dying) or an infrastructure failure
            results.append({"name": point.name, "status": f"failed: {type(error).__name__}: {error}",
                            "steps": point_status(point)[0], "total": point_status(point)[1],
                            "seconds": float("nan")})
    return results


def _waves(points: list[SweepPoint]) -> list[list[SweepPoint]]:
    """The runs that train their own pretraining, then those that fork another's (which wait for it)."""
    waves = [[point for point in points if point.fork_from is None],
             [point for point in points if point.fork_from is not None]]
    return [wave for wave in waves if wave]


def run_sweep(sweep: Sweep, executor: Executor | None = None, *, only: list[str] | None = None,
              echo: Callable[[str], None] = print, poll_seconds: float = 5.0) -> list[dict[str, Any]]:
    """Run every unfinished run of ``sweep`` (or the ``only`` names) and return one summary per run.

    On a ``RayExecutor`` every run is a concurrent task reserving the sweep's ``num_cpus``/``num_gpus``
    and retried up to ``max_retries`` times if its worker dies (the retry resumes the run directory).
    On the local executor runs go one after another, printing each completed step.
    """
    executor = executor or LocalExecutor()
    points = list(sweep.points)
    if only:
        names = {point.name for point in points}
        missing = sorted(set(only) - names)
        if missing:
            from skyduel.errors import UnknownNameError

            raise UnknownNameError(f"no runs named {', '.join(missing)} in sweep {sweep.name}; "
                                   f"known: {', '.join(sorted(names))}")
        points = [point for point in points if point.name in set(only)]
    start = time.perf_counter()
    if isinstance(executor, RayExecutor):
        results = [result for wave in _waves(points)
                   for result in _run_on_ray(sweep, wave, executor, echo, poll_seconds)]
    elif isinstance(executor, LocalExecutor):
        results = []
        for point in points:
            echo(f"{point.name}: {format_status(point).split(maxsplit=1)[1]}")
            results.append(run_point(point, log=lambda line, name=point.name: echo(f"[{name}] {line}")))
    else:
        results = [result for wave in _waves(points) for result in executor.map(run_point, wave)]
    for result in results:
        echo(f"{result['name']:40s} {result['steps']:3d}/{result['total']:<3d} {result['status']} "
             f"({result['seconds']:.1f} s)")
    echo(f"sweep {sweep.name}: {sum(r['status'] == 'finished' for r in results)}/{len(results)} runs "
         f"finished in {time.perf_counter() - start:.1f} s")
    return results
