"""The batched quadrotor state ``QuadrotorState``: numpy arrays or torch tensors, batch dimension first."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np

__all__ = ["QuadrotorState"]


def _is_torch(array: Any) -> bool:
    """Return True for a torch tensor without importing torch."""
    return type(array).__module__.startswith("torch")


@dataclasses.dataclass
class QuadrotorState:
    """State of N quadrotors (eq. 1): arrays share one backend (numpy or torch) and one dtype."""

    pos: Any  # (N, 3) world-frame position p [m]
    quat: Any  # (N, 4) attitude q, scalar first (w, x, y, z), body -> world
    vel: Any  # (N, 3) world-frame velocity v [m/s]
    omega: Any  # (N, 3) body-frame angular velocity [rad/s]
    rotor: Any  # (N, 4) rotor speeds Omega [rad/s]

    FIELDS = ("pos", "quat", "vel", "omega", "rotor")
    WIDTHS: ClassVar[dict[str, int]] = {"pos": 3, "quat": 4, "vel": 3, "omega": 3, "rotor": 4}

    def __post_init__(self) -> None:
        """Check that every field is (N, width) with a common N."""
        sizes = set()
        for name in self.FIELDS:
            value = getattr(self, name)
            shape = tuple(value.shape)
            if len(shape) != 2 or shape[1] != self.WIDTHS[name]:
                width = self.WIDTHS[name]
                raise ValueError(f"QuadrotorState.{name} must have shape (N, {width}), got {shape}")
            sizes.add(shape[0])
        if len(sizes) != 1:
            raise ValueError(f"QuadrotorState fields disagree on the batch size: {sorted(sizes)}")

    @property
    def num_drones(self) -> int:
        """The batch size N."""
        return int(self.pos.shape[0])

    def copy(self) -> QuadrotorState:
        """Return a deep copy (same backend, dtype and device)."""
        return QuadrotorState(**{name: _copy(getattr(self, name)) for name in self.FIELDS})

    def __getitem__(self, index: Any) -> QuadrotorState:
        """Return the drones selected by ``index`` (a mask, an index array or a slice), as a copy."""
        return QuadrotorState(**{name: _copy(getattr(self, name)[index]) for name in self.FIELDS})

    def to_numpy(self) -> QuadrotorState:
        """Return a numpy copy of this state."""
        return QuadrotorState(**{name: _numpy(getattr(self, name)) for name in self.FIELDS})

    @classmethod
    def concatenate(cls, states: list[QuadrotorState]) -> QuadrotorState:
        """Stack several states along the batch dimension."""
        if not states:
            raise ValueError("QuadrotorState.concatenate needs at least one state")
        if _is_torch(states[0].pos):
            import torch

            return cls(**{name: torch.cat([getattr(s, name) for s in states]) for name in cls.FIELDS})
        return cls(**{name: np.concatenate([getattr(s, name) for s in states]) for name in cls.FIELDS})

    @classmethod
    def at_rest(cls, positions: Any, rotor_speed: float = 0.0, dtype: Any = np.float32) -> QuadrotorState:
        """Level drones at rest at ``positions`` (N, 3), rotors spinning at ``rotor_speed`` (numpy)."""
        pos = np.asarray(positions, dtype=dtype).reshape(-1, 3)
        count = pos.shape[0]
        quat = np.zeros((count, 4), dtype=dtype)
        quat[:, 0] = 1.0
        return cls(pos=pos.copy(), quat=quat, vel=np.zeros((count, 3), dtype=dtype),
                   omega=np.zeros((count, 3), dtype=dtype),
                   rotor=np.full((count, 4), rotor_speed, dtype=dtype))


def _copy(array: Any) -> Any:
    """Copy an array of either backend."""
    return array.clone() if _is_torch(array) else np.array(array, copy=True)


def _numpy(array: Any) -> np.ndarray:
    """Convert an array of either backend to numpy."""
    return array.detach().cpu().numpy().copy() if _is_torch(array) else np.array(array, copy=True)
