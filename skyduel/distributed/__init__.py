"""Scaling past one machine: a Ray executor, a backend that runs training and evaluation as jobs, sweeps.

Nothing here imports Ray at import time: ``RayExecutor`` imports it when constructed and, without the
``ray`` extra, raises ``RayNotInstalledError`` naming ``pip install 'skyduel[ray]'``. Everything else
(``ExecutorBackend``, sweeps with the local executor) works with any ``skyduel.egta.executor.Executor``.
"""

from skyduel.distributed.backend import ExecutorBackend, TrainRequest, train_all
from skyduel.distributed.ray_executor import RAY_EXTRA_HINT, RayExecutor, RayNotInstalledError, require_ray

__all__ = [
    "RAY_EXTRA_HINT",
    "ExecutorBackend",
    "RayExecutor",
    "RayNotInstalledError",
    "TrainRequest",
    "require_ray",
    "train_all",
]
