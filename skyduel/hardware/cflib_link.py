"""``CflibLink``: a ``CrazyflieLink`` over cflib's radio link (``radio://0/80/2M/E7E7E7E701``).

Rate mode, by CRTP protocol version (read at connect, ``cf.platform.get_protocol_version()``):
- ``>= RATE_FLAG_MIN_PROTOCOL`` (12: firmware 2025.09 and later, which also brought the supervisor port
  cflib 0.1.34 requires for arming): the generic commander's manual setpoint (type 11, ``'<BfffHB'``:
  roll rate, -pitch rate, yaw rate in deg/s, raw 16-bit thrust, rate flag 1). We pack it ourselves because
  cflib's ``send_setpoint_manual`` maps a thrust percentage into 10001..60000.
- ``LEGACY_MIN_PROTOCOL .. 11``: the legacy RPYT setpoint with ``flightmode.stabModeRoll/Pitch = 0`` (rate);
  the firmware inverts the legacy yaw rate, so it is sent negated, thrust is capped at 60000, and the thrust
  lock is released with one zero setpoint on the ground before streaming.
- older (or ``-1``, not a Crazyflie): refused with a ``LinkError`` that names the version.

The PID controller is selected (only PID and INDI honour rate mode) and the Kalman estimator is fed with
``send_extpose``. Before the high-level commander takes over again we send ``send_notify_setpoint_stop``;
``close`` refuses while the vehicle may still be flying, because cflib's ``close_link`` sends a zero setpoint.
Sign conventions follow cflib's arguments (roll right-wing-down positive, pitch nose-down positive, yaw
counter-clockwise positive), which equal the paper's FLU body rates; ``docs/hardware.md`` has the props-off
bench check that confirms them on a vehicle.
"""

from __future__ import annotations

import logging
import math
import struct
import threading
import time
from typing import Any

from skyduel.hardware.link import FlightPhase, LinkError, Telemetry
from skyduel.hardware.thrust import LEGACY_THRUST_CAP, THRUST_COMMAND_MAX, Platform, thrust_command

__all__ = ["LEGACY_MIN_PROTOCOL", "RATE_FLAG_MIN_PROTOCOL", "CflibLink", "RateMode", "rate_mode_for"]

logger = logging.getLogger(__name__)

RATE_FLAG_MIN_PROTOCOL = 12  # generic manual setpoint with the rate flag (firmware 2025.09+)
LEGACY_MIN_PROTOCOL = 4  # oldest protocol whose generic commander and high-level commander packets we send
TYPE_MANUAL = 11  # cflib.crazyflie.commander.TYPE_MANUAL
ESTIMATOR_KALMAN = 2  # stabilizer.estimator: 1 complementary, 2 Kalman
CONTROLLER_PID = 1  # stabilizer.controller: 1 PID, 2 Mellinger, 3 INDI, 4 Brescianini


class RateMode:
    """How body-rate setpoints reach the firmware."""

    MANUAL_RATE_FLAG = "manual_rate_flag"
    LEGACY_RPYT = "legacy_rpyt"


def rate_mode_for(protocol_version: int) -> str:
    """Return the rate-mode path for a CRTP protocol version, or raise ``LinkError`` saying why not."""
    if protocol_version >= RATE_FLAG_MIN_PROTOCOL:
        return RateMode.MANUAL_RATE_FLAG
    if protocol_version >= LEGACY_MIN_PROTOCOL:
        return RateMode.LEGACY_RPYT
    raise LinkError(
        f"the Crazyflie reports CRTP protocol version {protocol_version}; skyduel drives version "
        f">= {RATE_FLAG_MIN_PROTOCOL} (firmware 2025.09+, rate flag) or {LEGACY_MIN_PROTOCOL}..."
        f"{RATE_FLAG_MIN_PROTOCOL - 1} (legacy rate mode): update the firmware with cfloader")


