"""Non-reactive trajectory evaders of the paper: hover, circle and lemniscate (figure-eight).

Section "Baselines": the circle has radius U[0.6, 1.0] m, speed U[1, 2] m/s, height U[0.5, 1.9] m, a random
elliptical deformation and a random phase; the lemniscate uses the same ranges with radius U[0.45, 0.9] m.
Each game slot samples its path at ``reset`` (from the ``rng`` passed to it, else the policy's generator).

The path is anchored on the first observation after a reset: its centre is the spawn point moved just
far enough that the whole curve stays ``WALL_MARGIN`` inside the arena walls, at the sampled height.
The reference blends from the spawn point onto the curve with a quintic smoothstep over ``BLEND_TIME``
(position, velocity, acceleration and jerk continuous from rest), and is flown by position + velocity +
acceleration + jerk feed-forward tracking through ``skyduel.dynamics.cascade``.
"""

from __future__ import annotations

import enum
from typing import Any

import numpy as np

from skyduel.oracles.base import HandcraftedPolicy, ObservationView
from skyduel.policy import Role
from skyduel.slots import SlotState

__all__ = ["PathKind", "TrajectoryEvader"]

CIRCLE_RADIUS = (0.6, 1.0)  # [m], paper
LEMNISCATE_RADIUS = (0.45, 0.9)  # [m], paper
SPEED = (1.0, 2.0)  # [m/s], paper: the largest speed along the path
HEIGHT = (0.5, 1.9)  # [m], paper
# Elliptical deformation: the minor semi-axis is this fraction of the radius (the paper gives no range).
ASPECT = (0.6, 1.0)
WALL_MARGIN = 0.3  # [m] horizontal clearance of the whole curve from the walls
BLEND_TIME = 2.0  # [s] from the spawn point onto the curve
# Cap on the path's peak acceleration [m/s^2]: the speed of a sample is lowered where its curvature would
# ask for more (a 2 m/s lemniscate of radius 0.45 m would need ~9 m/s^2, near the tilt limit of the
# cascade). 7 m/s^2 (0.7 g) is what the cascade tracks within 5 cm on the nominal Crazyflie.
MAX_PATH_ACCEL = 7.0


class PathKind(enum.IntEnum):
    """Which curve a game slot flies."""

    HOVER = 0
    CIRCLE = 1
    LEMNISCATE = 2


# Per-slot path state: (row shape, dtype) of each array ``TrajectoryEvader._<name>``.
_PATH_FIELDS = {**dict.fromkeys(("radius", "aspect", "heading", "rate", "phase", "height", "time"),
                                ((), np.float32)),
                "kind": ((), np.int64), "anchored": ((), bool), "anchor": ((3,), np.float32),
                "center": ((3,), np.float32)}


