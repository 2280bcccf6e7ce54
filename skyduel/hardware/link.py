"""The ``CrazyflieLink`` protocol: what the trial runner needs from one Crazyflie, real or simulated.

Units are SI and frames are the paper's: world ENU-style (z up), body FLU (x forward, y left, z up), body
rates in rad/s, collective thrust in newtons, yaw in radians. Implementations translate to firmware units.
"""

from __future__ import annotations

import dataclasses
import enum
from typing import Protocol, runtime_checkable

from skyduel.errors import SkyduelError

__all__ = ["CrazyflieLink", "FlightPhase", "LinkError", "Telemetry"]


class LinkError(SkyduelError, RuntimeError):
    """The radio link to a Crazyflie failed or the Crazyflie cannot be driven (firmware, platform)."""


class FlightPhase(str, enum.Enum):
    """What is commanding the motors, as the supervisor sees it."""

    IDLE = "idle"  # motors off, ready to arm or take off
    HIGH_LEVEL = "high_level"  # onboard high-level commander (takeoff, go_to, land)
    LOW_LEVEL = "low_level"  # streamed rate/thrust or velocity setpoints
    LEVEL_OUT = "level_out"  # watchdog: no setpoint for 500 ms, attitude levelled, last thrust kept
    LOCKED = "locked"  # watchdog (2 s) or emergency stop: motors off until restart


@dataclasses.dataclass(frozen=True)
class Telemetry:
    """A snapshot of the vehicle's health, as last received over the link."""

    battery_voltage: float
    """Battery voltage [V] (NaN when unknown)."""
    phase: FlightPhase
    """Supervisor state."""
    armed: bool
    """Whether the motors are armed."""
    link_ok: bool
    """False once the link has been lost."""
    link_quality: float
    """Share of recent packets acknowledged, 0..1 (1.0 when unknown)."""


@runtime_checkable
class CrazyflieLink(Protocol):
    """One Crazyflie the runner can fly: connection, arming, high-level moves and streamed setpoints."""

    name: str

    def connect(self) -> None:
        """Open the link, check the firmware, configure estimator and controller; raises ``LinkError``."""
        ...

    def close(self) -> None:
        """Close the link; refuses (``LinkError``) while the vehicle is flying."""
        ...

    def arm(self, armed: bool = True) -> None:
        """Arm (or disarm) the motors."""
        ...

    def takeoff(self, height: float, duration: float) -> None:
        """Climb vertically to ``height`` [m] over ``duration`` [s] with the onboard high-level commander."""
        ...

    def go_to(self, position: tuple[float, float, float], yaw: float, duration: float) -> None:
        """Fly to an absolute world ``position`` [m] and ``yaw`` [rad] over ``duration`` [s]."""
        ...

    def land(self, height: float, duration: float) -> None:
        """Descend to ``height`` [m] over ``duration`` [s] and stop the motors."""
        ...

    def send_rate_thrust(self, roll_rate: float, pitch_rate: float, yaw_rate: float,
                         thrust_newton: float) -> None:
        """Stream one body-rate [rad/s] and collective thrust [N] setpoint (the paper's action space)."""
        ...

    def send_velocity_world(self, vx: float, vy: float, vz: float, yaw_rate: float) -> None:
        """Stream one world-frame velocity [m/s] and yaw rate [rad/s] setpoint."""
        ...

    def send_extpose(self, position: tuple[float, float, float],
                     quaternion_wxyz: tuple[float, float, float, float]) -> None:
        """Feed one motion-capture pose to the onboard estimator."""
        ...

    def notify_setpoint_stop(self) -> None:
        """End streaming so the high-level commander may take over again."""
        ...

    def emergency_stop(self) -> None:
        """Cut the motors at once."""
        ...

    def telemetry(self) -> Telemetry:
        """Return the latest health snapshot."""
        ...