class CflibLink:
    """A Crazyflie driven through cflib; see the module docstring for the packets it sends."""

    def __init__(self, uri: str, name: str = "cf", platform: Platform | str = Platform.CF21_BRUSHLESS,
                 *, crazyflie: Any | None = None, protocol_version: int | None = None,
                 cache_dir: str | None = "./cache") -> None:
        """Prepare a link to ``uri``; ``crazyflie`` + ``protocol_version`` wrap an existing object (tests)."""
        self.name = name
        self.uri = uri
        self.platform = Platform.parse(platform)
        self._cache_dir = cache_dir
        self._cf = crazyflie
        self._scf: Any | None = None
        self._protocol_version = protocol_version
        self._mode = rate_mode_for(protocol_version) if protocol_version is not None else None
        self._lock = threading.Lock()
        self._battery = math.nan
        self._link_ok = crazyflie is not None
        self._armed = False
        self._phase = FlightPhase.IDLE
        self._streaming = False
        self._thrust_unlocked = False
        self._landed_at: float | None = None
        self._log_config: Any | None = None

    # ----------------------------------------------------------------------------- connection
    @property
    def rate_mode(self) -> str | None:
        """The rate-mode path chosen at connect (None before)."""
        return self._mode

    def connect(self) -> None:
        """Open the radio link, check the protocol version and configure estimator and controller."""
        import cflib.crtp
        from cflib.crazyflie import Crazyflie
        from cflib.crazyflie.syncCrazyflie import SyncCrazyflie

        cflib.crtp.init_drivers()
        self._cf = Crazyflie(rw_cache=self._cache_dir)
        self._scf = SyncCrazyflie(self.uri, cf=self._cf)
        try:
            self._scf.open_link()
        except Exception as error:  # cflib raises plain Exception on timeouts
            raise LinkError(f"{self.name}: could not connect to {self.uri}: {error}") from error
        self._cf.connection_lost.add_callback(self._on_connection_lost)
        self._protocol_version = int(self._cf.platform.get_protocol_version())
        try:
            self._mode = rate_mode_for(self._protocol_version)
        except LinkError as error:
            self._scf.close_link()
            raise LinkError(f"{self.name} ({self.uri}): {error}") from None
        self._link_ok = True
        self._configure()
        self._start_battery_log()

    def _configure(self) -> None:
        """Select the Kalman estimator, the PID controller and (legacy firmware) rate mode."""
        param = self._cf.param
        param.set_value("stabilizer.estimator", str(ESTIMATOR_KALMAN))
        param.set_value("stabilizer.controller", str(CONTROLLER_PID))
        param.set_value("commander.enHighLevel", "1")
        if self._mode == RateMode.LEGACY_RPYT:
            param.set_value("flightmode.stabModeRoll", "0")
            param.set_value("flightmode.stabModePitch", "0")
            param.set_value("flightmode.stabModeYaw", "0")
        # Reset the Kalman filter so it converges on the first extpose packets (cflib's reset_estimator
        # waits for convergence without a timeout; the runner checks the motion-capture pose instead).
        param.set_value("kalman.resetEstimation", "1")
        time.sleep(0.1)
        param.set_value("kalman.resetEstimation", "0")

    def _start_battery_log(self) -> None:
        """Log the battery voltage at 10 Hz."""
        from cflib.crazyflie.log import LogConfig

        config = LogConfig(name="skyduel_battery", period_in_ms=100)
        config.add_variable("pm.vbat", "float")
        config.data_received_cb.add_callback(self._on_battery)
        self._cf.log.add_config(config)
        config.start()
        self._log_config = config

    def _on_battery(self, timestamp: int, data: dict[str, float], config: Any) -> None:
        """Store the latest battery voltage."""
        self._battery = float(data.get("pm.vbat", math.nan))

    def _on_connection_lost(self, uri: str, message: str) -> None:
        """Mark the link as lost; the safety monitor sees it in ``telemetry``."""
        logger.error("%s: connection lost (%s): %s", self.name, uri, message)
        self._link_ok = False

    def may_be_flying(self) -> bool:
        """True from arming/takeoff until a landing has had time to finish or the motors were cut."""
        if self._phase in (FlightPhase.IDLE, FlightPhase.LOCKED):
            return False
        return not (self._landed_at is not None and time.monotonic() >= self._landed_at)

    def close(self) -> None:
        """Close the link; raises ``LinkError`` while it may fly (close_link sends a zero setpoint)."""
        if self.may_be_flying():
            raise LinkError(f"{self.name}: refusing to close the link while flying; land or stop first")
        if self._log_config is not None:
            self._log_config.stop()
        if self._scf is not None:
            self._scf.close_link()
        self._link_ok = False

    # ----------------------------------------------------------------------------- arming, high level
    def arm(self, armed: bool = True) -> None:
        """Send the supervisor arming request (the Brushless needs it; harmless elsewhere)."""
        self._cf.supervisor.send_arming_request(bool(armed))
        self._armed = bool(armed)

    def unlock_thrust(self) -> None:
        """Legacy firmware: one zero RPYT setpoint releases the thrust lock (send on the ground only)."""
        self._cf.commander.send_setpoint(0.0, 0.0, 0.0, 0)
        self._thrust_unlocked = True

    def _hand_to_high_level(self) -> None:
        """End low-level streaming so the high-level commander's setpoints win again."""
        if self._streaming:
            self.notify_setpoint_stop()

    def takeoff(self, height: float, duration: float) -> None:
        """High-level takeoff to ``height`` [m]."""
        self._hand_to_high_level()
        self._cf.high_level_commander.takeoff(float(height), float(duration))
        self._phase, self._landed_at = FlightPhase.HIGH_LEVEL, None

    def go_to(self, position: tuple[float, float, float], yaw: float, duration: float) -> None:
        """High-level go-to an absolute position."""
        self._hand_to_high_level()
        x, y, z = (float(value) for value in position)
        self._cf.high_level_commander.go_to(x, y, z, float(yaw), float(duration))
        self._phase, self._landed_at = FlightPhase.HIGH_LEVEL, None

    def land(self, height: float, duration: float) -> None:
        """High-level land; the link may be closed once ``duration`` has passed."""
        self._hand_to_high_level()
        self._cf.high_level_commander.land(float(height), float(duration))
        self._phase = FlightPhase.HIGH_LEVEL
        self._landed_at = time.monotonic() + float(duration) + 0.5

    def stop_motors(self) -> None:
        """High-level stop (motors off) after a landing."""
        self._cf.high_level_commander.stop()
        self._phase = FlightPhase.IDLE

    # ----------------------------------------------------------------------------- streaming
    def send_rate_thrust(self, roll_rate: float, pitch_rate: float, yaw_rate: float,
                         thrust_newton: float) -> None:
        """Stream body rates [rad/s] and collective thrust [N] through the chosen rate-mode path."""
        roll, pitch, yaw = (math.degrees(float(value)) for value in (roll_rate, pitch_rate, yaw_rate))
        if self._mode == RateMode.MANUAL_RATE_FLAG:
            from cflib.crtp.crtpstack import CRTPPacket, CRTPPort

            packet = CRTPPacket()
            packet.port = CRTPPort.COMMANDER_GENERIC
            packet.channel = 0  # SET_SETPOINT_CHANNEL
            command = thrust_command(thrust_newton, self.platform, THRUST_COMMAND_MAX)
            # Same convention as cflib's send_setpoint_manual: pitch is negated on the wire.
            packet.data = struct.pack("<BfffHB", TYPE_MANUAL, roll, -pitch, yaw, command, 1)
            self._cf.send_packet(packet)
        elif self._mode == RateMode.LEGACY_RPYT:
            if not self._thrust_unlocked:
                raise LinkError(f"{self.name}: legacy rate mode needs unlock_thrust() on the ground first")
            command = thrust_command(thrust_newton, self.platform, LEGACY_THRUST_CAP)
            self._cf.commander.send_setpoint(roll, pitch, -yaw, command)  # firmware inverts legacy yaw rate
        else:
            raise LinkError(f"{self.name}: not connected")
        self._streaming, self._phase, self._landed_at = True, FlightPhase.LOW_LEVEL, None

    def send_velocity_world(self, vx: float, vy: float, vz: float, yaw_rate: float) -> None:
        """Stream a world velocity setpoint (cflib takes the yaw rate in deg/s)."""
        self._cf.commander.send_velocity_world_setpoint(float(vx), float(vy), float(vz),
                                                        math.degrees(float(yaw_rate)))
        self._streaming, self._phase, self._landed_at = True, FlightPhase.LOW_LEVEL, None

    def send_extpose(self, position: tuple[float, float, float],
                     quaternion_wxyz: tuple[float, float, float, float]) -> None:
        """Feed a motion-capture pose to the Kalman estimator (cflib wants qx, qy, qz, qw)."""
        x, y, z = (float(value) for value in position)
        qw, qx, qy, qz = (float(value) for value in quaternion_wxyz)
        self._cf.extpos.send_extpose(x, y, z, qx, qy, qz, qw)

    def send_opponent_state(self, position: tuple[float, float, float], velocity: tuple[float, float, float],
                            engage: bool, sequence: int = 0) -> None:
        """App channel (``cf.appchannel``): the opponent's state for the onboard skyduel app."""
        from skyduel.hardware.crtp import encode_opponent_state

        self._cf.appchannel.send_packet(encode_opponent_state(position, velocity, engage, sequence))
        self._phase = FlightPhase.LOW_LEVEL if engage else self._phase

    def notify_setpoint_stop(self) -> None:
        """Tell the commander that low-level streaming ended."""
        self._cf.commander.send_notify_setpoint_stop()
        self._streaming = False

    def emergency_stop(self) -> None:
        """Supervisor emergency stop: motors off and locked."""
        self._cf.supervisor.send_emergency_stop()
        self._phase, self._streaming = FlightPhase.LOCKED, False

    def telemetry(self) -> Telemetry:
        """Return battery voltage, phase, arming and link state."""
        return Telemetry(battery_voltage=self._battery, phase=self._phase, armed=self._armed,
                         link_ok=self._link_ok, link_quality=1.0 if self._link_ok else 0.0)
