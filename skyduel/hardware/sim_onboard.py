"""The onboard skyduel app, simulated: the Crazyflie runs the exported C policy itself (``fly --onboard``).

It mirrors the firmware app that ``skyduel export --c DIR --firmware-app`` writes (``skyduel_app.c``) rule
for rule, and runs the same compiled C code (``CPolicy`` through ctypes) for the observation and the
actor. Every policy period (50 Hz) the app

- reads the opponent's state packets from the app channel (``skyduel.hardware.crtp.encode_opponent_state``);
- while engaged, builds eq. (obs) from the onboard state estimate and the latest opponent state, runs the
  policy and sends a body-rate setpoint (the fleet treats it like a streamed rate setpoint);
- hands back to the high-level commander when a packet clears the engage flag (the ground then lands it);
- otherwise ends in the safe state, never to re-engage until restarted:

==================================  ==========================================================
condition (while engaged)           what the app does
==================================  ==========================================================
no opponent packet for 0.1 s        hold: hover where it is for ``hold_duration``, then land
soft geofence, battery low          hold, then land
hard geofence                       motors off (stop)
==================================  ==========================================================
"""

from __future__ import annotations

import dataclasses
import enum
from typing import Any, ClassVar

import numpy as np

from skyduel.config import Checked, non_negative, positive
from skyduel.hardware.safety import SafetyConfig, SafetyMonitor

__all__ = ["AppPhase", "OnboardAppConfig", "OnboardDecision", "SimulatedOnboardApp"]


class AppPhase(str, enum.Enum):
    """Where the onboard app is."""

    WAITING = "waiting"  # the high-level commander flies; opponent packets are only stored
    ENGAGED = "engaged"  # the policy flies at 50 Hz
    HOLDING = "holding"  # safe state: hovering in place before landing
    LANDING = "landing"  # safe state: landing, then motors off
    STOPPED = "stopped"  # motors cut (hard geofence)


@dataclasses.dataclass(frozen=True)
class OnboardAppConfig(Checked):
    """Thresholds of the onboard app (the same numbers are ``#define``s in ``skyduel_app.c``)."""

    config_label: ClassVar[str] = "OnboardAppConfig."

    stale_after: float = positive(0.1)
    """Opponent data older than this while engaged -> safe state [s] (5 policy periods)."""
    hold_duration: float = positive(1.0)
    """Hover this long in the safe state before landing [s]."""
    land_duration: float = positive(2.0)
    """Duration of the safe-state landing [s]."""
    policy_hz: float = positive(50.0)
    """Rate of the app's loop [Hz]."""
    min_flight_voltage: float = non_negative(3.3)
    """Battery below this while engaged -> safe state [V]."""


@dataclasses.dataclass(frozen=True)
class OnboardDecision:
    """What the app asks the firmware for this period (``kind``): rate, release, hold, land, stop or none.

    ``setpoint``: (roll, pitch, yaw rate [rad/s], thrust [N]); ``target``: where to hover [m].
    """

    kind: str
    setpoint: np.ndarray | None = None
    target: np.ndarray | None = None
    reason: str = ""


class SimulatedOnboardApp:
    """The app of one simulated Crazyflie, running ``policy`` (a ``CPolicy``: C observation and actor)."""

    def __init__(self, policy: Any, config: OnboardAppConfig | None = None,
                 safety: SafetyConfig | None = None) -> None:
        """``safety`` gives the arena and fences (the same as the ground's ``SafetyMonitor``)."""
        self.policy = policy
        self.config = config or OnboardAppConfig()
        self.fence = SafetyMonitor(safety or SafetyConfig())
        self.phase = AppPhase.WAITING
        self.opponent = np.zeros(6, dtype=np.float32)
        self.engage_requested = False
        self.last_packet = -np.inf
        self.phase_until = np.inf
        self.packets = 0
        self.steps = 0

    def receive(self, time: float, position: Any, velocity: Any, engage: bool, sequence: int) -> None:
        """Store one opponent-state packet (app channel)."""
        self.opponent[:3], self.opponent[3:] = position, velocity
        self.engage_requested = bool(engage)
        self.last_packet = float(time)
        self.packets += 1

    def tick(self, time: float, state: np.ndarray, battery: float) -> OnboardDecision:
        """One policy period; ``state`` is the onboard estimate ``[pos, quat wxyz, vel, omega]`` (13,)."""
        if self.phase is AppPhase.WAITING:
            if self.engage_requested and time - self.last_packet <= self.config.stale_after:
                self.phase = AppPhase.ENGAGED
            else:
                return OnboardDecision("none")
        if self.phase is AppPhase.ENGAGED:
            return self._engaged(time, state, battery)
        if self.phase is AppPhase.HOLDING and time >= self.phase_until:
            self.phase, self.phase_until = AppPhase.LANDING, time + self.config.land_duration
            return OnboardDecision("land", reason="hold over: landing")
        return OnboardDecision("none")

    def _engaged(self, time: float, state: np.ndarray, battery: float) -> OnboardDecision:
        """The policy's setpoint, or the safe state when a rule says so."""
        position, velocity = state[0:3], state[7:10]
        if not self.engage_requested:
            self.phase = AppPhase.WAITING
            return OnboardDecision("release", reason="engage flag cleared: back to the high-level commander")
        hard = [e for e in self.fence.check_geofence("self", position, velocity) if e.kind == "geofence_hard"]
        if hard:
            self.phase = AppPhase.STOPPED
            return OnboardDecision("stop", reason=f"onboard: {hard[0].detail}")
        reason = ""
        if time - self.last_packet > self.config.stale_after:
            reason = f"onboard: opponent data stale for {time - self.last_packet:.3f} s"
        elif self.fence.check_geofence("self", position, velocity):
            reason = "onboard: soft geofence"
        elif np.isfinite(battery) and battery < self.config.min_flight_voltage:
            reason = f"onboard: battery {battery:.2f} V"
        if reason:
            self.phase, self.phase_until = AppPhase.HOLDING, time + self.config.hold_duration
            return OnboardDecision("hold", target=self._hold_point(position), reason=reason)
        obs = self.policy.observe(state[None].astype(np.float32), self.opponent[None])
        action = self.policy.act(obs)
        rates, thrust = self.policy.command(action)
        self.steps += 1
        return OnboardDecision("rate", setpoint=np.append(rates[0], thrust[0]).astype(np.float64))

    def _hold_point(self, position: np.ndarray) -> np.ndarray:
        """Where to hover: the current position, pulled inside the arena (as ``skyduel_app.c`` does)."""
        low = np.asarray(self.fence.config.arena_low) + np.array([0.2, 0.2, 0.3])
        high = np.asarray(self.fence.config.arena_high) - 0.2
        return np.clip(np.asarray(position, dtype=np.float64), low, high)
