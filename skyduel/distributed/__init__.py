"""Scaling past one machine: a Ray executor, a world that runs training and evaluation as jobs, sweeps.

Nothing here imports Ray at import time: ``RayExecutor`` imports it when constructed and, without the
``ray`` extra, raises ``RayNotInstalledError`` naming ``pip install 'skyduel[ray]'``. Everything else
(``ExecutorWorld``, sweeps with the local executor) works with any ``skyduel.egta.executor.Executor``.
"""

from skyduel.distributed.executor_world import ExecutorWorld, TrainRequest, train_all
from skyduel.distributed.ray_executor import RAY_EXTRA_HINT, RayExecutor, RayNotInstalledError, require_ray

__all__ = [
    "RAY_EXTRA_HINT",
    "ExecutorWorld",
    "RayExecutor",
    "RayNotInstalledError",
    "TrainRequest",
    "require_ray",
    "train_all",
]