def _smoothstep(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Quintic smoothstep s(tau) on [0, 1] and its first three derivatives with respect to tau."""
    t = np.clip(tau, 0.0, 1.0)
    inside = (tau > 0.0) & (tau < 1.0)
    s = t**3 * (10 - 15 * t + 6 * t * t)
    ds = np.where(inside, 30 * t * t * (1 - t) ** 2, 0.0)
    dds = np.where(inside, 60 * t * (1 - t) * (1 - 2 * t), 0.0)
    ddds = np.where(inside, 60 * (1 - 6 * t + 6 * t * t), 0.0)
    return s, ds, dds, ddds


class TrajectoryEvader(HandcraftedPolicy, SlotState):
    """Evader flying a per-game sampled hover, circle or lemniscate path (``kinds`` picks the mix)."""

    role = Role.EVADER

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None, *,
                 kinds: tuple[PathKind, ...] = (PathKind.CIRCLE,), name: str | None = None,
                 **kwargs: Any) -> None:
        """Evader drawing each game's path kind uniformly from ``kinds``."""
        super().__init__(num_envs, config, seed, **kwargs)
        if not kinds:
            raise ValueError("kinds must name at least one PathKind")
        self.kinds = np.asarray([PathKind(kind) for kind in kinds], dtype=np.int64)
        self.name = name or "+".join(PathKind(kind).name.lower() for kind in kinds)
        # Slots created by growth (``act`` or a longer mask) draw from the generator of the last reset(None).
        self._define_slots(_PATH_FIELDS, size=num_envs or 0, rng=self.rng)

    # ----------------------------------------------------------------------------------- per-slot state
    def _start_slots(self, rows: np.ndarray, rng: np.random.Generator | None) -> None:
        """Draw new paths for the slots ``rows`` (int indices) and restart their clocks."""
        rng = self.rng if rng is None else rng
        count = int(rows.size)
        kind = self.kinds[rng.integers(0, len(self.kinds), size=count)]
        circle_radius = rng.uniform(*CIRCLE_RADIUS, size=count)
        lemniscate_radius = rng.uniform(*LEMNISCATE_RADIUS, size=count)
        radius = np.where(kind == PathKind.LEMNISCATE, lemniscate_radius, circle_radius)
        radius = np.where(kind == PathKind.HOVER, 0.0, radius)
        aspect = rng.uniform(*ASPECT, size=count)
        heading = rng.uniform(-np.pi, np.pi, size=count)
        phase = rng.uniform(-np.pi, np.pi, size=count)
        speed = rng.uniform(*SPEED, size=count)
        height = rng.uniform(*HEIGHT, size=count)
        # Angular rate so that the largest speed along the path is the sampled speed, then capped so the
        # peak acceleration stays below MAX_PATH_ACCEL (circle: a w^2; lemniscate: about 2 b w^2 + a w^2).
        minor = aspect * radius
        lemniscate = kind == PathKind.LEMNISCATE
        peak_speed_per_rate = np.where(lemniscate, np.hypot(radius, minor), radius)
        rate = speed / np.maximum(peak_speed_per_rate, 1e-6)
        peak_accel_per_rate2 = np.where(lemniscate, np.hypot(radius, 2.0 * minor), radius)
        rate = np.minimum(rate, np.sqrt(MAX_PATH_ACCEL / np.maximum(peak_accel_per_rate2, 1e-6)))
        rate = np.where(kind == PathKind.HOVER, 0.0, rate)
        values = {"kind": kind, "radius": radius, "aspect": aspect, "heading": heading, "rate": rate,
                  "phase": phase, "height": height, "time": 0.0, "anchored": False}
        for name, value in values.items():
            getattr(self, f"_{name}")[rows] = value

    def _reset(self, mask: np.ndarray | None, rng: np.random.Generator) -> None:
        """Sample new paths for the slots in ``mask``; ``None`` forgets every slot (``SlotState``)."""
        self._reset_slots(mask, rng)

    # ----------------------------------------------------------------------------------- geometry
    def _local_extent(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Half extents of the curve along its own axes (before the heading rotation)."""
        radius, minor = self._radius[rows], self._aspect[rows] * self._radius[rows]
        half_y = np.where(self._kind[rows] == PathKind.LEMNISCATE, 0.5 * minor, minor)
        return radius, half_y

    def _fix_path(self, rows: np.ndarray, position: np.ndarray) -> None:
        """Fix the start point and the centre of new paths so the whole curve stays inside the arena."""
        low, high = self.arena.low_array, self.arena.high_array
        ex, ey = self._local_extent(rows)
        c, s = np.abs(np.cos(self._heading[rows])), np.abs(np.sin(self._heading[rows]))
        extent = np.stack([ex * c + ey * s, ex * s + ey * c], axis=1) + WALL_MARGIN
        lower, upper = low[:2] + extent, high[:2] - extent
        center = np.empty((rows.size, 3), dtype=np.float32)
        center[:, :2] = np.clip(position[:, :2], lower, np.maximum(lower, upper))
        hover = self._kind[rows] == PathKind.HOVER
        z_low, z_high = low[2] + WALL_MARGIN, high[2] - WALL_MARGIN
        center[:, 2] = np.where(hover, np.clip(position[:, 2], z_low, z_high), self._height[rows])
        self._center[rows] = center
        self._anchor[rows] = np.where(hover[:, None], center, position)
        self._anchored[rows] = True

    def reference(self, index: np.ndarray | None = None, time: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Reference position, velocity, acceleration and jerk (M, 3) of slots ``index`` at ``time`` [s]."""
        rows = np.arange(self._size) if index is None else np.asarray(index, dtype=np.int64)
        t = self._time[rows] if time is None else np.asarray(time, dtype=np.float32)
        w = self._rate[rows]
        theta = self._phase[rows] + w * t
        a = self._radius[rows]
        b = self._aspect[rows] * a
        lem = self._kind[rows] == PathKind.LEMNISCATE
        sin, cos = np.sin(theta), np.cos(theta)
        sin2, cos2 = np.sin(2 * theta), np.cos(2 * theta)
        # Local curve and derivatives: ellipse (a cos, b sin), Gerono lemniscate (a sin, b/2 sin 2 theta).
        curve = [np.where(lem, a * sin, a * cos), np.where(lem, 0.5 * b * sin2, b * sin)]
        d1 = [np.where(lem, a * w * cos, -a * w * sin), np.where(lem, b * w * cos2, b * w * cos)]
        w2, w3 = w**2, w**3
        d2 = [np.where(lem, -a * w2 * sin, -a * w2 * cos), np.where(lem, -2 * b * w2 * sin2, -b * w2 * sin)]
        d3 = [np.where(lem, -a * w3 * cos, a * w3 * sin), np.where(lem, -4 * b * w3 * cos2, -b * w3 * cos)]
        ch, sh = np.cos(self._heading[rows]), np.sin(self._heading[rows])
        center = self._center[rows]

        def world(local: list[np.ndarray], offset: np.ndarray | None) -> np.ndarray:
            out = np.zeros((rows.size, 3), dtype=np.float32)
            out[:, 0] = ch * local[0] - sh * local[1]
            out[:, 1] = sh * local[0] + ch * local[1]
            return out if offset is None else out + offset

        path = [world(curve, center), world(d1, None), world(d2, None), world(d3, None)]
        s, ds, dds, ddds = _smoothstep(t / BLEND_TIME)
        ds, dds, ddds = ds / BLEND_TIME, dds / BLEND_TIME**2, ddds / BLEND_TIME**3
        gap = path[0] - self._anchor[rows]
        s, ds, dds, ddds = s[:, None], ds[:, None], dds[:, None], ddds[:, None]
        position = self._anchor[rows] + s * gap
        velocity = ds * gap + s * path[1]
        accel = dds * gap + 2 * ds * path[1] + s * path[2]
        jerk = ddds * gap + 3 * dds * path[1] + 3 * ds * path[2] + s * path[3]
        return position, velocity, accel, jerk

    # ----------------------------------------------------------------------------------- policy
    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Track the reference at the current time of each slot, then advance the slots' clocks."""
        rows = self._slot_rows(view.position.shape[0], index)
        fresh = ~self._anchored[rows]
        if fresh.any():
            self._fix_path(rows[fresh], view.position[fresh])
        position, velocity, accel, jerk = self.reference(rows)
        actions = self.controller.position_action(view.rotation, view.position, view.velocity, position,
                                                  velocity, accel, jerk, index=index)
        self._time[rows] += self.dt
        return actions
