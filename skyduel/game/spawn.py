"""Initial states of the two drones: the randomized training spawn and the fixed evaluation spawn.

Training ("Experimental Settings"): random orientation (roll and pitch uniform in +-5 deg, yaw uniform in
+-180 deg), each velocity component uniform in +-0.1 m/s, positions uniform in the arena shrunk by the
0.5 m wall clearance, pairs closer than 0.5 m redrawn (vectorized rejection sampling: every round redraws
only the rejected games). Evaluation: pursuer at (0, -1.5, 1), evader at (0, 1.5, 1), each uniform in a
0.1 m ball, level (yaw 0) and at rest. Both start with zero body rates and every rotor at hover speed.
"""

from __future__ import annotations

import enum
import math

import numpy as np

from skyduel.dynamics.params import QuadrotorParams
from skyduel.dynamics.state import QuadrotorState
from skyduel.game.config import GameConfig
from skyduel.policy import Role

__all__ = ["Condition", "quaternion_from_euler", "sample_spawn"]


class Condition(str, enum.Enum):
    """Which spawn (and whether domain randomization) a game uses."""

    TRAINING = "training"
    EVALUATION = "evaluation"

    @classmethod
    def parse(cls, value: Condition | str) -> Condition:
        """Return the condition named ``value``; raise ``ValueError`` listing the accepted names."""
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f"condition must be 'training' or 'evaluation', got {value!r}") from None


def quaternion_from_euler(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Quaternions ``(M, 4)`` (w, x, y, z) of ``R = Rz(yaw) Ry(pitch) Rx(roll)`` for angles ``(M,)`` [rad]."""
    cr, sr = np.cos(0.5 * roll), np.sin(0.5 * roll)
    cp, sp = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    cy, sy = np.cos(0.5 * yaw), np.sin(0.5 * yaw)
    return np.stack([cr * cp * cy + sr * sp * sy,
                     sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy], axis=1)


def _uniform_ball(num: int, radius: float, rng: np.random.Generator) -> np.ndarray:
    """Points ``(num, 3)`` uniform inside a ball of ``radius`` around the origin."""
    direction = rng.standard_normal((num, 3))
    direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-12)
    return direction * (radius * rng.random((num, 1)) ** (1.0 / 3.0))


def _training_positions(num: int, config: GameConfig,
                        rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Pursuer and evader positions ``(num, 3)`` with wall clearance and minimum separation."""
    spawn = config.training_spawn
    low = np.asarray(config.arena_low) + spawn.wall_clearance
    high = np.asarray(config.arena_high) - spawn.wall_clearance
    pursuer = rng.uniform(low, high, size=(num, 3))
    evader = rng.uniform(low, high, size=(num, 3))
    for _ in range(spawn.max_attempts):
        rejected = np.flatnonzero(np.linalg.norm(evader - pursuer, axis=1) < spawn.min_separation)
        if rejected.size == 0:
            return pursuer, evader
        pursuer[rejected] = rng.uniform(low, high, size=(rejected.size, 3))
        evader[rejected] = rng.uniform(low, high, size=(rejected.size, 3))
    raise RuntimeError(f"training spawn: {rejected.size} of {num} games still closer than "
                       f"{spawn.min_separation} m after {spawn.max_attempts} rounds; lower "
                       f"training_spawn.min_separation or raise training_spawn.max_attempts")


def _training_state(position: np.ndarray, config: GameConfig, rng: np.random.Generator,
                    rotor_speed: float) -> QuadrotorState:
    """Random attitude and velocity at the given positions (float32)."""
    num = position.shape[0]
    spawn = config.training_spawn
    tilt = math.radians(spawn.roll_pitch_max_deg)
    yaw_max = math.radians(spawn.yaw_max_deg)
    quat = quaternion_from_euler(rng.uniform(-tilt, tilt, num), rng.uniform(-tilt, tilt, num),
                                 rng.uniform(-yaw_max, yaw_max, num))
    velocity = rng.uniform(-spawn.velocity_max, spawn.velocity_max, size=(num, 3))
    return QuadrotorState(pos=position.astype(np.float32), quat=quat.astype(np.float32),
                          vel=velocity.astype(np.float32), omega=np.zeros((num, 3), np.float32),
                          rotor=np.full((num, 4), rotor_speed, np.float32))


def sample_spawn(num: int, config: GameConfig, rng: np.random.Generator,
                 condition: Condition | str = "training", *,
                 rotor_speed: float | None = None) -> dict[str, QuadrotorState]:
    """Draw ``num`` initial joint states ``{"pursuer": state, "evader": state}`` (numpy float32).

    ``rotor_speed`` defaults to the nominal Crazyflie hover speed. Draws come from ``rng`` only, in a fixed
    order, so the same generator state gives the same spawns.
    """
    condition = Condition.parse(condition)
    if num < 0:
        raise ValueError(f"sample_spawn: num must be >= 0, got {num}")
    if rotor_speed is None:
        rotor_speed = QuadrotorParams.crazyflie_brushless().hover_rotor_speed
    if condition is Condition.TRAINING:
        pursuer_position, evader_position = _training_positions(num, config, rng)
        pursuer = _training_state(pursuer_position, config, rng, rotor_speed)
        evader = _training_state(evader_position, config, rng, rotor_speed)
        return {str(Role.PURSUER): pursuer, str(Role.EVADER): evader}
    spawn = config.evaluation_spawn
    states = {}
    for role, nominal in ((Role.PURSUER, spawn.pursuer_position), (Role.EVADER, spawn.evader_position)):
        position = np.asarray(nominal) + _uniform_ball(num, spawn.position_radius, rng)
        states[str(role)] = QuadrotorState.at_rest(position, rotor_speed=rotor_speed)
    return states
