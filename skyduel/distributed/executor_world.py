"""``ExecutorWorld``: the runner's ``World`` with training and evaluation run as executor jobs.

Evaluation is split into chunks of matchups; each chunk is one job that builds the configured world
on the worker and evaluates its pairs. Matchup seeds depend only on the step seed and the pair names, so
the concatenated rows equal a local evaluation exactly, whatever the chunking or the worker. Training
jobs return the files they wrote; the driver writes them into the run directory, so a retried job
leaves exactly one result. ``train_all`` trains several independent oracles (both roles of one
asynchronous multi-stage generation) as parallel jobs.
"""

from __future__ import annotations

import contextlib
import dataclasses
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from skyduel.distributed.artifacts import (
    FolderFiles,
    MemberFiles,
    pack_members,
    unpack_folder,
    unpack_members,
)
from skyduel.egta.executor import Executor, LocalExecutor, ProcessExecutor
from skyduel.errors import ConfigError
from skyduel.policy import Role
from skyduel.runner.config import RunConfig
from skyduel.runner.members import Member
from skyduel.runner.world import Rollout, TrainRequest, World, make_world, train_all, train_one

__all__ = ["EvaluateJob", "ExecutorWorld", "TrainJob", "TrainRequest", "evaluate_job", "process_world",
           "train_all", "train_job"]


@dataclasses.dataclass(frozen=True)
class EvaluateJob:
    """One chunk of matchups to evaluate on a worker."""

    config: RunConfig
    pairs: tuple[tuple[Member, Member], ...]
    episodes: int
    condition: str
    seed: int
    members: MemberFiles
    members_root: str | None = None  # shared-filesystem mode: read members here instead of ``members``


@dataclasses.dataclass(frozen=True)
class TrainJob:
    """One oracle to train on a worker; its files come back in the result."""

    config: RunConfig
    request: TrainRequest
    members: MemberFiles
    members_root: str | None = None


def _worker_world(config: RunConfig, members: MemberFiles, members_root: str | None,
                    scratch: Path, progress: bool = False) -> World:
    """Build the configured world on a worker over shipped (or shared) member folders."""
    if members_root is not None:
        return make_world(config, Path(members_root), progress=progress)
    unpack_members(members, scratch / "members")
    return make_world(config, scratch / "members", progress=progress)


def evaluate_job(job: EvaluateJob) -> pd.DataFrame:
    """Evaluate one chunk on this worker and return its outcome rows (no side effects)."""
    with tempfile.TemporaryDirectory(prefix="skyduel-eval-") as scratch:
        world = _worker_world(job.config, job.members, job.members_root, Path(scratch))
        return world.evaluate(list(job.pairs), job.episodes, job.condition, job.seed)


def train_job(job: TrainJob) -> tuple[pd.DataFrame, FolderFiles]:
    """Train one oracle on this worker; return its log and the files it wrote (no side effects)."""
    from skyduel.distributed.artifacts import pack_folder
    from skyduel.progress import progress_label, relay_installed

    request = job.request
    with tempfile.TemporaryDirectory(prefix="skyduel-train-") as scratch:
        # A pool that relays progress to the parent wants the worker's training shown (not evaluations).
        world = _worker_world(job.config, job.members, job.members_root, Path(scratch), relay_installed())
        out = Path(scratch) / "out" / request.folder.name  # the member's name, as in a local run
        out.mkdir(parents=True)
        with progress_label(request.folder.name):  # the member the step trains, e.g. P-gen01
            log = train_one(world, dataclasses.replace(request, folder=out))
        return log, pack_folder(out)


