"""Cascaded position/velocity controller that outputs the paper's normalized body-rate/thrust action.

The velocity-level baselines of the paper (section "Baselines") "use a cascaded PID controller and the same
500 Hz body-rate controller as the learned policies". This module is that cascade, run at the policy rate
(50 Hz) on top of the simulator's rate PID:

    position reference --P--> velocity reference --PI--> desired acceleration
        --> thrust direction (tilt-limited) + collective thrust --P on the tilt error--> body rates
        --> normalized action a in [-1, 1]^4 (inverse of ``skyduel.dynamics.action_to_command``)

Every array is batched ``(M, ...)``, numpy float32. The controller is stateful only through the integral of
the velocity error (needed to hold altitude within centimetres when mass and thrust coefficient are
randomized by Table I); that state is kept per game slot and addressed by ``index`` as in the ``Policy``
protocol (``skyduel.policy``) through ``skyduel.slots.SlotState``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from skyduel.config import Checked, bounded, non_negative, positive
from skyduel.dynamics.actions import command_to_action
from skyduel.dynamics.params import GRAVITY, QuadrotorParams
from skyduel.dynamics.state import QuadrotorState
from skyduel.errors import ConfigError
from skyduel.slots import SlotState

__all__ = ["CascadeController", "CascadeGains", "rotation_from_quaternion"]

_E3 = np.array([0.0, 0.0, 1.0], dtype=np.float32)


@dataclasses.dataclass(frozen=True)
class CascadeGains(Checked):
    """Gains and limits of the cascade (tuned in tests/dynamics/test_cascade.py on the nominal Crazyflie)."""

    position_kp: tuple[float, float, float] = non_negative((2.5, 2.5, 4.0))
    """Position error -> velocity reference [1/s]."""
    velocity_kp: tuple[float, float, float] = non_negative((5.0, 5.0, 8.0))
    """Velocity error -> acceleration [1/s]."""
    velocity_ki: tuple[float, float, float] = non_negative((1.5, 1.5, 20.0))
    """Integral of the velocity error -> acceleration [1/s^2]; removes thrust and drag biases."""
    integral_limit: float = non_negative(4.0)
    """Clamp on each component of the integral term [m/s^2] (anti-windup)."""
    integral_error_limit: float = non_negative(0.3)
    """Clamp on the velocity error entering the integral [m/s] (anti-windup during large steps)."""
    attitude_kp: float = non_negative(10.0)
    """Tilt error -> roll/pitch rate [rad/s per rad]; well below the 50 Hz loop's limit of 2/dt."""
    yaw_kp: float = non_negative(2.0)
    """Yaw error -> yaw rate [rad/s per rad], used only when a yaw reference is given."""
    max_tilt: float = bounded(math.radians(50.0), 0, math.pi / 2, low_open=True, high_open=True)
    """Largest commanded tilt of the thrust axis [rad]."""
    min_vertical_accel: float = non_negative(0.3 * GRAVITY)
    """Smallest commanded upward specific force [m/s^2], so the cascade never asks to fly inverted."""
    max_speed: float = non_negative(3.0)
    """Clamp on the velocity reference made by the position loop [m/s]."""
    thrust_margin: float = bounded(0.9, 0, 1, low_open=True)
    """Share of the thrust command limit T_max the acceleration command may use (headroom for the loops)."""
    reserved_tilt: float = positive(math.radians(15.0))
    """Tilt the vertical demand never takes from the thrust budget [rad]: the vertical specific force is
    capped at ``cos(reserved_tilt)`` of the budget, so at least ``sin(reserved_tilt)`` of it stays for the
    horizontal demand. Without it the horizontal share ``sqrt(F^2 - f_z^2)`` has an unbounded slope as f_z
    nears the budget F, and velocity-estimate errors (~0.1 m/s with motion-capture latency, times the
    vertical gain) became large horizontal swings; the slope is now at most ``cot(reserved_tilt)``.
    15 deg measured here: simulated hardware trials of FRPN vs hover capture within 22 policy steps of the
    pure simulator (was up to 65 without the reserve), FRPN pursuer_oob vs trajectory evaders under Table I
    randomization stays at 1-3 of 256 games (0-1 without; 8 of 256 with 20 deg)."""

    def __post_init__(self) -> None:
        """Check the declared ranges, then that the reserved tilt fits inside the tilt limit."""
        super().__post_init__()
        if self.reserved_tilt > self.max_tilt:
            raise ConfigError.at("reserved_tilt", f"must be in (0, max_tilt] rad, got {self.reserved_tilt!r}")


