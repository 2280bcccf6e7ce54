"""Per-game slot state of stateful policies: sized by use, reset by mask, forgotten by ``reset(None)``.

A stateful policy (a trajectory evader's sampled path, an MPC's warm start, the cascade's integral) keeps
one row of state per game slot, as the ``Policy`` protocol describes. ``SlotState`` is the one place those
rules are written, as a base class whose arrays are attributes ``_<field>`` of the policy itself:

- ``_slot_rows(count, index)``: the slots an ``act`` call addresses (``index``, or the first ``count``);
  the state grows to cover them, keeping what the slots already held.
- ``_reset_slots(mask, rng)``: start new episodes where ``mask`` (N,) is true. A mask longer than the state
  grows it, a shorter one resets only its first ``len(mask)`` slots; ``mask=None`` forgets every slot
  (the next use sizes the state again) and makes ``rng`` the generator of the slots created after it.
- ``_start_slots(rows, rng)``: what a fresh episode holds (override it; the default is all zeros). Slots
  created by growth start from the generator of the last ``reset(None, rng)``, reset slots from ``rng``,
  so a game's state depends on its own matchup block's generator, not on how the batch is laid out.

State is numpy (the handcrafted policies decode observations to numpy whatever the caller passes).
The module imports nothing of skyduel, so every layer can use it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import DTypeLike

__all__ = ["SlotState"]

FieldSpec = tuple[tuple[int, ...], DTypeLike]
"""Shape of one slot's row (``()`` for a scalar per slot) and the dtype of a per-slot array."""


class SlotState:
    """Base class for per-game-slot arrays ``self._<field>`` of shape ``(num_slots, *row_shape)``."""

    _size: int = 0
    """Number of game slots the arrays are sized for."""

    def _define_slots(self, fields: Mapping[str, FieldSpec], size: int = 0,
                      rng: np.random.Generator | None = None) -> None:
        """Declare the per-slot arrays (name -> (row shape, dtype)) and size them for ``size`` slots.

        ``rng`` is the generator of the slots that growth creates until the next ``reset(None, rng)``.
        """
        self._slot_fields = {name: (tuple(shape), np.dtype(dtype)) for name, (shape, dtype) in fields.items()}
        self._slot_rng = rng
        self._size = 0
        self._resize_slots(int(size))

    def _start_slots(self, rows: np.ndarray, rng: np.random.Generator | None) -> None:
        """Give the slots ``rows`` (int indices) the state of a new episode (default: zeros)."""
        for name in self._slot_fields:
            getattr(self, f"_{name}")[rows] = 0

    def _resize_slots(self, size: int, started: np.ndarray | None = None) -> None:
        """Resize every array to ``size`` slots, keeping the rows both sizes share.

        New slots start from the growth generator, except those where the bool mask ``started`` is true
        (the caller starts them itself right after).
        """
        old, keep = self._size, min(self._size, size)
        for name, (shape, dtype) in self._slot_fields.items():
            resized = np.zeros((size, *shape), dtype=dtype)
            if keep:
                resized[:keep] = getattr(self, f"_{name}")[:keep]
            setattr(self, f"_{name}", resized)
        self._size = size
        fresh = np.arange(old, size)
        if started is not None:
            fresh = fresh[~started[fresh]]
        if fresh.size:
            self._start_slots(fresh, self._slot_rng)

    def _slot_rows(self, count: int, index: Any | None) -> np.ndarray:
        """Slot indices (M,) of the ``count`` rows of an ``act`` call, growing the state to hold them."""
        rows = np.arange(count) if index is None else np.asarray(index, dtype=np.int64)
        needed = int(rows.max()) + 1 if rows.size else 0
        if needed > self._size:
            self._resize_slots(needed)
        return rows

    def _reset_slots(self, mask: Any | None, rng: np.random.Generator | None = None) -> None:
        """Start new episodes in the slots where ``mask`` is true; ``None`` forgets every slot."""
        if mask is None:
            self._resize_slots(0)
            if rng is not None:
                self._slot_rng = rng
            return
        mask = np.asarray(mask, dtype=bool)
        if mask.shape[0] > self._size:
            self._resize_slots(mask.shape[0], started=mask)
        self._start_slots(np.flatnonzero(mask), rng)
