"""``GeofenceConfig``: the settings of the geofence filter on a learned actor
(``skyduel.oracles.ppo.geofence``).

Torch-free, so that run and PPO configs can hold it without importing the learner.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from skyduel.config import Checked, non_negative, positive
from skyduel.errors import ConfigError

__all__ = ["GeofenceConfig"]

_ROLES = ("pursuer", "evader")


@dataclasses.dataclass(frozen=True)
class GeofenceConfig(Checked):
    """Settings of the geofence filter (module docstring); ``roles`` is read by a population run."""

    config_label: ClassVar[str] = "geofence."

    braking_acceleration: float = positive(6.0)
    """Deceleration a_b the barrier assumes [m/s^2]; the cascade's 50 deg tilt limit allows ~11 m/s^2 level,
    the attitude loop's lag (``lag``) and the thrust headroom take the rest."""
    margin: float = non_negative(0.1)
    """Distance kept from each face after braking [m] (the capture radius is 0.1 m, Table I)."""
    band: float = positive(0.3)
    """Width of the blend [m]: the filter starts acting when less than ``band`` of room is left (a drone at
    rest: within ``margin + band`` of a face, where it only stops the policy accelerating towards it)."""
    lag: float = non_negative(0.3)
    """Look-ahead of the position [s]: the brake needs the attitude loop (gain 10 /s) to turn the thrust
    axis round, 0.2-0.3 s from a hard tilt towards the face. Measured on a pursuer that dashes at 3.5 m/s
    into a wall (``tests/oracles/ppo/test_geofence.py``), 64 games per condition, flights out
    (evaluation, training): lag 0.1 -> 64, 59; 0.2 -> 0, 4; 0.3 -> 0, 0 (a_b 6, band 0.3); with a_b 3-4
    and band 0.3 even 0.3 s lets some through."""
    arena_size: tuple[float, float, float] = positive((4.0, 5.0, 2.0))
    """Arena extent along x, y, z [m] (``GameConfig.arena_size``; a run checks that they agree)."""
    roles: tuple[str, ...] = ("pursuer", "evader")
    """Roles whose learned members fly through the filter (a population run's ``[oracles.geofence]``)."""

    def __post_init__(self) -> None:
        """Check the ranges and the roles."""
        super().__post_init__()
        if len(self.arena_size) != 3:
            raise ConfigError(f"geofence.arena_size: expected 3 values, got {self.arena_size!r}")
        unknown = [role for role in self.roles if role not in _ROLES]
        if unknown:
            raise ConfigError(f"geofence.roles: unknown role {unknown[0]!r}; use pursuer and/or evader")
