"""A smooth geofence filter on the actor's action, trained with the policy: braking before the arena's faces.

Most held-out losses of the learned agents are their own flights out of the arena, at speeds from which
a Crazyflie cannot stop in the room left (``papers/amspbh/README.md``). A shield put on at evaluation time
(Alshiekh et al., "Safe Reinforcement Learning via Shielding", AAAI 2018) switched hard between the policy
and a brake and did not help. This filter is smooth and sits inside the policy during training as well, so
the learner sees its effect as part of the environment (PPO's likelihood ratio is on the actor's own
action; the filter is a fixed function of the observation and that action) and the deployed actor carries
it (``DeterministicActor``).

Per face ``f`` of the arena (outward normal ``n_f``), from the observation of eq. (obs) alone:

- ``d_f``: distance of the position predicted ``lag`` seconds ahead (``p + lag v``) to the face;
- ``s_f = max(n_f . v, 0)``: the approach speed;
- the barrier ``h_f = d_f - margin - s_f^2 / (2 a_b)``: room left after braking at ``a_b``
  (``braking_acceleration``), in the spirit of a control barrier function's stopping-distance barrier
  (Ames et al., "Control Barrier Functions: Theory and Applications", ECC 2019);
- the blend weight ``beta_f = smoothstep((band - h_f) / band)``, 0 while ``h_f >= band``, 1 at ``h_f <= 0``.

The brake keeps the acceleration the policy's thrust gives along the current thrust axis (``R e3 T / m -
g e3``) except towards a face it approaches: there the acceleration towards the face is capped at minus the
deceleration that stops the drone ``margin`` before it (``s_f^2 / (2 (d_f - margin))``, at most ``a_b``),
by ``beta_f``; a drone at rest near a face may move along it and away from it, only not towards it. The
cascade's stateless acceleration-to-action map (``skyduel.dynamics.cascade.CascadeController
.acceleration_action``, ported to torch here and tested against it) turns that into rates and thrust,
keeping the policy's yaw rate. The action is ``(1 - beta) a_policy + beta a_brake``, ``beta = max_f
beta_f``.

Limits: the filter assumes the nominal Crazyflie (``QuadrotorParams.crazyflie_brushless``) and the
cascade's default gains; it is not in the C export for onboard flight (``c_export`` refuses it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch
from torch import nn

from skyduel.dynamics.cascade import CascadeGains
from skyduel.dynamics.params import GRAVITY, QuadrotorParams
from skyduel.game.observation import OBS_SLICES
from skyduel.oracles.geofence_config import GeofenceConfig
from skyduel.policy import Policy

__all__ = ["Geofence", "GeofenceConfig", "GeofencedPolicy", "acceleration_to_action", "blend_weights"]


def _world_state(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Rotation (M, 3, 3) body -> world, world position (M, 3) and world velocity (M, 3) of observations."""
    rotation = obs[:, OBS_SLICES["rotation"]].reshape(-1, 3, 3)
    velocity = torch.einsum("nij,nj->ni", rotation, obs[:, OBS_SLICES["velocity_body"]])
    return rotation, obs[:, OBS_SLICES["position"]], velocity


