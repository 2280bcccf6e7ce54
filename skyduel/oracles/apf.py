"""Artificial-potential-field evader (Maarif et al. 2021), section "Baselines" of the paper.

The evader is pushed away from the pursuer by ``f_P = k_P (p_E - p_P) / |p_E - p_P|^alpha_P`` inside the
pursuer's activation radius, and away from each of the six arena faces by ``f_W = k_W n / d^alpha_W``
(``n`` the inward normal, ``d`` the distance to that face) inside the wall activation radius. The
normalized total force, scaled to ``max_speed``, is the velocity reference of the cascaded controller.
The paper writes the pursuer term with the observer's ``dp``; its sign here points away from the pursuer.

A pure repulsive field has local minima: when the pursuer comes straight at an evader in front of a wall,
the two forces cancel and the evader is pinned (in our runs a 1 m/s pure-pursuit pursuer then captured
it in a third of the games). Following the vortex-field remedy common in APF navigation, an optional
swirl term ``swirl * |f_P| * t`` is added, ``t`` the horizontal unit vector perpendicular to the line of
sight that points towards the arena centre; ``swirl=0`` gives the paper's plain field.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.oracles.base import HandcraftedPolicy, ObservationView
from skyduel.policy import Role

__all__ = ["APFEvader", "apf_force"]

K_PURSUER = 1.0  # k_P, paper
K_WALL = 1.0  # k_W, paper
ALPHA_PURSUER = 3.0  # alpha_P, paper
ALPHA_WALL = 2.0  # alpha_W, paper
# The paper does not give the activation radii or the speed. The pursuer field acts within 2.5 m (half
# the arena length, so the 3 m evaluation spawn starts just outside it); the wall fields within 0.8 m, a
# little more than the 0.5 m spawn clearance. 2 m/s is the top speed of the trajectory evaders.
PURSUER_RADIUS = 2.5
WALL_RADIUS = 0.8
MAX_SPEED = 2.0
# Below this force magnitude the reference speed shrinks linearly instead of normalizing noise [1/m^2].
FORCE_FLOOR = 0.05
MIN_DISTANCE = 0.05  # [m] floor on distances inside the 1/d^alpha terms
SWIRL = 1.0  # weight of the vortex term relative to |f_P| (tuned against a 1 m/s pure-pursuit pursuer)


def apf_force(rel_position: np.ndarray, position: np.ndarray, low: np.ndarray, high: np.ndarray,
              pursuer_radius: float = PURSUER_RADIUS, wall_radius: float = WALL_RADIUS,
              swirl: float = SWIRL) -> np.ndarray:
    """Total repulsive force (M, 3) on the evader; ``rel_position`` is pursuer minus evader (world)."""
    away = -rel_position
    distance = np.maximum(np.linalg.norm(away, axis=1, keepdims=True), MIN_DISTANCE)
    force = np.where(distance < pursuer_radius, K_PURSUER * away / distance**ALPHA_PURSUER, 0.0)
    if swirl:
        tangent = np.stack([-away[:, 1], away[:, 0], np.zeros_like(away[:, 0])], axis=1)
        to_center = 0.5 * (low + high) - position
        side = np.where(np.einsum("ni,ni->n", tangent, to_center) < 0.0, -1.0, 1.0)[:, None]
        tangent = side * tangent / np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-6)
        force = force + swirl * np.linalg.norm(force, axis=1, keepdims=True) * tangent
    to_low = np.maximum(position - low, MIN_DISTANCE)  # distance to the faces x=low etc., pushed +
    to_high = np.maximum(high - position, MIN_DISTANCE)
    force = force + np.where(to_low < wall_radius, K_WALL / to_low**ALPHA_WALL, 0.0)
    force = force - np.where(to_high < wall_radius, K_WALL / to_high**ALPHA_WALL, 0.0)
    return force.astype(np.float32)


class APFEvader(HandcraftedPolicy):
    """Reactive evader following the normalized potential-field force at ``max_speed``."""

    name = "apf"
    role = Role.EVADER

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None, *,
                 max_speed: float = MAX_SPEED, pursuer_radius: float = PURSUER_RADIUS,
                 wall_radius: float = WALL_RADIUS, swirl: float = SWIRL, **kwargs: Any) -> None:
        """APF evader with speed ``max_speed`` [m/s], activation radii [m] and vortex weight ``swirl``."""
        super().__init__(num_envs, config, seed, **kwargs)
        self.swirl = float(swirl)
        self.max_speed = float(max_speed)
        self.pursuer_radius, self.wall_radius = float(pursuer_radius), float(wall_radius)

    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Velocity reference along the normalized force."""
        force = apf_force(view.rel_position, view.position, self.arena.low_array, self.arena.high_array,
                          self.pursuer_radius, self.wall_radius, self.swirl)
        magnitude = np.linalg.norm(force, axis=1, keepdims=True)
        velocity_ref = self.max_speed * force / np.maximum(magnitude, FORCE_FLOOR)
        return self.controller.velocity_action(view.rotation, view.velocity, velocity_ref, index=index)
