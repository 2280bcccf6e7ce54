"""The held-out evaders (``skyduel.oracles.heldout``): jink, sidestep and wall runner.

Each differs in kind from the training pool's evaders (the smooth periodic hover/circle/lemniscate paths
and the APF's memoryless repulsive field), see the class docstrings. All are vectorized over games, fly a
world velocity reference through the cascaded controller, and keep out of the walls with the same
speed limit ``wall_limited`` (the speed towards a face shrinks to zero ``WALL_STOP`` from it).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.oracles.base import HandcraftedPolicy, ObservationView
from skyduel.policy import Role
from skyduel.slots import SlotState

__all__ = ["JinkEvader", "SidestepEvader", "WallRunnerEvader", "wall_limited"]

# Wall keeping: the speed towards a face may be at most WALL_GAIN (distance - WALL_STOP). 0.3 m leaves the
# cascade's overshoot at 2 m/s (about 0.1 m) inside the arena; 2.5 1/s brakes from 2 m/s within ~0.8 m,
# the APF's wall activation radius.
WALL_STOP = 0.3  # [m]
WALL_GAIN = 2.5  # [1/s]
HEIGHT_GAIN = 1.5  # [1/s] proportional height hold of the sidestep and the wall runner
# [m/s] Top speed of the held-out evaders, above the training pool's 2 m/s: at 2 m/s FRPN (3.5 m/s) captured
# all 128 evaluation games of the sidestep and the wall runner (measured); at 2.5 m/s it captures 79-90%.
MAX_SPEED = 2.5


def wall_limited(velocity: np.ndarray, position: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Clip each velocity component towards a face to ``WALL_GAIN (distance - WALL_STOP)`` (>= 0)."""
    towards_high = np.maximum(WALL_GAIN * (high - position - WALL_STOP), 0.0)
    towards_low = np.maximum(WALL_GAIN * (position - low - WALL_STOP), 0.0)
    return np.clip(velocity, -towards_low, towards_high).astype(np.float32)


def _horizontal_unit(vector: np.ndarray) -> np.ndarray:
    """The horizontal part of ``vector`` (M, 3) normalized (zero vectors give +x)."""
    flat = vector.copy()
    flat[:, 2] = 0.0
    norm = np.linalg.norm(flat, axis=1, keepdims=True)
    flat[:, 0] = np.where(norm[:, 0] < 1e-6, 1.0, flat[:, 0])
    return flat / np.maximum(norm, 1e-6)


# ----------------------------------------------------------------------------------- jink
JINK_SEGMENTS = 32  # segments per game; 32 x 0.5 s covers twice the 10 s horizon, then they repeat
JINK_DURATION = (0.5, 1.0)  # [s] how long one velocity reference is held (the brief's 0.5-1.0 s)
JINK_SPEED = (1.5, 3.0)  # [m/s] segment speeds; the wall limit keeps the flown speed near 2.5 m/s at most
JINK_CLIMB = 0.3  # largest vertical share of a segment's velocity (the arena is 2 m high)


