"""State of the simulated Crazyflie firmware: its settings, per-drone state and high-level plans.

Used by ``skyduel.hardware.sim_link``, which emulates what the firmware does with the packets it receives.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from skyduel.errors import ConfigError
from skyduel.hardware.link import FlightPhase

__all__ = ["FirmwareConfig", "FirmwareState", "MinimumJerkPlan"]


@dataclasses.dataclass(frozen=True)
class FirmwareConfig:
    """Behaviour of the simulated firmware and radio."""

    level_out_after: float = 0.5
    """Supervisor: no setpoint for this long -> level out [s] (firmware COMMANDER_WDT_TIMEOUT_STABILIZE)."""
    motors_off_after: float = 2.0
    """Supervisor: no setpoint for this long -> motors off, locked [s] (COMMANDER_WDT_TIMEOUT_SHUTDOWN)."""
    latency: float = 0.004
    """One-way radio latency of every packet [s] (Crazyradio 2M: a few ms)."""
    packet_loss: float = 0.0
    """Probability that a packet is lost."""
    requires_arming: bool = True
    """The 2.1 Brushless must be armed before its motors spin."""
    crash_speed: float = 1.0
    """Touch-down speed above which the landing counts as a crash [m/s]."""
    battery_full: float = 4.15
    """Battery voltage at rest, fully charged [V]."""
    battery_drain: float = 0.002
    """Voltage lost per second of hover-equivalent thrust [V/s] (350 mAh, ~4 min of flight)."""
    battery_sag: float = 0.25
    """Voltage sag at full thrust [V] (internal resistance)."""
    level_out_gain: float = 8.0
    """Attitude gain used while levelling out [rad/s per rad]."""

    def __post_init__(self) -> None:
        """Check that times, rates and voltages are finite and non-negative, and the loss a probability."""
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool):
                continue
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"FirmwareConfig.{field.name} must be a finite number >= 0, got {value!r}")
        if not self.packet_loss < 1:
            raise ConfigError(f"FirmwareConfig.packet_loss must be in [0, 1), got {self.packet_loss!r}")
        if self.motors_off_after < self.level_out_after:
            raise ConfigError(f"FirmwareConfig.motors_off_after ({self.motors_off_after}) must be >= "
                              f"level_out_after ({self.level_out_after})")


@dataclasses.dataclass
class MinimumJerkPlan:
    """A minimum-jerk high-level trajectory from ``start`` to ``goal``."""

    start: np.ndarray
    goal: np.ndarray
    yaw: float
    t0: float
    duration: float
    landing: bool = False

    def reference(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity reference at ``time``."""
        tau = min(max((time - self.t0) / self.duration, 0.0), 1.0)
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        ds = 30 * tau**2 * (1 - tau) ** 2 / self.duration if tau < 1.0 else 0.0
        delta = self.goal - self.start
        return self.start + s * delta, ds * delta


@dataclasses.dataclass
class FirmwareState:
    """Per-drone firmware state."""

    phase: FlightPhase = FlightPhase.IDLE
    armed: bool = False
    plan: MinimumJerkPlan | None = None
    setpoint_kind: str = ""  # "rate" or "velocity" while streaming
    setpoint: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(4))
    last_setpoint: float = -math.inf
    link_cut_at: float = math.inf
    battery_offset: float = 0.0
    battery_override: float | None = None
    energy: float = 0.0  # hover-equivalent seconds of thrust
    crashed: bool = False
    packets_received: int = 0
    packets_lost: int = 0
    extposes: int = 0
    log: list[tuple[float, str]] = dataclasses.field(default_factory=list)