def _faces(obs: torch.Tensor, config: GeofenceConfig, upper: torch.Tensor,
           lower: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Per face (M, 6: the upper x, y, z faces, then the lower ones; the arena is ``lower`` to ``upper``)
    the distance of the position predicted ``lag`` ahead, the approach speed, and the rotation (M, 3, 3)."""
    rotation, position, velocity = _world_state(obs)
    ahead = position + config.lag * velocity
    distance = torch.cat([upper - ahead, ahead - lower], dim=1)
    speed = torch.cat([velocity, -velocity], dim=1).clamp(min=0.0)
    return distance, speed, rotation


def _arena_corners(config: GeofenceConfig) -> tuple[torch.Tensor, torch.Tensor]:
    """The arena's upper and lower corners (3,) [m]: ``[-x/2, -y/2, 0]`` to ``[x/2, y/2, z]``."""
    x, y, z = (float(v) for v in config.arena_size)
    return torch.tensor([x / 2, y / 2, z]), torch.tensor([-x / 2, -y / 2, 0.0])


def blend_weights(obs: torch.Tensor, config: GeofenceConfig) -> torch.Tensor:
    """Per face the blend weights ``beta_f`` (M, 6: the upper x, y, z faces, then the lower ones)."""
    upper, lower = (corner.to(obs) for corner in _arena_corners(config))
    distance, speed, _ = _faces(obs, config, upper, lower)
    return _smooth_weights(distance, speed, config)


def _smooth_weights(distance: torch.Tensor, speed: torch.Tensor, config: GeofenceConfig) -> torch.Tensor:
    """``smoothstep((band - h_f) / band)`` of the barrier ``h_f`` of each face."""
    barrier = distance - config.margin - speed.square() / (2.0 * config.braking_acceleration)
    x = ((config.band - barrier) / config.band).clamp(0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def acceleration_to_action(rotation: torch.Tensor, accel: torch.Tensor, yaw_action: torch.Tensor,
                           params: QuadrotorParams, gains: CascadeGains) -> torch.Tensor:
    """The cascade's stateless map from a desired world acceleration (M, 3) to actions (M, 4) in [-1, 1],
    with the yaw action given (the torch twin of ``CascadeController.acceleration_action``)."""
    force = accel + torch.cat([torch.zeros_like(accel[:, :2]), torch.full_like(accel[:, 2:], GRAVITY)], dim=1)
    available = gains.thrust_margin * params.thrust_max / params.mass
    vertical_limit = max(available * math.cos(gains.reserved_tilt), gains.min_vertical_accel)
    vertical = force[:, 2].clamp(gains.min_vertical_accel, vertical_limit)
    horizontal = force[:, :2]
    norm = horizontal.norm(dim=1)
    spare = (available**2 - vertical.square()).clamp(min=0.0).sqrt()
    cap = torch.minimum(math.tan(gains.max_tilt) * vertical, spare)
    scale = torch.where(norm > cap, cap / norm.clamp(min=1e-9), torch.ones_like(norm))
    force = torch.cat([horizontal * scale[:, None], vertical[:, None]], dim=1)
    axis_desired = force / force.norm(dim=1, keepdim=True)
    axis = rotation[:, :, 2]
    thrust = params.mass * (force * axis).sum(dim=1).clamp(min=0.0)
    cross = torch.stack([axis[:, 1] * axis_desired[:, 2] - axis[:, 2] * axis_desired[:, 1],
                         axis[:, 2] * axis_desired[:, 0] - axis[:, 0] * axis_desired[:, 2],
                         axis[:, 0] * axis_desired[:, 1] - axis[:, 1] * axis_desired[:, 0]], dim=1)
    sine = cross.norm(dim=1)
    angle = torch.atan2(sine, (axis * axis_desired).sum(dim=1))
    body = torch.einsum("nji,nj->ni", rotation, cross * (angle / sine.clamp(min=1e-9))[:, None])
    rates = gains.attitude_kp * body[:, :2] / params.omega_max_xy
    thrust_action = thrust * (2.0 / params.thrust_max) - 1.0
    return torch.cat([rates, yaw_action[:, None], thrust_action[:, None]], dim=1).clamp(-1.0, 1.0)


class Geofence(nn.Module):
    """The filter as a module without parameters: ``forward(obs, actions) -> filtered actions`` (M, 4)."""

    def __init__(self, config: GeofenceConfig, params: QuadrotorParams | None = None,
                 gains: CascadeGains | None = None) -> None:
        """Filter with ``config`` for the nominal drone ``params`` and the cascade ``gains``."""
        super().__init__()
        self.config = config
        self.params = params or QuadrotorParams.crazyflie_brushless()
        self.gains = gains or CascadeGains()
        upper, lower = _arena_corners(config)
        self.register_buffer("upper", upper, persistent=False)  # constants, not in any state dict
        self.register_buffer("lower", lower, persistent=False)

    def forward(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Blend ``actions`` (M, 4) in [-1, 1] towards the brake where the observation ``obs`` (M, 24) is
        near a face (module docstring)."""
        config = self.config
        distance, speed, rotation = self._faces(obs)
        weights = _smooth_weights(distance, speed, config)
        beta = weights.amax(dim=1)
        thrust = (actions[:, 3] + 1.0) * (0.5 * self.params.thrust_max)
        accel = rotation[:, :, 2] * (thrust / self.params.mass)[:, None]
        accel = torch.cat([accel[:, :2], accel[:, 2:] - GRAVITY], dim=1)
        # The deceleration that stops the drone ``margin`` before each face, capped at a_b; the brake
        # keeps the policy's acceleration except where it approaches a face faster than that allows.
        room = (distance - config.margin).clamp(min=0.02)
        needed = (speed.square() / (2.0 * room)).clamp(max=config.braking_acceleration)
        outward = torch.cat([accel, -accel], dim=1)  # acceleration towards each face
        excess = weights * (outward + needed).clamp(min=0.0)
        accel = accel - excess[:, :3] + excess[:, 3:]
        braking = acceleration_to_action(rotation, accel, actions[:, 2], self.params, self.gains)
        return actions + beta[:, None] * (braking - actions)

    def _faces(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``_faces`` of ``obs`` with this filter's arena corners."""
        return _faces(obs, self.config, self.upper.to(obs.dtype), self.lower.to(obs.dtype))

    def engaged(self, obs: torch.Tensor) -> torch.Tensor:
        """The blend weight ``beta`` (M,) of each observation: 0 where the filter leaves the action alone."""
        distance, speed, _ = self._faces(obs)
        return _smooth_weights(distance, speed, self.config).amax(dim=1)


class GeofencedPolicy:
    """Any ``Policy`` (handcrafted or learned, numpy or torch in/out) flown through the geofence filter: to
    compare a handcrafted policy with learned members that carry the filter on the same footing."""

    def __init__(self, policy: Policy, config: GeofenceConfig | None = None) -> None:
        """Wrap ``policy``; ``config``: the filter's settings (default ``GeofenceConfig()``)."""
        self.policy = policy
        self.role = policy.role
        self.name = f"{policy.name}+geofence"
        self.geofence = Geofence(config or GeofenceConfig())

    def act(self, obs: Any, index: Any | None = None) -> Any:
        """The wrapped policy's actions (M, 4), filtered."""
        actions = self.policy.act(obs, index)
        if isinstance(obs, torch.Tensor):
            with torch.no_grad():
                return self.geofence(obs.float(), torch.as_tensor(actions, device=obs.device).float())
        with torch.no_grad():
            filtered = self.geofence(torch.from_numpy(np.asarray(obs, dtype=np.float32)),
                                     torch.from_numpy(np.asarray(actions, dtype=np.float32)))
        return filtered.numpy()

    def reset(self, mask: Any | None = None, rng: Any | None = None) -> None:
        """Reset the wrapped policy."""
        self.policy.reset(mask, rng)