class JinkEvader(HandcraftedPolicy, SlotState):
    """Random piecewise-constant velocity, redrawn every 0.5-1.0 s, blind to the pursuer ("jinking").

    Differs in kind from the training pool: the trajectory evaders fly smooth periodic curves a
    predictor can extrapolate, and the APF reacts to the pursuer; the jink evader never reacts, but its
    heading jumps at random times, which defeats lead (proportional-navigation) pursuit. The jink is the
    classic unpredictable evasive manoeuvre of air combat (R. Shaw, "Fighter Combat: Tactics and
    Maneuvering", 1985). Each game's schedule of segments (direction, climb, speed, duration) is drawn
    at ``reset`` from the generator passed to it, so a game depends only on its own seed.
    """

    name = "jink"
    role = Role.EVADER

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None,
                 **kwargs: Any) -> None:
        """Jink evader; its per-game schedules come from the ``reset`` generator (else its own)."""
        super().__init__(num_envs, config, seed, **kwargs)
        fields = {"schedule": ((JINK_SEGMENTS, 4), np.float32), "segment": ((), np.int64),
                  "clock": ((), np.float32)}
        self._define_slots(fields, size=num_envs or 0, rng=self.rng)

    def _start_slots(self, rows: np.ndarray, rng: np.random.Generator | None) -> None:
        """Draw each new game's segments: azimuth, climb share, speed and duration."""
        rng = self.rng if rng is None else rng
        shape = (rows.size, JINK_SEGMENTS)
        schedule = np.stack([rng.uniform(-np.pi, np.pi, shape), rng.uniform(-JINK_CLIMB, JINK_CLIMB, shape),
                             rng.uniform(*JINK_SPEED, shape), rng.uniform(*JINK_DURATION, shape)], axis=-1)
        self._schedule[rows] = schedule
        self._segment[rows] = 0
        self._clock[rows] = schedule[:, 0, 3]

    def _reset(self, mask: np.ndarray | None, rng: np.random.Generator) -> None:
        """New schedules for the slots in ``mask``; ``None`` forgets every slot."""
        self._reset_slots(mask, rng)

    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Fly the current segment's velocity (wall-limited), then advance the slots' clocks."""
        rows = self._slot_rows(view.position.shape[0], index)
        segment = self._schedule[rows, self._segment[rows] % JINK_SEGMENTS]
        azimuth, climb, speed = segment[:, 0], segment[:, 1], segment[:, 2]
        level = np.sqrt(1.0 - climb**2)
        direction = np.stack([level * np.cos(azimuth), level * np.sin(azimuth), climb], axis=1)
        velocity_ref = wall_limited(speed[:, None] * direction, view.position, self.arena.low_array,
                                    self.arena.high_array)
        actions = self.controller.velocity_action(view.rotation, view.velocity, velocity_ref, index=index)
        clock = self._clock[rows] - self.dt
        expired = clock <= 0.0
        segment_index = self._segment[rows] + expired
        next_duration = self._schedule[rows, segment_index % JINK_SEGMENTS, 3]
        self._segment[rows] = segment_index
        self._clock[rows] = np.where(expired, clock + next_duration, clock)
        return actions


# ----------------------------------------------------------------------------------- sidestep
SIDESTEP_BREAK = 1.2  # [m] the pursuer distance at which the evader breaks sideways
SIDESTEP_DRIFT = 0.6  # [m/s] speed of the drift towards the arena centre before the break
SIDESTEP_LOOKAHEAD = 0.8  # [m] the side switches when a wall is this close along the break heading
SIDESTEP_HEIGHT = 1.0  # [m] held height: the evaluation spawn's


class SidestepEvader(HandcraftedPolicy, SlotState):
    """Late break perpendicular to the line of sight, committed to one side until a wall blocks it.

    Differs in kind from the APF: the APF flees away from the pursuer along a memoryless force whose
    side (its vortex term) is re-chosen every step and whose speed grows as the pursuer nears; this
    evader waits near the arena centre until the pursuer is within ``SIDESTEP_BREAK``, then dashes at
    full speed at right angles to the line of sight and keeps that side (state per game) until a wall
    is ``SIDESTEP_LOOKAHEAD`` ahead. Perpendicular flight near capture is the optimal heading of a
    slower, more agile evader (R. Isaacs, "Differential Games", 1965, the homicidal chauffeur): a
    faster pursuer overshoots and has to turn.
    """

    name = "sidestep"
    role = Role.EVADER

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None,
                 *, max_speed: float = MAX_SPEED, **kwargs: Any) -> None:
        """Sidestep evader breaking at ``max_speed`` [m/s]."""
        super().__init__(num_envs, config, seed, **kwargs)
        self.max_speed = float(max_speed)
        self._define_slots({"side": ((), np.float32)}, size=num_envs or 0, rng=self.rng)

    def _reset(self, mask: np.ndarray | None, rng: np.random.Generator) -> None:
        """Forget the chosen side of the slots in ``mask`` (0: chosen on the next break)."""
        self._reset_slots(mask, rng)

    def _wall_ahead(self, position: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """Horizontal distance (M,) from ``position`` to the arena wall along the unit ``direction``."""
        low, high = self.arena.low_array[:2], self.arena.high_array[:2]
        step = direction[:, :2]
        safe = np.where(np.abs(step) < 1e-6, 1e-6, step)
        bound = np.where(step > 0.0, high, low)
        return np.min(np.where(np.abs(step) < 1e-6, np.inf, (bound - position[:, :2]) / safe), axis=1)

    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Drift to the centre, or break sideways within ``SIDESTEP_BREAK`` of the pursuer."""
        rows = self._slot_rows(view.position.shape[0], index)
        low, high = self.arena.low_array, self.arena.high_array
        away = _horizontal_unit(-view.rel_position)
        tangent = np.stack([-away[:, 1], away[:, 0], np.zeros_like(away[:, 0])], axis=1)
        side = self._side[rows]
        to_centre = 0.5 * (low + high) - view.position
        centre_side = np.where(np.einsum("ni,ni->n", tangent, to_centre) < 0.0, -1.0, 1.0)
        side = np.where(side == 0.0, centre_side, side)
        blocked = self._wall_ahead(view.position, side[:, None] * tangent) < SIDESTEP_LOOKAHEAD
        side = np.where(blocked, -side, side).astype(np.float32)
        distance = np.linalg.norm(view.rel_position, axis=1)
        breaking = distance < SIDESTEP_BREAK
        self._side[rows] = np.where(breaking, side, 0.0)
        drift = to_centre * np.minimum(1.0, SIDESTEP_DRIFT / np.maximum(np.linalg.norm(to_centre, axis=1,
                                                                                      keepdims=True), 1e-6))
        velocity_ref = np.where(breaking[:, None], self.max_speed * side[:, None] * tangent, drift)
        velocity_ref[:, 2] = HEIGHT_GAIN * (SIDESTEP_HEIGHT - view.position[:, 2])
        velocity_ref = wall_limited(velocity_ref, view.position, low, high)
        return self.controller.velocity_action(view.rotation, view.velocity, velocity_ref, index=index)


