"""``RayExecutor``: the ``Executor`` seam over Ray tasks (resources per task, retries on worker death).

Each job becomes one Ray task running ``fn(job)``; results come back as return values, in job order, and
the driver merges them, so a task retried after its worker died (``max_retries``) is counted once. Ray is
imported lazily: without the extra, constructing the executor raises ``RayNotInstalledError``.
"""

from __future__ import annotations

import copy
import importlib
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any, TypeVar

from skyduel.errors import ConfigError, SkyduelError

__all__ = ["RAY_EXTRA_HINT", "RayExecutor", "RayNotInstalledError", "require_ray"]

RAY_EXTRA_HINT = "pip install 'skyduel[ray]'"
"""How to install the optional Ray dependency."""

JobT = TypeVar("JobT")
ResultT = TypeVar("ResultT")
ProgressCallback = Callable[[int, int], None]


class RayNotInstalledError(SkyduelError, ImportError):
    """The Ray executor was asked for but Ray is not installed."""


def require_ray() -> ModuleType:
    """Return the ``ray`` module, or raise ``RayNotInstalledError`` saying which extra to install."""
    try:
        return importlib.import_module("ray")
    except ImportError as error:
        raise RayNotInstalledError(f"the Ray executor needs Ray, which is not installed: run "
                                   f"`{RAY_EXTRA_HINT}` (or choose --executor local)") from error


def _call(fn: bytes, job: bytes) -> bytes:
    """Body of every Ray task: unpickle ``fn`` and the job, apply, pickle the result.

    Pickling by hand (instead of Ray's zero-copy arguments) gives the job writable numpy arrays and the
    driver writable results, exactly as a process pool would; Ray's own arrays are read-only views.
    """
    import pickle

    from ray import cloudpickle

    return cloudpickle.dumps(pickle.loads(fn)(pickle.loads(job)))


def _check_resource(name: str, value: float) -> float:
    """Return ``value`` as a float, refusing negative or non-numeric resources."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
        raise ConfigError(f"{name}: must be a number >= 0, got {value!r}")
    return float(value)


class RayExecutor:
    """Runs each job as a Ray task with ``num_cpus``/``num_gpus`` and ``max_retries`` on worker death."""

    def __init__(self, address: str | None = None, *, num_cpus: float = 1.0, num_gpus: float = 0.0,
                 max_retries: int = 3, local_num_cpus: int | None = None,
                 progress: ProgressCallback | None = None, init_kwargs: dict[str, Any] | None = None) -> None:
        """Connect to the cluster at ``address`` (``auto``: a running one; None: start a local instance of
        ``local_num_cpus`` CPUs) unless Ray is already initialized in this process; ``progress(done, total)``
        is called as results arrive."""
        self._ray = require_ray()
        self.num_cpus = _check_resource("num_cpus", num_cpus)
        self.num_gpus = _check_resource("num_gpus", num_gpus)
        if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < -1:
            raise ConfigError(f"max_retries: must be an integer >= -1 (-1: forever), got {max_retries!r}")
        self.max_retries = max_retries
        self.progress = progress
        self.address = address
        self._owns_ray = False
        if not self._ray.is_initialized():
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                      **(init_kwargs or {})}
            if address is not None:
                kwargs["address"] = address
            elif local_num_cpus is not None:
                kwargs["num_cpus"] = local_num_cpus
            self._ray.init(**kwargs)
            self._owns_ray = True
        self._task = self._ray.remote(_call)

    def options(self, *, num_cpus: float | None = None, num_gpus: float | None = None,
                max_retries: int | None = None) -> RayExecutor:
        """Return a view of this executor (same cluster) whose tasks ask for other resources."""
        view = copy.copy(self)
        view._owns_ray = False  # only the original shuts Ray down
        if num_cpus is not None:
            view.num_cpus = _check_resource("num_cpus", num_cpus)
        if num_gpus is not None:
            view.num_gpus = _check_resource("num_gpus", num_gpus)
        if max_retries is not None:
            view.max_retries = max_retries
        return view

    def submit(self, fn: Callable[[JobT], ResultT], jobs: Sequence[JobT]) -> list[Any]:
        """Start one task per job and return their Ray object references (in job order); decode each
        ``ray.get`` value with ``result``."""
        from ray import cloudpickle

        function = self._ray.put(cloudpickle.dumps(fn))
        task = self._task.options(num_cpus=self.num_cpus, num_gpus=self.num_gpus,
                                  max_retries=self.max_retries, retry_exceptions=False)
        return [task.remote(function, cloudpickle.dumps(job)) for job in jobs]

    @staticmethod
    def result(payload: bytes) -> Any:
        """Decode what a task returned (``ray.get`` of a ``submit`` reference)."""
        import pickle

        return pickle.loads(payload)

    def map(self, fn: Callable[[JobT], ResultT], jobs: Sequence[JobT]) -> list[ResultT]:
        """Return ``[fn(job) for job in jobs]``, each computed by a Ray task (retried if its worker dies)."""
        jobs = list(jobs)
        if not jobs:
            return []
        references = self.submit(fn, jobs)
        if self.progress is not None:
            pending = list(references)
            while pending:
                _, pending = self._ray.wait(pending, num_returns=1)
                self.progress(len(references) - len(pending), len(references))
        return [self.result(payload) for payload in self._ray.get(references)]

    def wait(self, references: Sequence[Any], timeout: float | None = None) -> tuple[list[Any], list[Any]]:
        """Wait up to ``timeout`` seconds for all ``references``; return (ready, pending)."""
        if not references:
            return [], []
        ready, pending = self._ray.wait(list(references), num_returns=len(references), timeout=timeout)
        return list(ready), list(pending)

    def get(self, reference: Any) -> Any:
        """Return the decoded result of one ``submit`` reference (raises the task's error)."""
        return self.result(self._ray.get(reference))

    def cluster_resources(self) -> dict[str, float]:
        """Total resources of the connected cluster (CPU, GPU, memory, ...)."""
        return dict(self._ray.cluster_resources())

    def close(self) -> None:
        """Shut Ray down if this executor started it."""
        if self._owns_ray and self._ray.is_initialized():
            self._ray.shutdown()
        self._owns_ray = False

    def __enter__(self) -> RayExecutor:
        """Use as a context manager that shuts down the Ray instance it started."""
        return self

    def __exit__(self, *exc: Any) -> None:
        """Close the executor."""
        self.close()

    def __repr__(self) -> str:
        """Name the executor, its cluster address and per-task resources."""
        return (f"RayExecutor(address={self.address!r}, num_cpus={self.num_cpus:g}, "
                f"num_gpus={self.num_gpus:g}, max_retries={self.max_retries})")