class ExecutorWorld:
    """A ``World`` whose ``evaluate`` and ``train`` run as jobs of an ``Executor`` (local, Ray, ...)."""

    def __init__(self, config: RunConfig, members_root: Path, executor: Executor | None = None, *,
                 train_executor: Executor | None = None, chunk_size: int = 4,
                 shared_filesystem: bool = False) -> None:
        """Run evaluation chunks of ``chunk_size`` matchups on ``executor`` and oracles on
        ``train_executor`` (default: the same); with ``shared_filesystem`` workers read member folders
        from ``members_root`` instead of receiving them in the job."""
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise ConfigError(f"chunk_size: must be an integer >= 1, got {chunk_size!r}")
        self.config = config
        self.members_root = Path(members_root)
        self.executor = executor or LocalExecutor()
        self.train_executor = train_executor or self.executor
        self.chunk_size = chunk_size
        self.shared_filesystem = shared_filesystem
        self._packed: dict[tuple[str, str], FolderFiles] = {}
        self._local: World | None = None

    def with_members_root(self, members_root: Path) -> ExecutorWorld:
        """The same world (config, executors, chunking, filesystem mode) resolving members under
        ``members_root``."""
        return ExecutorWorld(self.config, members_root, self.executor, train_executor=self.train_executor,
                             chunk_size=self.chunk_size, shared_filesystem=self.shared_filesystem)

    def _ship(self, members: Sequence[Member | None]) -> tuple[MemberFiles, str | None]:
        """What a job carries to find ``members``: their files, or the shared members root."""
        if self.shared_filesystem:
            return {}, str(self.members_root.resolve())
        present = [member for member in members if member is not None]
        return pack_members(present, self.members_root, self._packed), None

    def evaluation_jobs(self, pairs: Sequence[tuple[Member, Member]], episodes: int, condition: str,
                        seed: int) -> list[EvaluateJob]:
        """Split ``pairs`` into chunk jobs (in order)."""
        jobs = []
        for start in range(0, len(pairs), self.chunk_size):
            chunk = tuple(pairs[start:start + self.chunk_size])
            members, root = self._ship([member for pair in chunk for member in pair])
            jobs.append(EvaluateJob(self.config, chunk, episodes, condition, seed, members, root))
        return jobs

    def evaluate(self, pairs: Sequence[tuple[Member, Member]], episodes: int, condition: str,
                 seed: int) -> pd.DataFrame:
        """Evaluate the pairs as chunk jobs and concatenate the rows in pair order."""
        jobs = self.evaluation_jobs(list(pairs), episodes, condition, seed)
        if not jobs:
            return self._local_world().evaluate([], episodes, condition, seed)
        return pd.concat(self.executor.map(evaluate_job, jobs), ignore_index=True)

    def train_many(self, requests: Sequence[TrainRequest]) -> list[pd.DataFrame]:
        """Train several independent oracles as parallel jobs; write each one's files into its folder."""
        jobs = []
        for request in requests:
            members, root = self._ship([*request.opponents, request.warm_start])
            jobs.append(TrainJob(self.config, request, members, root))
        results = self.train_executor.map(train_job, jobs)
        logs = []
        for request, (log, files) in zip(requests, results, strict=True):
            unpack_folder(files, request.folder)
            logs.append(log)
        return logs

    def train(self, role: Role, opponents: Sequence[Member], probabilities: np.ndarray, frames: int,
              warm_start: Member | None, seed: int, folder: Path, oracle: str = "ppo") -> pd.DataFrame:
        """Train one oracle as a job (see ``train_many``)."""
        request = TrainRequest(Role(role), tuple(opponents), np.asarray(probabilities), frames, warm_start,
                               seed, Path(folder), oracle=oracle)
        return self.train_many([request])[0]

    def _local_world(self) -> World:
        """The configured world in this process (for rollouts and empty evaluations)."""
        if self._local is None:
            self._local = make_world(self.config, self.members_root)
        return self._local

    def rollouts(self, pursuer: Member, evader: Member, count: int, seed: int) -> list[Rollout]:
        """Representative engagements, drawn in this process (a handful, for plots)."""
        return self._local_world().rollouts(pursuer, evader, count, seed)


@contextlib.contextmanager
def process_world(config: RunConfig, members_root: Path, workers: int) -> Iterator[World]:
    """The world for ``workers`` oracles at once, for a ``with`` block: an ``ExecutorWorld`` on worker
    processes sharing ``members_root`` when ``workers`` > 1 (its executor closed on exit), else the
    config's world in this process."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers: must be an integer >= 1, got {workers!r}")
    if workers == 1:
        yield make_world(config, members_root)
        return
    executor = ProcessExecutor(max_workers=workers)
    try:
        yield ExecutorWorld(config, members_root, executor, shared_filesystem=True)
    finally:
        executor.close()