# ----------------------------------------------------------------------------------- wall runner
RUNNER_INSET = 0.5  # [m] the loop's distance from the side walls (the spawn's wall clearance)
RUNNER_HEIGHT = 1.0  # [m] the loop's height (the evaluation spawn's)
RUNNER_LOOKAHEAD = 0.5  # [m] arc length to the carrot point the runner steers at
RUNNER_SPEED = MAX_SPEED  # [m/s] at 1.8 m/s FRPN captured every game (measured)
RUNNER_THREAT = 1.5  # [m] the runner reverses when the pursuer is this close and ahead of it
RUNNER_COOLDOWN = 1.0  # [s] the least time between two reversals (no chattering)


class WallRunnerEvader(HandcraftedPolicy, SlotState):
    """Laps the arena perimeter at a fixed height, reversing when the pursuer gets ahead of it.

    Differs in kind from the training pool: the trajectory evaders' curves stay near their centre,
    inside the arena, and APF is pushed off the walls; the wall runner uses the longest loop the
    arena has (a rectangle ``RUNNER_INSET`` inside the side walls), so a pursuer that cuts across has
    to brake at a wall, and it reacts only by turning back (a cooldown apart) when the pursuer is
    within ``RUNNER_THREAT`` and in front of it. Each game's lap direction is drawn at ``reset``.
    """

    name = "wall_runner"
    role = Role.EVADER

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None,
                 *, speed: float = RUNNER_SPEED, **kwargs: Any) -> None:
        """Wall runner lapping at ``speed`` [m/s]."""
        super().__init__(num_envs, config, seed, **kwargs)
        self.speed = float(speed)
        low, high = self.arena.low_array[:2] + RUNNER_INSET, self.arena.high_array[:2] - RUNNER_INSET
        self._corners = np.array([low, [high[0], low[1]], high, [low[0], high[1]]], dtype=np.float32)
        self._edges = np.roll(self._corners, -1, axis=0) - self._corners
        self._lengths = np.linalg.norm(self._edges, axis=1)
        self._starts = np.concatenate([[0.0], np.cumsum(self._lengths)[:-1]]).astype(np.float32)
        self._perimeter = float(self._lengths.sum())
        fields = {"direction": ((), np.float32), "cooldown": ((), np.float32)}
        self._define_slots(fields, size=num_envs or 0, rng=self.rng)

    def _start_slots(self, rows: np.ndarray, rng: np.random.Generator | None) -> None:
        """Draw each new game's lap direction (+1 counter-clockwise, -1 clockwise)."""
        rng = self.rng if rng is None else rng
        self._direction[rows] = np.where(rng.random(rows.size) < 0.5, -1.0, 1.0)
        self._cooldown[rows] = 0.0

    def _reset(self, mask: np.ndarray | None, rng: np.random.Generator) -> None:
        """New lap directions for the slots in ``mask``; ``None`` forgets every slot."""
        self._reset_slots(mask, rng)

    def _arc(self, points: np.ndarray) -> np.ndarray:
        """Arc length (M,) of the loop point nearest each horizontal point (M, 2)."""
        offset = points[:, None, :] - self._corners[None]
        fraction = np.clip(np.einsum("nki,ki->nk", offset, self._edges) / self._lengths**2, 0.0, 1.0)
        nearest = self._corners[None] + fraction[..., None] * self._edges[None]
        edge = np.argmin(np.linalg.norm(points[:, None, :] - nearest, axis=2), axis=1)
        return self._starts[edge] + fraction[np.arange(points.shape[0]), edge] * self._lengths[edge]

    def _point(self, arc: np.ndarray) -> np.ndarray:
        """The loop's horizontal point (M, 2) at arc length ``arc`` (M,), wrapped."""
        arc = np.mod(arc, self._perimeter)
        edge = np.clip(np.searchsorted(self._starts, arc, side="right") - 1, 0, 3)
        fraction = (arc - self._starts[edge]) / self._lengths[edge]
        return self._corners[edge] + fraction[:, None] * self._edges[edge]

    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Steer at a carrot point ahead on the loop; turn back when the pursuer is close ahead."""
        rows = self._slot_rows(view.position.shape[0], index)
        own_arc = self._arc(view.position[:, :2])
        pursuer_arc = self._arc(view.opponent_position[:, :2])
        gap = np.mod(pursuer_arc - own_arc + 0.5 * self._perimeter, self._perimeter) - 0.5 * self._perimeter
        direction = self._direction[rows]
        ahead = (gap * direction > 0.0) & (np.linalg.norm(view.rel_position, axis=1) < RUNNER_THREAT)
        turn = ahead & (self._cooldown[rows] <= 0.0)
        direction = np.where(turn, -direction, direction)
        self._direction[rows] = direction
        self._cooldown[rows] = np.where(turn, RUNNER_COOLDOWN, self._cooldown[rows] - self.dt)
        carrot = self._point(own_arc + direction * RUNNER_LOOKAHEAD)
        heading = np.zeros_like(view.position)
        heading[:, :2] = carrot - view.position[:, :2]
        heading /= np.maximum(np.linalg.norm(heading, axis=1, keepdims=True), 1e-6)
        velocity_ref = self.speed * heading
        velocity_ref[:, 2] = HEIGHT_GAIN * (RUNNER_HEIGHT - view.position[:, 2])
        velocity_ref = wall_limited(velocity_ref, view.position, self.arena.low_array, self.arena.high_array)
        return self.controller.velocity_action(view.rotation, view.velocity, velocity_ref, index=index)
