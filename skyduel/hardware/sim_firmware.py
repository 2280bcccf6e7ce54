"""State of the simulated Crazyflie firmware: its settings, per-drone state and high-level plans.

Used by ``skyduel.hardware.sim_link``, which emulates what the firmware does with the packets it receives.
"""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np

from skyduel.config import Checked, bounded, non_negative
from skyduel.errors import ConfigError
from skyduel.hardware.link import FlightPhase

__all__ = ["FirmwareConfig", "FirmwareState", "MinimumJerkPlan"]


@dataclasses.dataclass(frozen=True)
class FirmwareConfig(Checked):
    """Behaviour of the simulated firmware and radio."""

    config_label: ClassVar[str] = "FirmwareConfig."

    level_out_after: float = non_negative(0.5)
    """Supervisor: no setpoint for this long -> level out [s] (firmware COMMANDER_WDT_TIMEOUT_STABILIZE)."""
    motors_off_after: float = non_negative(2.0)
    """Supervisor: no setpoint for this long -> motors off, locked [s] (COMMANDER_WDT_TIMEOUT_SHUTDOWN)."""
    latency: float = non_negative(0.004)
    """One-way radio latency of every packet [s] (Crazyradio 2M: a few ms)."""
    packet_loss: float = bounded(0.0, 0, 1, high_open=True)
    """Probability that a packet is lost."""
    requires_arming: bool = True
    """The 2.1 Brushless must be armed before its motors spin."""
    crash_speed: float = non_negative(1.0)
    """Touch-down speed above which the landing counts as a crash [m/s]."""
    battery_full: float = non_negative(4.15)
    """Battery voltage at rest, fully charged [V]."""
    battery_drain: float = non_negative(0.002)
    """Voltage lost per second of hover-equivalent thrust [V/s] (350 mAh, ~4 min of flight)."""
    battery_sag: float = non_negative(0.25)
    """Voltage sag at full thrust [V] (internal resistance)."""
    level_out_gain: float = non_negative(8.0)
    """Attitude gain used while levelling out [rad/s per rad]."""

    def __post_init__(self) -> None:
        """Check the declared ranges, then that the motors stop after the level-out."""
        super().__post_init__()
        if self.motors_off_after < self.level_out_after:
            raise ConfigError.at("motors_off_after", f"{self.motors_off_after} must be >= level_out_after "
                                 f"({self.level_out_after})", self.config_label)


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
