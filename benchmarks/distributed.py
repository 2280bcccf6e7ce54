"""Benchmark: a 13 x 13 matchup evaluation (quadrotor game) locally vs through Ray, Ray's per-task cost,
and the speed-up projected for 8 machines from the measured per-task costs.

    OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/distributed.py            # 600
    OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/distributed.py --episodes 8

Populations are handcrafted policies under 13 names per role (FRPN / pure pursuit vs hover, circle,
lemniscate, APF, trajectories), training conditions (randomized spawn and dynamics). Both executors get
the same chunks; the script checks that the two tables are identical.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import math
import os
import platform
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pandas as pd

PURSUERS = ("frpn", "pure_pursuit")
EVADERS = ("hover", "circle", "lemniscate", "apf", "trajectories")


@dataclasses.dataclass(frozen=True)
class Timed:
    """Job function wrapper that also returns the seconds the job computed on its worker."""

    fn: Callable[[Any], Any]
    copy_job: bool = False

    def __call__(self, job: Any) -> tuple[Any, float]:
        """Run the job (on a private copy if ``copy_job``, as a worker gets one) and time it."""
        start = time.perf_counter()
        result = self.fn(copy.deepcopy(job) if self.copy_job else job)
        return result, time.perf_counter() - start


class TimingExecutor:
    """Wraps an executor and records each job's compute seconds."""

    def __init__(self, inner: Any, copy_jobs: bool = False) -> None:
        """Keep the wrapped executor; ``copy_jobs`` gives each in-process job its own policies, as a
        worker process gets (stateful policies are sized by the chunk that first uses them)."""
        self.inner = inner
        self.copy_jobs = copy_jobs
        self.seconds: list[float] = []

    def map(self, fn: Callable[[Any], Any], jobs: Sequence[Any]) -> list[Any]:
        """Map through the inner executor, keeping per-job compute times."""
        pairs = self.inner.map(Timed(fn, self.copy_jobs), jobs)
        self.seconds += [seconds for _, seconds in pairs]
        return [result for result, _ in pairs]


def _noop(job: Any) -> Any:
    """An empty task."""
    return job


def _import_game(_: Any) -> int:
    """Warm a worker: import the game, the oracles and the engine."""
    import skyduel.egta.evaluation
    import skyduel.game.matchups
    import skyduel.oracles  # noqa: F401

    return os.getpid()


def _populations(size: int) -> dict[str, Any]:
    """``size`` pursuers and ``size`` evaders, fresh handcrafted policies under distinct names."""
    from skyduel import oracles

    policies = {f"P{k:02d}": oracles.make_policy(PURSUERS[k % len(PURSUERS)]) for k in range(size)}
    policies.update({f"E{k:02d}": oracles.make_policy(EVADERS[k % len(EVADERS)]) for k in range(size)})
    return policies


def _evaluate(executor: Any, size: int, episodes: int, max_games: int, seed: int) -> tuple[Any, float]:
    """Fill a size x size game with ``episodes`` per matchup; return the game and the wall time."""
    from skyduel.egta import EmpiricalGame, evaluate_missing
    from skyduel.game import PURSUIT_EVASION, pursuit_evasion_player

    policies = _populations(size)
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for name, policy in policies.items():
        game.add_member(name=name, role=str(policy.role), kind="handcrafted")
    play = pursuit_evasion_player(condition="training")
    start = time.perf_counter()
    evaluate_missing(game, play, policies, episodes=episodes, seed=seed, max_games=max_games,
                     executor=executor)
    return game, time.perf_counter() - start


def _sorted(frame: pd.DataFrame) -> pd.DataFrame:
    """Entries in a canonical order."""
    return frame.sort_values(["pursuer", "evader"]).reset_index(drop=True)


