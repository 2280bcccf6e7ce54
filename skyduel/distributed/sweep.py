"""Sweeps: a grid over (method, seed, gamma_h, eta_h, any run-config field) of normal run directories.

A sweep file (TOML) has a ``[sweep]`` table (name, out, optional base config file, per-run resources), a
``[grid]`` table of lists and an optional ``[base]`` table of run-config fields; see docs/distributed.md.
Every grid point is one run directory ``<out>/<point name>``, started or resumed by ``run_point``, which
is the body of one executor job (one Ray task per run on a cluster). Finished runs are skipped, so a
sweep is resumable run by run. With ``share_pretraining = true`` in ``[sweep]``, the points of one seed
whose generation 0 would be the same (``skyduel.runner.fork``: the grid varies only the method, its Hedge
parameters, later budgets or the evaluation) train it once: the first such point runs in full, and the
others fork its generation 0 (``SweepPoint.fork_from``), so they run after it.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from skyduel import config as config_io
from skyduel.errors import ConfigError, SkyduelError
from skyduel.meta_solvers import get as get_meta_solver
from skyduel.runner.config import RunConfig, load_run_config, method_preset

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 only
    import tomli as tomllib

__all__ = ["HEDGE_ALIASES", "Sweep", "SweepPoint", "load_sweep", "point_status", "run_point",
           "share_pretraining", "total_steps"]

HEDGE_ALIASES = {"gamma_h": "gamma", "eta_h": "eta"}
"""Grid keys for the Hedge meta-solver's parameters (eq. 2); they apply to Hedge methods only."""
_SWEEP_KEYS = {"name", "out", "base", "report", "num_cpus", "num_gpus", "max_retries", "share_pretraining"}


@dataclasses.dataclass(frozen=True)
class SweepPoint:
    """One run of a sweep: its name, grid values, resolved config and run directory."""

    name: str
    values: dict[str, Any]
    config: RunConfig
    out: Path
    report: bool = True
    fork_from: Path | None = None
    """The run directory whose generation 0 this run forks (``share_pretraining``), or None."""


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A loaded sweep: its runs and the resources each run's task reserves."""

    name: str
    out: Path
    points: tuple[SweepPoint, ...]
    num_cpus: float = 1.0
    num_gpus: float = 0.0
    max_retries: int = 3


def _set_dotted(mapping: dict[str, Any], dotted: str, value: Any) -> None:
    """Set ``mapping[a][b]... = value`` for ``dotted`` = ``a.b...``, creating tables on the way."""
    *parents, leaf = dotted.split(".")
    for key in parents:
        child = mapping.setdefault(key, {})
        if not isinstance(child, dict):
            raise ConfigError(f"grid.{dotted}: {key!r} is not a table in the base config")
        mapping = child
    mapping[leaf] = value


def _label(value: Any) -> str:
    """Short file-name-safe text of a grid value."""
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return "".join(char if char.isalnum() or char in "._" else "_" for char in text)


def _point(base: dict[str, Any], values: dict[str, Any]) -> tuple[str, dict[str, Any], RunConfig]:
    """Resolve one grid combination: its name, the values that apply and its run config."""
    mapping = copy.deepcopy(base)
    chosen = values.get("method")
    method = method_preset(chosen) if chosen is not None else RunConfig.from_mapping(mapping).method
    hedge = method.meta_solver.name == "hedge"
    applied = {key: value for key, value in values.items() if hedge or key not in HEDGE_ALIASES}
    params = {HEDGE_ALIASES[key]: value for key, value in applied.items() if key in HEDGE_ALIASES}
    solver = get_meta_solver(method.meta_solver.name, **{**config_io.to_dict(method.meta_solver), **params})
    mapping["method"] = config_io.to_dict(dataclasses.replace(method, meta_solver=solver))
    for key, value in applied.items():
        if key not in ("method", *HEDGE_ALIASES):
            _set_dotted(mapping, key, value)
    config = RunConfig.from_mapping(mapping)
    parts = [method.name]
    parts += [f"{'g' if key == 'gamma_h' else 'e'}{_label(applied[key])}" for key in HEDGE_ALIASES
              if key in applied]
    parts += [f"{key.split('.')[-1]}{_label(value)}" for key, value in applied.items()
              if key not in ("method", "seed", *HEDGE_ALIASES)]
    parts.append(f"seed{config.seed}")
    return "-".join(parts), applied, config


