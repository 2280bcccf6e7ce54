"""``SimulatedCrazyflie``: the ``CrazyflieLink`` of one drone of a ``SimulatedFleet``.

It behaves like ``CflibLink`` towards the trial runner (connect, close refused while flying, the hand-over
from low-level streaming to the high-level commander) and turns every call into a packet that the fleet
delivers after its radio latency. ``receive_packet`` takes the raw CRTP packets cflib would send (decoded
by ``skyduel.hardware.crtp``; a malformed one is refused unapplied).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from skyduel.hardware.crtp import Command, PacketError, decode_packet
from skyduel.hardware.link import FlightPhase, LinkError, Telemetry
from skyduel.hardware.thrust import Platform

if TYPE_CHECKING:
    from skyduel.hardware.sim_link import SimulatedFleet

__all__ = ["SimulatedCrazyflie"]

_PACKET_METHODS = frozenset({"arm", "takeoff", "go_to", "land", "stop_motors", "send_rate_thrust",
                             "send_velocity_world", "send_extpose", "notify_setpoint_stop", "emergency_stop",
                             "send_opponent_state"})


class SimulatedCrazyflie:
    """The ``CrazyflieLink`` of one drone of a ``SimulatedFleet``."""

    def __init__(self, fleet: SimulatedFleet, index: int) -> None:
        """Wrap drone ``index`` of ``fleet``."""
        self.fleet = fleet
        self.index = index
        self.name = fleet.names[index]
        self.connected = False
        self._streaming = False
        self.platform = Platform.CF21_BRUSHLESS  # the simulated airframe (thrust mapping of its packets)

    @property
    def firmware(self) -> Any:
        """The simulated firmware state (tests and logs read it)."""
        return self.fleet.firmware[self.index]

    def connect(self) -> None:
        """Nothing to open; a cut link refuses to connect."""
        if self.fleet.clock.now() >= self.firmware.link_cut_at:
            raise LinkError(f"{self.name}: no answer from the simulated Crazyflie")
        self.connected = True

    def close(self) -> None:
        """Refuse while flying, like ``CflibLink``."""
        if self.firmware.phase not in (FlightPhase.IDLE, FlightPhase.LOCKED):
            raise LinkError(f"{self.name}: refusing to close the link while flying; land or stop first")
        self.connected = False

    def arm(self, armed: bool = True) -> None:
        """Send an arming request."""
        self.fleet.send(self.index, "arm", (bool(armed),))

    def _hand_to_high_level(self) -> None:
        """Like ``CflibLink``: end low-level streaming before a high-level command."""
        if self._streaming:
            self.notify_setpoint_stop()

    def takeoff(self, height: float, duration: float) -> None:
        """High-level takeoff."""
        self._hand_to_high_level()
        self.fleet.send(self.index, "takeoff", (float(height), float(duration)))

    def go_to(self, position: tuple[float, float, float], yaw: float, duration: float) -> None:
        """High-level go-to."""
        self._hand_to_high_level()
        self.fleet.send(self.index, "go_to", (tuple(map(float, position)), float(yaw), float(duration)))

    def land(self, height: float, duration: float) -> None:
        """High-level land."""
        self._hand_to_high_level()
        self.fleet.send(self.index, "land", (float(height), float(duration)))

    def stop_motors(self) -> None:
        """High-level stop."""
        self.fleet.send(self.index, "stop")

    def send_rate_thrust(self, roll_rate: float, pitch_rate: float, yaw_rate: float,
                         thrust_newton: float) -> None:
        """Stream a body-rate and thrust setpoint."""
        self._streaming = True
        self.fleet.send(self.index, "rate", (float(roll_rate), float(pitch_rate), float(yaw_rate),
                                             float(thrust_newton)))

    def send_velocity_world(self, vx: float, vy: float, vz: float, yaw_rate: float) -> None:
        """Stream a world velocity setpoint."""
        self._streaming = True
        self.fleet.send(self.index, "velocity", (float(vx), float(vy), float(vz), float(yaw_rate)))

    def send_extpose(self, position: tuple[float, float, float],
                     quaternion_wxyz: tuple[float, float, float, float]) -> None:
        """Counted only: the simulated estimator reads the true state."""
        self.fleet.send(self.index, "extpose", ())

    def send_opponent_state(self, position: tuple[float, float, float], velocity: tuple[float, float, float],
                            engage: bool, sequence: int = 0) -> None:
        """App channel: the opponent's state for the onboard app (``engage`` False hands back)."""
        self.fleet.send(self.index, "app", (tuple(map(float, position)), tuple(map(float, velocity)),
                                            bool(engage), int(sequence)))

    def notify_setpoint_stop(self) -> None:
        """Hand back to the high-level commander."""
        self._streaming = False
        self.fleet.send(self.index, "notify_stop")

    def emergency_stop(self) -> None:
        """Motors off, locked."""
        self.fleet.send(self.index, "emergency_stop")

    def receive_packet(self, port: int, channel: int, data: bytes) -> Command:
        """Act on one CRTP packet as cflib sends it (``skyduel.hardware.crtp``); return what it decoded to.

        A malformed packet, or one this simulated firmware does not implement (the legacy RPYT setpoint, the
        generic stop setpoint), raises ``PacketError`` before anything happens to the drone.
        """
        command = decode_packet(port, channel, data, self.platform)
        if command.method not in _PACKET_METHODS:
            raise PacketError(f"{self.name}: {command.method} packets are not implemented by the simulated "
                              "firmware")
        getattr(self, command.method)(*command.args)
        return command

    def telemetry(self) -> Telemetry:
        """Battery, phase, arming and link state (a cut link reads as lost)."""
        firmware = self.firmware
        link_ok = self.fleet.clock.now() < firmware.link_cut_at
        return Telemetry(battery_voltage=self.fleet.battery_voltage(self.index), phase=firmware.phase,
                         armed=firmware.armed, link_ok=link_ok, link_quality=1.0 if link_ok else 0.0)
