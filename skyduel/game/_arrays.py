"""The few array operations the game needs beyond ``skyduel.dynamics.backend``'s ``ArrayOps``.

Each helper dispatches on its argument (numpy array or torch tensor), so the game's formulas are written
once and run on numpy, torch CPU and torch CUDA alike.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.dynamics.backend import is_torch

__all__ = ["as_float", "concatenate", "copy", "empty", "is_torch", "namespace", "nonzero", "zeros_int"]


def namespace(array: Any) -> Any:
    """Return the module (numpy or torch) whose functions apply to ``array``."""
    if is_torch(array):
        import torch

        return torch
    return np


def empty(like: Any, shape: tuple[int, ...]) -> Any:
    """Return an uninitialized array of ``shape`` with ``like``'s backend, dtype and device."""
    if is_torch(like):
        return like.new_empty(shape)
    return np.empty(shape, dtype=like.dtype)


def zeros_int(like: Any, size: int) -> Any:
    """Return an int64 zero array ``(size,)`` on ``like``'s backend and device."""
    if is_torch(like):
        import torch

        return torch.zeros(size, dtype=torch.int64, device=like.device)
    return np.zeros(size, dtype=np.int64)


def as_float(mask: Any, like: Any) -> Any:
    """Return ``mask`` (bool or int) as an array of ``like``'s float dtype."""
    if is_torch(like):
        return mask.to(like.dtype)
    return mask.astype(like.dtype)


def concatenate(arrays: list[Any]) -> Any:
    """Concatenate along the first axis (numpy or torch)."""
    if is_torch(arrays[0]):
        import torch

        return torch.cat(arrays)
    return np.concatenate(arrays)


def nonzero(mask: Any) -> Any:
    """Return the int64 indices ``(K,)`` where the 1-d boolean ``mask`` is true."""
    if is_torch(mask):
        import torch

        return torch.nonzero(mask).reshape(-1)
    return np.flatnonzero(mask)


def copy(array: Any) -> Any:
    """Return a copy of ``array`` (numpy or torch)."""
    return array.clone() if is_torch(array) else array.copy()
