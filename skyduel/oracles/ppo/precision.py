"""The PPO update's precision: whether this machine multiplies bfloat16 natively, and what ``"auto"``
resolves to (``PPOConfig.update_precision``)."""

from __future__ import annotations

import functools
import warnings
from pathlib import Path

import torch

__all__ = ["NATIVE_BFLOAT16_FLAGS", "cpu_has_native_bfloat16", "resolve_update_precision"]

# CPU flags (Linux /proc/cpuinfo) of bfloat16 dot-product instructions: AVX-512 BF16 (Intel Cooper Lake
# and later, AMD Zen 4 and later) and AMX-BF16 (Intel Sapphire Rapids); without them oneDNN emulates
# bfloat16 matmuls with float32 arithmetic, slower than float32 itself (oneDNN's data-type support page,
# https://oneapi-src.github.io/oneDNN/dev_guide_data_types.html).
NATIVE_BFLOAT16_FLAGS = ("avx512_bf16", "amx_bf16")


@functools.cache
def cpu_has_native_bfloat16(cpuinfo: str = "/proc/cpuinfo") -> bool | None:
    """True / False when ``cpuinfo`` lists / lacks a bfloat16 instruction flag; None where it cannot be
    read (not Linux)."""
    try:
        text = Path(cpuinfo).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    flags = set()
    for line in text.splitlines():
        if line.startswith("flags"):
            flags.update(line.partition(":")[2].split())
    return any(flag in flags for flag in NATIVE_BFLOAT16_FLAGS)


def resolve_update_precision(precision: str, device: torch.device | str) -> str:
    """``"float32"`` or ``"bfloat16"`` for the configured ``precision`` on ``device``: ``"auto"`` picks
    bfloat16 where the device multiplies it natively (a CPU with ``NATIVE_BFLOAT16_FLAGS``, a CUDA GPU
    that supports it), float32 elsewhere; an explicit ``"bfloat16"`` on a CPU without them warns."""
    device = torch.device(device)
    if device.type == "cuda":
        native = bool(torch.cuda.is_available() and torch.cuda.is_bf16_supported())
    else:
        native = cpu_has_native_bfloat16() is True
    if precision == "auto":
        return "bfloat16" if native else "float32"
    if precision == "bfloat16" and not native:
        warnings.warn(f"update_precision = 'bfloat16' on a {device.type} without native bfloat16 matmuls "
                      f"(no {' / '.join(NATIVE_BFLOAT16_FLAGS)} flag): they are emulated and slower than "
                      "float32 here; 'auto' picks float32 on such a machine", RuntimeWarning, stacklevel=3)
    return precision
