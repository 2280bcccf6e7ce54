"""Array backend helper: the few array operations the simulator needs, for numpy and torch alike.

The physics and controller code in ``skyduel.dynamics`` is written once against an ``ArrayOps`` object
(``namespace(array)`` or ``get_ops(backend, device, dtype)``), whose operations write into preallocated
``out=`` buffers. ``NumpyOps`` maps them to numpy ufuncs and ``TorchOps`` to torch functions, so the same
formulas run on numpy arrays, torch CPU tensors and torch CUDA tensors. Only positive-step slices are
used on arrays, since torch has no negative strides.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["ArrayOps", "NumpyOps", "TorchOps", "get_ops", "is_torch", "namespace", "to_numpy"]

DTYPES = ("float32", "float64")


def is_torch(array: Any) -> bool:
    """Return True for a torch tensor, without importing torch."""
    return type(array).__module__.startswith("torch")


def to_numpy(array: Any) -> np.ndarray:
    """Return ``array`` (numpy, torch or nested sequence) as a numpy array (a copy for torch tensors)."""
    if is_torch(array):
        return array.detach().cpu().numpy()
    return np.asarray(array)


def _numpy_clip_ufunc() -> Any:
    """Return numpy's clip ufunc (much cheaper per call than ``np.clip``), or ``np.clip`` as a fallback."""
    for module_name in ("numpy._core.umath", "numpy.core.umath"):
        try:
            module = __import__(module_name, fromlist=["clip"])
        except ImportError:  # pragma: no cover - depends on the numpy version
            continue
        clip = getattr(module, "clip", None)
        if isinstance(clip, np.ufunc):
            return clip
    return np.clip  # pragma: no cover


class ArrayOps:
    """Common interface: allocation, conversion and a handful of elementwise ops writing into ``out``."""

    backend: str = ""
    dtype_name: str = "float32"

    def __repr__(self) -> str:
        """Show backend, dtype and device."""
        return f"{type(self).__name__}(dtype={self.dtype_name!r}, device={getattr(self, 'device', 'cpu')!r})"


class NumpyOps(ArrayOps):
    """numpy implementation of ``ArrayOps`` (float32 by default)."""

    backend = "numpy"
    device = "cpu"

    def __init__(self, dtype: str = "float32") -> None:
        """Build the namespace for ``dtype`` ("float32" or "float64")."""
        self.dtype_name = _check_dtype(dtype)
        self.dtype = np.dtype(dtype)
        self.add = np.add
        self.sub = np.subtract
        self.mul = np.multiply
        self.div = np.divide
        self.sqrt = np.sqrt
        self.exp = np.exp
        self.minimum = np.minimum
        self.maximum = np.maximum
        self._clip = _numpy_clip_ufunc()

    def clip(self, a: Any, low: Any, high: Any, out: Any) -> Any:
        """Write ``a`` clamped to [low, high] into ``out``."""
        return self._clip(a, low, high, out=out)

    def rsub(self, scalar: float, a: Any, out: Any) -> Any:
        """Write ``scalar - a`` into ``out``."""
        return np.subtract(scalar, a, out=out)

    def copy(self, dst: Any, src: Any) -> None:
        """Copy ``src`` into ``dst`` in place."""
        np.copyto(dst, src)

    def empty(self, shape: tuple[int, ...]) -> np.ndarray:
        """Uninitialized array of the namespace dtype."""
        return np.empty(shape, dtype=self.dtype)

    def zeros(self, shape: tuple[int, ...]) -> np.ndarray:
        """Zero array of the namespace dtype."""
        return np.zeros(shape, dtype=self.dtype)

    def asarray(self, value: Any) -> np.ndarray:
        """Convert ``value`` (numpy, torch, sequence) to an array of the namespace dtype."""
        return np.asarray(to_numpy(value), dtype=self.dtype)

    def index(self, mask_or_index: Any, size: int) -> np.ndarray:
        """Turn a boolean mask (size,) or an index array into an int64 index array."""
        index = to_numpy(mask_or_index)
        if index.dtype == bool:
            if index.shape != (size,):
                raise ValueError(f"mask must have shape ({size},), got {index.shape}")
            return np.flatnonzero(index)
        return index.astype(np.int64).reshape(-1)

    def all_finite(self, a: Any) -> bool:
        """Return True when every entry of ``a`` is finite."""
        return bool(np.isfinite(a).all())

    def arange(self, num: int) -> np.ndarray:
        """Index array 0..num-1."""
        return np.arange(num)


