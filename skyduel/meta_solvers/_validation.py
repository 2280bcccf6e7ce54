"""Input checks shared by the meta-solvers: finite payoff matrices, probability vectors, parameter ranges."""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.config import Range
from skyduel.errors import ConfigError, SkyduelError

__all__ = ["MetaSolverError", "as_payoff_matrix", "check_in_range", "check_probabilities"]

PROBABILITY_TOLERANCE = 1e-6  # how far from 1 a probability vector may sum


class MetaSolverError(SkyduelError, ValueError):
    """A meta-solver got input it cannot use (NaN payoffs, a bad probability vector, an empty game)."""


def as_payoff_matrix(matrix: Any, name: str = "payoff matrix") -> np.ndarray:
    """Return ``matrix`` as a finite float64 2-D array, or raise ``MetaSolverError`` saying what is wrong."""
    array = np.asarray(matrix, dtype=np.float64)
    if array.ndim != 2:
        raise MetaSolverError(f"{name} must be 2-D, got shape {array.shape}")
    if array.shape[0] == 0 or array.shape[1] == 0:
        raise MetaSolverError(f"{name} is empty (shape {array.shape}): add members to both populations first")
    bad = ~np.isfinite(array)
    if bad.any():
        rows, cols = np.nonzero(bad)
        where = ", ".join(f"({r}, {c})" for r, c in zip(rows[:5].tolist(), cols[:5].tolist(), strict=True))
        more = f" and {bad.sum() - 5} more" if bad.sum() > 5 else ""
        raise MetaSolverError(f"{name} has {bad.sum()} missing (NaN) or infinite entries at {where}{more}; "
                              "evaluate those matchups first")
    return array


def check_probabilities(probabilities: Any, size: int | None = None,
                        name: str = "probabilities") -> np.ndarray:
    """Return a validated probability vector (non-negative, finite, sums to 1 within 1e-6)."""
    array = np.asarray(probabilities, dtype=np.float64)
    if array.ndim != 1:
        raise MetaSolverError(f"{name} must be a 1-D vector, got shape {array.shape}")
    if size is not None and array.shape[0] != size:
        raise MetaSolverError(f"{name} has {array.shape[0]} entries but the population has {size} members")
    if not np.all(np.isfinite(array)):
        raise MetaSolverError(f"{name} contains NaN or infinite values: {array.tolist()}")
    if np.any(array < -PROBABILITY_TOLERANCE):
        raise MetaSolverError(f"{name} has negative entries: {array.tolist()}")
    total = float(array.sum())
    if abs(total - 1.0) > PROBABILITY_TOLERANCE:
        raise MetaSolverError(f"{name} sums to {total:.9g}, not 1: {array.tolist()}")
    return np.clip(array, 0.0, None) / np.clip(array, 0.0, None).sum()


def check_in_range(name: str, value: float, low: float | None = None, high: float | None = None,
                   *, integer: bool = False, low_open: bool = False) -> None:
    """Raise ``ConfigError`` naming ``name`` unless ``low <= value <= high`` (``low < value`` if low_open).

    The plain functions' argument check, in the message style of ``skyduel.config.Range``."""
    if integer and not isinstance(value, bool) and isinstance(value, int | float | np.integer | np.floating) \
            and np.isfinite(value) and int(value) != value:
        raise ConfigError.at(name, f"expected an integer, got {value!r}")
    problem = Range(low, high, low_open=low_open).problem(value)
    if problem:
        raise ConfigError.at(name, problem)