def load_sweep(path: str | Path, out: str | Path | None = None) -> Sweep:
    """Load a sweep file; ``out`` overrides ``sweep.out``. Points differing only in Hedge parameters of a
    non-Hedge method collapse into one run."""
    path = Path(path)
    data = config_io.read_toml(path, label="sweep file")
    unknown = set(data) - {"sweep", "grid", "base"}
    if unknown:
        raise ConfigError(f"{path}: unknown tables {', '.join(sorted(unknown))} (known: sweep, grid, base)")
    for table in ("sweep", "grid", "base"):
        if not isinstance(data.get(table, {}), dict):
            raise ConfigError(f"{path}: {table} must be a table ([{table}]), got "
                              f"{type(data[table]).__name__}")
    header = dict(data.get("sweep", {}))
    _check_header(path, header)
    extra = set(header) - _SWEEP_KEYS
    if extra:
        raise ConfigError(f"{path}: unknown sweep keys {', '.join(sorted(extra))}; "
                          f"known: {', '.join(sorted(_SWEEP_KEYS))}")
    base: dict[str, Any] = {}
    if "base" in header:
        base_file = (path.parent / header["base"]).resolve()
        base = tomllib.loads(load_run_config(base_file).to_toml())
    base = _merge(base, data.get("base", {}))
    grid = data.get("grid", {})
    if not isinstance(grid, dict) or not grid:
        raise ConfigError(f"{path}: [grid] needs at least one key with a list of values")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"grid.{key}: must be a non-empty list, got {values!r}")
    name = str(header.get("name", path.stem))
    root = Path(out) if out is not None else Path(header.get("out", Path("runs") / name))
    report = bool(header.get("report", True))
    points: dict[str, SweepPoint] = {}
    keys = list(grid)
    for combination in itertools.product(*(grid[key] for key in keys)):
        try:
            point_name, applied, config = _point(base, dict(zip(keys, combination, strict=True)))
        except SkyduelError as error:
            text = error.args[0] if error.args else str(error)
            raise ConfigError(f"{path}: grid point {dict(zip(keys, combination, strict=True))}: {text}") \
                from error
        points.setdefault(point_name, SweepPoint(point_name, applied, config, root / point_name, report))
    num_cpus = float(header.get("num_cpus", 1.0))
    num_gpus = float(header.get("num_gpus", 0.0))
    max_retries = int(header.get("max_retries", 3))
    if num_cpus < 0 or num_gpus < 0 or max_retries < -1:
        raise ConfigError(f"{path}: sweep.num_cpus/num_gpus must be >= 0 and max_retries >= -1")
    found = list(points.values())
    if header.get("share_pretraining", False):
        found = share_pretraining(found)
    return Sweep(name, root, tuple(found), num_cpus, num_gpus, max_retries)


def share_pretraining(points: list[SweepPoint]) -> list[SweepPoint]:
    """Give each point the first earlier point whose generation 0 it can fork (``fork_from``); the points
    that train their own come first, in their order, then the forks."""
    from skyduel.runner.fork import allowed_fork_differences

    roots: list[SweepPoint] = []
    forks: list[SweepPoint] = []
    for point in points:
        for root in roots:
            try:
                allowed_fork_differences(root.config, point.config, 0)
            except ConfigError:
                continue
            forks.append(dataclasses.replace(point, fork_from=root.out))
            break
        else:
            roots.append(point)
    return roots + forks


_HEADER_TYPES = {"name": str, "out": str, "base": str, "report": bool, "num_cpus": float, "num_gpus": float,
                 "max_retries": int, "share_pretraining": bool}


def _check_header(path: Path, header: dict[str, Any]) -> None:
    """Raise ``ConfigError`` naming a ``[sweep]`` key whose value has the wrong type or is not finite."""
    for key, kind in _HEADER_TYPES.items():
        if key not in header:
            continue
        value = header[key]
        if kind is float:
            ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        elif kind is int:
            ok = isinstance(value, int) and not isinstance(value, bool)
        else:
            ok = isinstance(value, kind)
        if not ok:
            expected = {str: "a string", bool: "true or false", float: "a finite number", int: "an integer"}
            raise ConfigError(f"{path}: sweep.{key} must be {expected[kind]}, got {value!r}")


def _merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Deep-merge run-config tables (``overrides`` wins)."""
    merged = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict) and key != "method":
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def total_steps(point: SweepPoint) -> int:
    """Steps of a complete run: mixture + train per role and generation, final evaluation, agents, report."""
    return 4 * (point.config.generations + 1) + 2 + int(point.report)


def _completed(point: SweepPoint) -> list[str]:
    """Steps recorded in the run's ``progress.json`` (empty when it does not exist)."""
    from skyduel.runner.progress import Progress

    path = point.out / "progress.json"
    return list(Progress(path).completed) if path.is_file() else []


def point_status(point: SweepPoint) -> tuple[int, int, str | None]:
    """Return (completed steps, total steps, last completed step) of one run."""
    completed = _completed(point)
    return len(completed), total_steps(point), completed[-1] if completed else None


def _can_fork(point: SweepPoint) -> bool:
    """True when the point shares another's pretraining and that run has finished generation 0."""
    from skyduel.runner.fork import finished_through
    from skyduel.runner.progress import Progress

    if point.fork_from is None or not (point.fork_from / "progress.json").is_file():
        return False
    return finished_through(Progress(point.fork_from / "progress.json"), 0)


def _only_empty_folders(root: Path) -> bool:
    """True when ``root`` holds no files (a run killed while creating its directory)."""
    return not any(path.is_file() for path in root.rglob("*"))


def run_point(point: SweepPoint, log: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Start or resume one sweep run to its end; return a summary (the body of one executor job)."""
    from skyduel.runner import resume_run, start_run

    start = time.perf_counter()
    done, total, _ = point_status(point)
    if done >= total:
        return {"name": point.name, "status": "finished", "steps": done, "total": total, "seconds": 0.0}
    try:
        if (point.out / "config.toml").is_file():
            resume_run(point.out, point.config, report=point.report, log=log)
        else:
            if point.out.exists() and _only_empty_folders(point.out):
                shutil.rmtree(point.out)
            if _can_fork(point):
                from skyduel.runner.fork import fork_run

                fork_run(point.fork_from, point.config, point.out, 0)
                resume_run(point.out, point.config, report=point.report, log=log)
            else:  # no source, or its generation 0 failed: the run trains its own
                start_run(point.config, point.out, report=point.report, log=log)
    except Exception as error:  # one failed run must not stop the others; Ray retries worker deaths
        return {"name": point.name, "status": f"failed: {type(error).__name__}: {error}",
                "steps": point_status(point)[0], "total": total, "seconds": time.perf_counter() - start}
    return {"name": point.name, "status": "finished", "steps": point_status(point)[0], "total": total,
            "seconds": time.perf_counter() - start}