class TorchOps(ArrayOps):
    """torch implementation of ``ArrayOps`` (CPU or CUDA, float32 by default)."""

    backend = "torch"

    def __init__(self, dtype: str = "float32", device: Any = "cpu") -> None:
        """Build the namespace for ``dtype`` on ``device``."""
        import torch

        self.torch = torch
        self.dtype_name = _check_dtype(dtype)
        self.dtype = getattr(torch, self.dtype_name)
        self.device = torch.device(device)
        if self.device.type == "cuda" and not torch.cuda.is_available():
            raise ValueError(f"device {device!r} requested but torch.cuda.is_available() is False")
        self.add = torch.add
        self.sub = torch.sub
        self.mul = torch.mul
        self.div = torch.div
        self.minimum = torch.minimum
        self.maximum = torch.maximum

    def sqrt(self, a: Any, out: Any) -> Any:
        """Write sqrt(a) into ``out``."""
        return self.torch.sqrt(a, out=out)

    def exp(self, a: Any, out: Any) -> Any:
        """Write exp(a) into ``out``."""
        return self.torch.exp(a, out=out)

    def clip(self, a: Any, low: Any, high: Any, out: Any) -> Any:
        """Write ``a`` clamped to [low, high] into ``out``."""
        return self.torch.clamp(a, low, high, out=out)

    def rsub(self, scalar: float, a: Any, out: Any) -> Any:
        """Write ``scalar - a`` into ``out``."""
        return self.torch.sub(self.torch.neg(a, out=out), -scalar, out=out)

    def copy(self, dst: Any, src: Any) -> None:
        """Copy ``src`` into ``dst`` in place."""
        dst.copy_(src)

    def empty(self, shape: tuple[int, ...]) -> Any:
        """Uninitialized tensor of the namespace dtype and device."""
        return self.torch.empty(shape, dtype=self.dtype, device=self.device)

    def zeros(self, shape: tuple[int, ...]) -> Any:
        """Zero tensor of the namespace dtype and device."""
        return self.torch.zeros(shape, dtype=self.dtype, device=self.device)

    def asarray(self, value: Any) -> Any:
        """Convert ``value`` (numpy, torch, sequence) to a tensor of the namespace dtype and device."""
        if is_torch(value):
            return value.to(device=self.device, dtype=self.dtype)
        return self.torch.as_tensor(np.asarray(value), dtype=self.dtype, device=self.device)

    def index(self, mask_or_index: Any, size: int) -> Any:
        """Turn a boolean mask (size,) or an index array into an int64 index tensor on the device."""
        torch = self.torch
        index = mask_or_index if is_torch(mask_or_index) else torch.as_tensor(np.asarray(mask_or_index))
        if index.dtype == torch.bool:
            if tuple(index.shape) != (size,):
                raise ValueError(f"mask must have shape ({size},), got {tuple(index.shape)}")
            index = torch.nonzero(index).reshape(-1)
        return index.to(device=self.device, dtype=torch.int64).reshape(-1)

    def all_finite(self, a: Any) -> bool:
        """Return True when every entry of ``a`` is finite."""
        return bool(self.torch.isfinite(a).all())

    def arange(self, num: int) -> Any:
        """Index tensor 0..num-1 on the device."""
        return self.torch.arange(num, device=self.device)


def _check_dtype(dtype: Any) -> str:
    """Normalize a dtype spelling to "float32" or "float64"."""
    name = str(dtype).replace("torch.", "")
    if name not in DTYPES:
        raise ValueError(f"dtype must be one of {DTYPES}, got {dtype!r}")
    return name


def get_ops(backend: str = "numpy", device: Any = "cpu", dtype: str = "float32") -> ArrayOps:
    """Return the ``ArrayOps`` for ``backend`` ("numpy" or "torch"), ``device`` and ``dtype``."""
    if backend == "numpy":
        if str(device) != "cpu":
            raise ValueError(f"the numpy backend runs on the CPU only, got device {device!r}")
        return NumpyOps(dtype)
    if backend == "torch":
        return TorchOps(dtype, device)
    raise ValueError(f"backend must be 'numpy' or 'torch', got {backend!r}")


def namespace(array: Any) -> ArrayOps:
    """Return the ``ArrayOps`` matching ``array``'s backend, dtype and device."""
    if is_torch(array):
        return TorchOps(str(array.dtype), array.device)
    return NumpyOps(str(np.asarray(array).dtype))