def _parse() -> argparse.Namespace:
    """Command-line options."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=13, help="members per population (default 13)")
    parser.add_argument("--episodes", type=int, default=600, help="episodes per matchup (default 600)")
    parser.add_argument("--workers", type=int, default=2, help="Ray CPUs on this machine (default 2)")
    parser.add_argument("--chunks-per-worker", type=int, default=2, help="evaluation jobs per worker")
    parser.add_argument("--machines", type=int, default=8, help="cluster size of the projection")
    parser.add_argument("--overhead-tasks", type=int, default=200, help="empty tasks timed for overhead")
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def _measure_ray(args: argparse.Namespace, max_games: int) -> dict[str, Any]:
    """Start a local Ray instance of ``args.workers`` CPUs; time the evaluation and empty tasks."""
    from skyduel.distributed import RayExecutor

    start = time.perf_counter()
    with RayExecutor(local_num_cpus=args.workers) as executor:
        started = time.perf_counter() - start
        start = time.perf_counter()
        executor.map(_import_game, list(range(2 * args.workers)))
        warm = time.perf_counter() - start
        timer = TimingExecutor(executor)
        game, seconds = _evaluate(timer, args.size, args.episodes, max_games, args.seed)
        start = time.perf_counter()
        executor.map(_noop, list(range(args.overhead_tasks)))
        amortized = (time.perf_counter() - start) / args.overhead_tasks
        start = time.perf_counter()
        for job in range(20):
            executor.map(_noop, [job])
        latency = (time.perf_counter() - start) / 20
    return {"game": game, "seconds": seconds, "compute": float(np.sum(timer.seconds)), "start": started,
            "warm": warm, "amortized": amortized, "latency": latency}


def main() -> None:
    """Run the benchmark and print what it measured."""
    args = _parse()
    import torch

    torch.set_num_threads(1)
    from skyduel.egta.executor import LocalExecutor

    games = args.size * args.size * args.episodes
    max_games = max(args.episodes, math.ceil(games / (args.workers * args.chunks_per_worker)))
    print(f"machine: {platform.processor() or platform.machine()}, os.cpu_count()={os.cpu_count()} "
          f"(shared with other work: timings measured under load)")
    print(f"evaluation: {args.size} x {args.size} matchups x {args.episodes} episodes = {games} games, "
          f"chunks of <= {max_games} games")
    whole_timer = TimingExecutor(LocalExecutor(), copy_jobs=True)
    _, whole_seconds = _evaluate(whole_timer, args.size, args.episodes, games, args.seed)
    print(f"local executor, one chunk:  {whole_seconds:8.2f} s wall "
          f"({whole_seconds / games * 1e3:.3f} ms/game)")
    local_timer = TimingExecutor(LocalExecutor(), copy_jobs=True)
    local_game, local_seconds = _evaluate(local_timer, args.size, args.episodes, max_games, args.seed)
    tasks = len(local_timer.seconds)
    print(f"local executor, {tasks} chunks: {local_seconds:8.2f} s wall "
          f"({local_seconds / games * 1e3:.3f} ms/game)")
    ray = _measure_ray(args, max_games)
    print(f"ray start (local, {args.workers} CPUs): {ray['start']:.2f} s; worker warm-up {ray['warm']:.2f} s")
    print(f"ray executor, {args.workers} workers, {tasks} chunks: {ray['seconds']:8.2f} s wall (speed-up "
          f"{local_seconds / ray['seconds']:.2f}x over the same chunks locally; task compute "
          f"{ray['compute']:.2f} s in total)")
    identical = _sorted(local_game.entries()).equals(_sorted(ray["game"].entries()))
    print(f"tables identical: {identical}")
    print(f"ray overhead per task: {ray['amortized'] * 1e3:.2f} ms amortized over {args.overhead_tasks} "
          f"empty tasks, {ray['latency'] * 1e3:.2f} ms round trip of one task")
    _project(args, games, (games, whole_seconds), (games / tasks, local_seconds / tasks), tasks, ray)


def _project(args: argparse.Namespace, games: int, whole: tuple[float, float], chunk: tuple[float, float],
             tasks: int, ray: dict[str, Any]) -> None:
    """Print the 13 x 13 x 600 time projected for ``args.machines`` machines from per-task costs.

    A chunk of G games costs about ``a + b G`` (a: the per-step overhead of one vectorized pass, paid
    once per chunk; b: the cost per game), fitted to the one-chunk and the chunked local runs.
    """
    slope = (whole[1] - chunk[1]) / max(whole[0] - chunk[0], 1e-9)
    fixed = max(chunk[1] - slope * chunk[0], 0.0)
    cost = max((ray["seconds"] * args.workers - ray["compute"]) / tasks, ray["amortized"])
    full_games = args.size * args.size * 600
    engine_chunk = max(16_384 // 600, 1) * 600  # the engine's default max_games, whole matchups
    local_chunks = [min(engine_chunk, full_games - start) for start in range(0, full_games, engine_chunk)]
    local_full = sum(fixed + slope * size for size in local_chunks)
    workers = args.machines * args.workers
    per_worker = math.ceil(args.size * args.size / workers) * 600
    cluster_full = fixed + slope * per_worker + cost
    print(f"per chunk: {fixed:.2f} s fixed + {slope * 1e3:.3f} ms/game (fit); Ray cost per task {cost:.3f} s "
          f"((wall x workers - compute) / tasks, at least the empty-task cost)")
    print(f"projection, {args.size} x {args.size} x 600: one machine, one worker, engine chunks of "
          f"{engine_chunk} games: {local_full:.0f} s; {args.machines} machines x {args.workers} workers, "
          f"one chunk of {per_worker} games each: {cluster_full:.0f} s -> speed-up "
          f"{local_full / cluster_full:.1f}x (excludes cluster start and worker warm-up)")


if __name__ == "__main__":
    main()
