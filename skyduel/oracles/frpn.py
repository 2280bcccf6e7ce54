"""Fast-Response Proportional Navigation pursuer (Pliska et al. 2024), eq. (FRPN) of the paper.

    v_cmd = G ((1 - W) (dp + dv t_go) / t_go^2 + W dp),   t_go = |dp| / (|dv| + eps),

clipped to ``max_speed`` and tracked by the cascaded velocity controller (``skyduel.dynamics.cascade``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.oracles.base import HandcraftedPolicy, ObservationView
from skyduel.policy import Role

__all__ = ["FRPNPursuer", "PurePursuit", "frpn_velocity"]

GAIN = 5.0  # G of the paper, grid-searched against trajectory evaders
WEIGHT = 0.20  # W of the paper: share of pure pursuit
# Speed clip of the velocity command [m/s]. The paper clips to "the maximum velocity" without a number.
# In its real-world table FRPN peaked at 1.99 m/s while the learned pursuers reached 3.1-4.9 m/s; 3.5 m/s
# keeps FRPN clearly faster than the 2 m/s trajectory evaders and within the learned agents' range. Measured
# here (256 evaluation games): 2.0 m/s captures 96% of circle evaders, 3.5 m/s 100%.
MAX_SPEED = 3.5
EPSILON = 1e-3  # eps of t_go [m/s]
MIN_TIME_TO_GO = 0.05  # floor on t_go [s], one policy step plus margin, so 1/t_go^2 stays finite


def frpn_velocity(rel_position: np.ndarray, rel_velocity: np.ndarray, gain: float = GAIN,
                  weight: float = WEIGHT, max_speed: float = MAX_SPEED, eps: float = EPSILON) -> np.ndarray:
    """Return FRPN velocity commands (M, 3) from world relative position/velocity (M, 3), norm-clipped."""
    distance = np.linalg.norm(rel_position, axis=1)
    closing = np.linalg.norm(rel_velocity, axis=1)
    time_to_go = np.maximum(distance / (closing + eps), MIN_TIME_TO_GO)[:, None]
    command = gain * ((1.0 - weight) * (rel_position + rel_velocity * time_to_go) / time_to_go**2
                      + weight * rel_position)
    norm = np.linalg.norm(command, axis=1, keepdims=True)
    return (command * np.minimum(1.0, max_speed / np.maximum(norm, 1e-9))).astype(np.float32)


class FRPNPursuer(HandcraftedPolicy):
    """FRPN pursuer on the 24-d observation, flown through the cascaded velocity controller."""

    name = "frpn"
    role = Role.PURSUER

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None, *,
                 gain: float = GAIN, weight: float = WEIGHT, max_speed: float = MAX_SPEED,
                 **kwargs: Any) -> None:
        """FRPN with gain ``G``, pure-pursuit weight ``W`` and speed clip ``max_speed`` [m/s]."""
        super().__init__(num_envs, config, seed, **kwargs)
        self.gain, self.weight, self.max_speed = float(gain), float(weight), float(max_speed)

    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Velocity command from eq. (FRPN), tracked by the cascade."""
        velocity_ref = frpn_velocity(view.rel_position, view.rel_velocity, self.gain, self.weight,
                                     self.max_speed)
        return self.controller.velocity_action(view.rotation, view.velocity, velocity_ref, index=index)


class PurePursuit(HandcraftedPolicy):
    """Pure pursuit: fly straight at the evader at ``max_speed`` (a simple test opponent for the evaders)."""

    name = "pure_pursuit"
    role = Role.PURSUER

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None, *,
                 max_speed: float = 1.0, **kwargs: Any) -> None:
        """Pure pursuit capped at ``max_speed`` [m/s]."""
        super().__init__(num_envs, config, seed, **kwargs)
        self.max_speed = float(max_speed)

    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Velocity reference along the line of sight, capped at ``max_speed``."""
        velocity_ref = frpn_velocity(view.rel_position, view.rel_velocity, gain=3.0, weight=1.0,
                                     max_speed=self.max_speed)
        return self.controller.velocity_action(view.rotation, view.velocity, velocity_ref, index=index)