def rotation_from_quaternion(quat: np.ndarray) -> np.ndarray:
    """Return body->world rotation matrices (M, 3, 3) of unit quaternions (M, 4) scalar-first."""
    w, x, y, z = (np.asarray(quat)[:, i] for i in range(4))
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=1,
    )


class CascadeController(SlotState):
    """Batched position/velocity -> normalized-action cascade for ``num_slots`` drones at the policy rate."""

    _integral: np.ndarray  # (N, 3) integral term [m/s^2], one row per slot (``SlotState``)

    def __init__(self, params: QuadrotorParams | None = None, gains: CascadeGains | None = None,
                 dt: float = 0.02, num_slots: int | None = None) -> None:
        """Build the cascade for nominal ``params`` (thrust mapping) and loop period ``dt`` [s]."""
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError(f"dt must be a positive number of seconds, got {dt!r}")
        self.params = params or QuadrotorParams.crazyflie_brushless()
        self.gains = gains or CascadeGains()
        self.dt = float(dt)
        self._position_kp = np.asarray(self.gains.position_kp, dtype=np.float32)
        self._velocity_kp = np.asarray(self.gains.velocity_kp, dtype=np.float32)
        self._velocity_ki = np.asarray(self.gains.velocity_ki, dtype=np.float32)
        self._define_slots({"integral": ((3,), np.float32)}, size=num_slots or 0)

    @property
    def num_slots(self) -> int | None:
        """Number of slots the integral state is sized for (None until the first call)."""
        return self._size or None

    def reset(self, mask: Any | None = None) -> None:
        """Clear the integral of the slots where ``mask`` (N,) is true (None: all, resized on next use)."""
        self._reset_slots(mask)

    def hold_action(self, state: QuadrotorState, position_ref: np.ndarray,
                    velocity_ff: np.ndarray | None = None, yaw_ref: np.ndarray | None = None,
                    index: Any | None = None) -> np.ndarray:
        """Position-track from a numpy ``QuadrotorState`` (takeoff, hover, landing on hardware)."""
        rotation = rotation_from_quaternion(np.asarray(state.quat, dtype=np.float64)).astype(np.float32)
        position = np.asarray(state.pos, dtype=np.float32)
        velocity = np.asarray(state.vel, dtype=np.float32)
        return self.position_action(rotation, position, velocity, position_ref, velocity_ff, yaw_ref=yaw_ref,
                                    index=index)

    def position_action(self, rotation: np.ndarray, position: np.ndarray, velocity: np.ndarray,
                        position_ref: np.ndarray, velocity_ff: np.ndarray | None = None,
                        accel_ff: np.ndarray | None = None, jerk_ff: np.ndarray | None = None,
                        yaw_ref: np.ndarray | None = None, index: Any | None = None) -> np.ndarray:
        """Track a position reference (M, 3) with optional velocity/acceleration/jerk feed-forward."""
        error = np.asarray(position_ref, dtype=np.float32) - position
        velocity_ref = self._position_kp * error
        if velocity_ff is not None:
            velocity_ref = velocity_ref + velocity_ff
        velocity_ref = _clip_norm(velocity_ref, self.gains.max_speed)
        return self.velocity_action(rotation, velocity, velocity_ref, accel_ff, jerk_ff, yaw_ref, index)

    def velocity_action(self, rotation: np.ndarray, velocity: np.ndarray, velocity_ref: np.ndarray,
                        accel_ff: np.ndarray | None = None, jerk_ff: np.ndarray | None = None,
                        yaw_ref: np.ndarray | None = None, index: Any | None = None) -> np.ndarray:
        """Track a world velocity reference (M, 3) [m/s]; returns actions (M, 4) in [-1, 1]."""
        rotation = np.asarray(rotation, dtype=np.float32)
        error = np.asarray(velocity_ref, dtype=np.float32) - np.asarray(velocity, dtype=np.float32)
        rows = self._slot_rows(rotation.shape[0], index)
        limit = self.gains.integral_limit
        # Conditional integration: large transient errors (a step in the reference) are clipped before
        # they enter the integral, so it learns the steady biases (thrust, drag) and does not wind up.
        clipped = np.clip(error, -self.gains.integral_error_limit, self.gains.integral_error_limit)
        integral = np.clip(self._integral[rows] + self._velocity_ki * clipped * self.dt, -limit, limit)
        self._integral[rows] = integral
        accel = self._velocity_kp * error + integral
        if accel_ff is not None:
            accel = accel + accel_ff
        return self.acceleration_action(rotation, accel, jerk_ff, yaw_ref)

    def _limited_force(self, accel: np.ndarray) -> np.ndarray:
        """Desired specific force (M, 3) [m/s^2] for a world acceleration, within thrust and tilt limits."""
        gains, params = self.gains, self.params
        force = np.asarray(accel, dtype=np.float32) + GRAVITY * _E3
        # Vertical first: the thrust left after holding the vertical demand bounds the horizontal part, so
        # a weak (randomized) drone tilts less instead of sinking while it accelerates sideways. The vertical
        # part may take the budget only up to cos(reserved_tilt), which bounds how strongly noise on the
        # vertical demand moves the horizontal share (see ``CascadeGains.reserved_tilt``).
        available = gains.thrust_margin * params.thrust_max / params.mass
        vertical_limit = max(available * math.cos(gains.reserved_tilt), gains.min_vertical_accel)
        force[:, 2] = np.clip(force[:, 2], gains.min_vertical_accel, vertical_limit)
        horizontal = np.linalg.norm(force[:, :2], axis=1)
        spare = np.sqrt(np.maximum(available**2 - force[:, 2] ** 2, 0.0))
        cap = np.minimum(math.tan(gains.max_tilt) * force[:, 2], spare)
        scale = np.where(horizontal > cap, cap / np.maximum(horizontal, 1e-9), 1.0)
        force[:, :2] *= scale[:, None]
        return force

    def acceleration_action(self, rotation: np.ndarray, accel: np.ndarray, jerk_ff: np.ndarray | None = None,
                            yaw_ref: np.ndarray | None = None) -> np.ndarray:
        """Turn a desired world acceleration (M, 3) into thrust and body-rate actions (stateless)."""
        gains, params = self.gains, self.params
        rotation = np.asarray(rotation, dtype=np.float32)
        force = self._limited_force(accel)
        magnitude = np.linalg.norm(force, axis=1)
        axis_des = force / magnitude[:, None]
        axis = rotation[:, :, 2]  # current body z in the world frame
        # Collective thrust: the component of the desired force along the current thrust axis.
        thrust = params.mass * np.maximum(np.einsum("ni,ni->n", force, axis), 0.0)
        # Tilt error as a rotation vector (world frame), then in the body frame.
        cross = np.cross(axis, axis_des)
        sin_angle = np.linalg.norm(cross, axis=1)
        angle = np.arctan2(sin_angle, np.einsum("ni,ni->n", axis, axis_des))
        rotvec = cross * (angle / np.maximum(sin_angle, 1e-9))[:, None]
        body = np.einsum("nji,nj->ni", rotation, rotvec)
        omega = gains.attitude_kp * body
        if jerk_ff is not None:
            # d(axis_des)/dt from the jerk; its body-frame components give the roll/pitch rate feed-forward.
            jerk = np.asarray(jerk_ff, dtype=np.float32)
            along = np.einsum("ni,ni->n", jerk, axis_des)[:, None]
            axis_rate = (jerk - along * axis_des) / magnitude[:, None]
            axis_rate_body = np.einsum("nji,nj->ni", rotation, axis_rate)
            omega[:, 0] -= axis_rate_body[:, 1]
            omega[:, 1] += axis_rate_body[:, 0]
        if yaw_ref is None:
            omega[:, 2] = 0.0
        else:
            yaw = np.arctan2(rotation[:, 1, 0], rotation[:, 0, 0])
            yaw_error = np.angle(np.exp(1j * (np.asarray(yaw_ref) - yaw)))
            omega[:, 2] = gains.yaw_kp * yaw_error
        return command_to_action(omega.astype(np.float32), thrust.astype(np.float32), params)


def _clip_norm(vectors: np.ndarray, limit: float) -> np.ndarray:
    """Scale rows of ``vectors`` (M, 3) down to at most ``limit`` in norm."""
    norm = np.linalg.norm(vectors, axis=1, keepdims=True)
    return vectors * np.minimum(1.0, limit / np.maximum(norm, 1e-9))
