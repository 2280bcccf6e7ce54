"""Client-side safety at the control rate (50 Hz): geofence, tracking, link, battery.

Every check returns ``SafetyEvent``s with the action the runner must take:

============================  ==========================================================================
condition                     action
============================  ==========================================================================
soft geofence (look-ahead)    ``ABORT``: end the engagement, hover where it is, land (high-level commander)
hard geofence                 ``EMERGENCY_STOP`` of that drone (motors off), the other drone lands
tracking lost > 150 ms        ``ABORT`` (both land on the onboard estimate)
tracking lost > 0.5 s         ``EMERGENCY_STOP`` of that drone
link lost                     ``ABORT``: the other drone lands; the lost one is left to its supervisor
                              watchdog (level-out after 0.5 s, motors off after 2 s: firmware behaviour)
battery low before a trial    ``REFUSE``: the trial is not flown
battery low in flight         ``ABORT``
Ctrl-C                        ``ABORT`` (the runner catches ``KeyboardInterrupt``), then no more trials
============================  ==========================================================================

The soft fence is the game arena grown by ``soft_margin``; a drone breaches it when its position
extrapolated ``lookahead`` seconds along its velocity leaves that box (so a fast drone is stopped before it
reaches the wall). The hard fence is the arena grown by ``hard_margin`` and uses the position itself.
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from skyduel.config import Checked, bounded, non_negative
from skyduel.errors import ConfigError
from skyduel.hardware.link import Telemetry

__all__ = ["SafetyAction", "SafetyConfig", "SafetyEvent", "SafetyMonitor"]


class SafetyAction(enum.IntEnum):
    """What the runner does about an event; larger is more drastic."""

    NONE = 0
    REFUSE = 1
    ABORT = 2
    EMERGENCY_STOP = 3


@dataclasses.dataclass(frozen=True)
class SafetyEvent:
    """One safety finding."""

    kind: str  # geofence_soft, geofence_hard, tracking_lost, tracking_timeout, link_lost, battery_low, ...
    drone: str
    action: SafetyAction
    detail: str


@dataclasses.dataclass(frozen=True)
class SafetyConfig(Checked):
    """Thresholds of the client-side safety layer."""

    arena_low: tuple[float, float, float] = bounded((-2.0, -2.5, 0.0))
    """Game arena lower corner [m] (the runner fills it from ``GameConfig``)."""
    arena_high: tuple[float, float, float] = bounded((2.0, 2.5, 2.0))
    """Game arena upper corner [m]."""
    soft_margin: float = non_negative(0.3)
    """Soft fence = arena grown by this [m]."""
    hard_margin: float = non_negative(0.6)
    """Hard fence = arena grown by this [m]; must exceed ``soft_margin``."""
    lookahead: float = non_negative(0.3)
    """Velocity look-ahead of the soft fence [s]."""
    floor_margin: float = non_negative(0.05)
    """The fences do not extend below the floor by more than this [m] (the floor is a hard boundary)."""
    tracking_abort_s: float = non_negative(0.15)
    """No motion-capture frame for this long -> abort [s]."""
    tracking_stop_s: float = non_negative(0.5)
    """No motion-capture frame for this long -> emergency stop [s]."""
    min_start_voltage: float = non_negative(3.8)
    """A trial starts only above this battery voltage [V] (1S LiPo; the paper flies full batteries)."""
    min_flight_voltage: float = non_negative(3.3)
    """Abort when the battery sags below this in flight [V] (firmware low-battery warning: 3.2 V)."""

    def __post_init__(self) -> None:
        """Check the declared ranges, then that the thresholds are ordered."""
        super().__post_init__()
        if self.hard_margin <= self.soft_margin:
            raise ConfigError.at("hard_margin", f"{self.hard_margin} must exceed soft_margin "
                                 f"({self.soft_margin})")
        if self.tracking_stop_s <= self.tracking_abort_s:
            raise ConfigError.at("tracking_stop_s", f"{self.tracking_stop_s} must exceed tracking_abort_s "
                                 f"({self.tracking_abort_s})")
        if any(low >= high for low, high in zip(self.arena_low, self.arena_high, strict=True)):
            raise ConfigError.at("arena_low", f"{self.arena_low} must be below arena_high {self.arena_high} "
                                 "on every axis")


class SafetyMonitor:
    """Stateless checks of one drone at a time; the runner aggregates the events of both drones."""

    def __init__(self, config: SafetyConfig) -> None:
        """Precompute the fences."""
        self.config = config
        low, high = np.asarray(config.arena_low, float), np.asarray(config.arena_high, float)
        floor = np.array([0.0, 0.0, 1.0])
        self.soft_low = low - config.soft_margin + floor * (config.soft_margin - config.floor_margin)
        self.soft_high = high + config.soft_margin
        self.hard_low = low - config.hard_margin + floor * (config.hard_margin - config.floor_margin)
        self.hard_high = high + config.hard_margin

    def check_geofence(self, drone: str, position: np.ndarray, velocity: np.ndarray,
                       airborne: bool = True) -> list[SafetyEvent]:
        """Hard fence on the position, soft fence on the look-ahead position."""
        position = np.asarray(position, float)
        if np.any(position < self.hard_low) or np.any(position > self.hard_high):
            return [SafetyEvent("geofence_hard", drone, SafetyAction.EMERGENCY_STOP,
                                f"position {np.round(position, 3).tolist()} outside the hard fence")]
        ahead = position + self.config.lookahead * np.asarray(velocity, float)
        if not airborne:
            ahead[2] = max(ahead[2], position[2])  # landing drones are meant to descend
        if np.any(ahead < self.soft_low) or np.any(ahead > self.soft_high):
            return [SafetyEvent("geofence_soft", drone, SafetyAction.ABORT,
                                f"look-ahead position {np.round(ahead, 3).tolist()} outside the soft fence")]
        return []

    def check_tracking(self, drone: str, age: float) -> list[SafetyEvent]:
        """Age of the newest motion-capture frame of ``drone``."""
        if age > self.config.tracking_stop_s:
            return [SafetyEvent("tracking_timeout", drone, SafetyAction.EMERGENCY_STOP,
                                f"no motion-capture frame for {age:.3f} s")]
        if age > self.config.tracking_abort_s:
            return [SafetyEvent("tracking_lost", drone, SafetyAction.ABORT,
                                f"no motion-capture frame for {age:.3f} s")]
        return []

    def check_link(self, drone: str, telemetry: Telemetry) -> list[SafetyEvent]:
        """Link state."""
        if not telemetry.link_ok:
            return [SafetyEvent("link_lost", drone, SafetyAction.ABORT,
                                "radio link lost: the supervisor watchdog levels out after 0.5 s and "
                                "cuts the motors after 2 s")]
        return []

    def check_battery(self, drone: str, telemetry: Telemetry, before_trial: bool) -> list[SafetyEvent]:
        """Battery voltage before (``REFUSE``) or during (``ABORT``) a trial; NaN (unknown) passes."""
        voltage = telemetry.battery_voltage
        if math.isnan(voltage):
            return []
        if before_trial and voltage < self.config.min_start_voltage:
            return [SafetyEvent("battery_low", drone, SafetyAction.REFUSE,
                                f"battery {voltage:.2f} V below {self.config.min_start_voltage:.2f} V "
                                "at start")]
        if not before_trial and voltage < self.config.min_flight_voltage:
            return [SafetyEvent("battery_low", drone, SafetyAction.ABORT,
                                f"battery {voltage:.2f} V below {self.config.min_flight_voltage:.2f} V "
                                "in flight")]
        return []
