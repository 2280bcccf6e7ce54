"""Shared pieces of the handcrafted policies: observation decoding, arena bounds and a base class.

A handcrafted policy reads the same 24-d observation as a learned one, eq. (obs) of the paper,
``[R_flat, v_B, omega, p_W, dp_B, dv_B]``, and recovers the world quantities it needs:
``v_W = R v_B``, ``dp_W = R dp_B``, ``dv_W = R dv_B`` and the opponent's ``p_W + dp_W``, ``v_W + dv_W``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from skyduel.dynamics.cascade import CascadeController, CascadeGains
from skyduel.dynamics.params import QuadrotorParams
from skyduel.policy import Role

__all__ = ["OBS_DIM", "Arena", "HandcraftedPolicy", "ObservationView", "decode_observation"]

OBS_DIM = 24


@dataclasses.dataclass(frozen=True)
class ObservationView:
    """World-frame quantities recovered from a batch of observations (M rows)."""

    rotation: np.ndarray  # (M, 3, 3) body -> world
    velocity: np.ndarray  # (M, 3) own world velocity [m/s]
    omega: np.ndarray  # (M, 3) own body rates [rad/s]
    position: np.ndarray  # (M, 3) own world position [m]
    rel_position: np.ndarray  # (M, 3) opponent minus own position, world frame [m]
    rel_velocity: np.ndarray  # (M, 3) opponent minus own velocity, world frame [m/s]

    @property
    def opponent_position(self) -> np.ndarray:
        """The opponent's world position (M, 3)."""
        return self.position + self.rel_position

    @property
    def opponent_velocity(self) -> np.ndarray:
        """The opponent's world velocity (M, 3)."""
        return self.velocity + self.rel_velocity


def decode_observation(obs: np.ndarray) -> ObservationView:
    """Split observations (M, 24) into world-frame quantities (R_flat is row-major R)."""
    obs = np.asarray(obs, dtype=np.float32)
    if obs.ndim != 2 or obs.shape[1] != OBS_DIM:
        raise ValueError(f"observations must have shape (M, {OBS_DIM}), got {obs.shape}")
    rotation = obs[:, 0:9].reshape(-1, 3, 3)

    def to_world(body: np.ndarray) -> np.ndarray:
        return np.einsum("nij,nj->ni", rotation, body)

    return ObservationView(rotation=rotation, velocity=to_world(obs[:, 9:12]), omega=obs[:, 12:15].copy(),
                           position=obs[:, 15:18].copy(), rel_position=to_world(obs[:, 18:21]),
                           rel_velocity=to_world(obs[:, 21:24]))


@dataclasses.dataclass(frozen=True)
class Arena:
    """Axis-aligned arena box [m]: ``low`` and ``high`` corners in the world frame."""

    low: tuple[float, float, float] = (-2.0, -2.5, 0.0)
    high: tuple[float, float, float] = (2.0, 2.5, 2.0)

    @classmethod
    def from_config(cls, config: Any | None) -> Arena:
        """Read the arena of a ``GameConfig`` (arena_low/high or arena_size); default 4 x 5 x 2 m."""
        if config is None:
            return cls()
        for low_name, high_name in (("arena_low", "arena_high"), ("arena_min", "arena_max")):
            if hasattr(config, low_name) and hasattr(config, high_name):
                low, high = getattr(config, low_name), getattr(config, high_name)
                return cls(tuple(map(float, low)), tuple(map(float, high)))
        arena = getattr(config, "arena", None)
        if arena is not None and hasattr(arena, "low") and hasattr(arena, "high"):
            return cls(tuple(map(float, arena.low)), tuple(map(float, arena.high)))
        size = getattr(config, "arena_size", None)
        if size is not None:
            sx, sy, sz = map(float, size)
            return cls((-sx / 2, -sy / 2, 0.0), (sx / 2, sy / 2, sz))
        return cls()

    @property
    def low_array(self) -> np.ndarray:
        """``low`` as a float32 array (3,)."""
        return np.asarray(self.low, dtype=np.float32)

    @property
    def high_array(self) -> np.ndarray:
        """``high`` as a float32 array (3,)."""
        return np.asarray(self.high, dtype=np.float32)


class HandcraftedPolicy:
    """Base class: numpy/torch conversion, input checks and a cascade controller with per-slot state."""

    name: str = "handcrafted"
    role: Role = Role.PURSUER

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None,
                 params: QuadrotorParams | None = None, gains: CascadeGains | None = None) -> None:
        """Set up the arena, the policy's own generator and the cascade controller."""
        self.config = config
        self.arena = Arena.from_config(config)
        self.num_envs = num_envs
        self.rng = np.random.default_rng(seed)
        dt = 1.0 / float(getattr(config, "policy_hz", 50.0)) if config is not None else 0.02
        self.dt = dt
        self.controller = CascadeController(params=params, gains=gains, dt=dt, num_slots=num_envs)

    def act(self, obs: Any, index: Any | None = None) -> Any:
        """Return actions (M, 4) in [-1, 1] for observations (M, 24), on the backend of ``obs``."""
        is_torch = type(obs).__module__.startswith("torch")
        array = obs.detach().cpu().numpy() if is_torch else np.asarray(obs)
        view = decode_observation(array)
        if index is not None:
            index = index.detach().cpu().numpy() if hasattr(index, "detach") else index
            index = np.asarray(index, dtype=np.int64)
            if index.shape != (array.shape[0],):
                raise ValueError(f"index must have shape ({array.shape[0]},), got {index.shape}")
        actions = self._act(view, index).astype(np.float32, copy=False)
        if is_torch:
            import torch

            return torch.as_tensor(actions, device=obs.device, dtype=obs.dtype)
        return actions

    def reset(self, mask: Any | None = None, rng: np.random.Generator | None = None) -> None:
        """Start new episodes in the slots where ``mask`` is true (None: all)."""
        if mask is not None:
            mask = np.asarray(mask.detach().cpu().numpy() if hasattr(mask, "detach") else mask, dtype=bool)
        self.controller.reset(mask)
        self._reset(mask, rng if rng is not None else self.rng)

    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Compute actions from decoded observations (subclasses)."""
        raise NotImplementedError

    def _reset(self, mask: np.ndarray | None, rng: np.random.Generator) -> None:
        """Clear per-slot state of the reset slots (subclasses with state)."""

    def __repr__(self) -> str:
        """Name and role."""
        return f"{type(self).__name__}(name={self.name!r}, role={self.role.value!r})"
