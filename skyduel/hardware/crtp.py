"""Decoding the CRTP packets that ``CflibLink`` sends, for the simulated Crazyflie's radio side.

``decode_packet(port, channel, data)`` turns one packet (as cflib puts it on the radio) into a
``Command`` (the name of the ``CrazyflieLink`` method and its arguments in SI units), or raises
``PacketError`` (a ``LinkError``) for anything the firmware would drop: an unknown port, channel or type,
a wrong length, a non-finite number, a non-positive duration or a flag that is neither 0 nor 1. The
layouts are cflib's (``commander``, ``high_level_commander``, ``localization``, ``supervisor``; checked
against a real ``cflib.crazyflie.Crazyflie`` in tests/hardware/test_cflib_packets.py).
``SimulatedCrazyflie.receive_packet`` decodes and then acts, so a refused packet changes nothing.

The onboard app's packet (``skyduel fly --onboard``) travels on the app channel (port 13 "platform",
channel 2; crazyflie-firmware ``app_channel.h``, ``APPCHANNEL_MTU`` 30): ``encode_opponent_state`` packs
the opponent's world position and velocity, an engage flag and a sequence number into 26 bytes.
"""

from __future__ import annotations

import dataclasses
import math
import struct
from typing import Any

from skyduel.hardware.link import LinkError
from skyduel.hardware.thrust import Platform, thrust_newton

__all__ = ["APP_CHANNEL", "OPPONENT_STATE_LAYOUT", "PLATFORM", "Command", "PacketError", "decode_packet",
           "encode_opponent_state"]

COMMANDER, LOCALIZATION, COMMANDER_GENERIC, SETPOINT_HL, SUPERVISOR = 3, 6, 7, 8, 9
_GENERIC_STOP, _GENERIC_VELOCITY_WORLD, _GENERIC_MANUAL = 0, 8, 11
_META_NOTIFY_STOP = 0
_EXT_POSE = 8
_HL_STOP, _HL_TAKEOFF, _HL_LAND, _HL_GOTO = 3, 7, 8, 12
_SUPERVISOR_ARM, _SUPERVISOR_EMERGENCY_STOP = 1, 3
PLATFORM, APP_CHANNEL = 13, 2
OPPONENT_STATE_LAYOUT = "<ffffffBB"
"""Opponent position (3), velocity (3) [m, m/s, world], flags (bit 0: engage), sequence: 26 bytes."""
ENGAGE_FLAG = 1


class PacketError(LinkError):
    """A packet the (simulated) firmware refuses; the message says why."""


@dataclasses.dataclass(frozen=True)
class Command:
    """A decoded packet: ``method`` of ``CrazyflieLink`` and its arguments (SI units, radians)."""

    method: str
    args: tuple[Any, ...] = ()


def _unpack(layout: str, data: bytes, what: str) -> tuple[Any, ...]:
    """``struct.unpack`` with the exact length checked and every float finite."""
    size = struct.calcsize(layout)
    if len(data) != size:
        raise PacketError(f"{what}: expected {size} bytes, got {len(data)}")
    values = struct.unpack(layout, data)
    if any(isinstance(value, float) and not math.isfinite(value) for value in values):
        raise PacketError(f"{what}: non-finite value in {values}")
    return values


def _duration(value: float, what: str) -> float:
    """A positive duration or ``PacketError``."""
    if not value > 0:
        raise PacketError(f"{what}: duration must be > 0 s, got {value}")
    return value


def _generic(data: bytes, platform: Platform) -> Command:
    """Channel 0 of the generic commander: streamed setpoints."""
    kind = data[0]
    if kind == _GENERIC_STOP:
        _unpack("<B", data, "stop setpoint")
        return Command("stop_setpoint")
    if kind == _GENERIC_MANUAL:
        _, roll, pitch, yaw, thrust, rate = _unpack("<BfffHB", data, "manual setpoint")
        if rate != 1:
            raise PacketError(f"manual setpoint: only rate mode (flag 1) is used, got flag {rate}")
        return Command("send_rate_thrust", (math.radians(roll), -math.radians(pitch), math.radians(yaw),
                                            thrust_newton(thrust, platform)))
    if kind == _GENERIC_VELOCITY_WORLD:
        _, vx, vy, vz, yaw_rate = _unpack("<Bffff", data, "velocity-world setpoint")
        return Command("send_velocity_world", (vx, vy, vz, math.radians(yaw_rate)))
    raise PacketError(f"generic setpoint: unknown type {kind}")


def _high_level(data: bytes) -> Command:
    """The high-level commander: takeoff, land, go-to, stop."""
    kind = data[0]
    if kind == _HL_STOP:
        _unpack("<BB", data, "high-level stop")
        return Command("stop_motors")
    if kind in (_HL_TAKEOFF, _HL_LAND):
        what = "takeoff" if kind == _HL_TAKEOFF else "land"
        _, _group, height, _yaw, _use_current_yaw, duration = _unpack("<BBff?f", data, what)
        if data[10] not in (0, 1):
            raise PacketError(f"{what}: use-current-yaw flag must be 0 or 1, got {data[10]}")
        return Command("takeoff" if kind == _HL_TAKEOFF else "land", (height, _duration(duration, what)))
    if kind == _HL_GOTO:
        _, _group, relative, linear, x, y, z, yaw, duration = _unpack("<BBBBfffff", data, "go-to")
        if relative not in (0, 1) or linear not in (0, 1):
            raise PacketError(f"go-to: relative/linear flags must be 0 or 1, got {relative}/{linear}")
        if relative:
            raise PacketError("go-to: relative go-to is not used")
        return Command("go_to", ((x, y, z), yaw, _duration(duration, "go-to")))
    raise PacketError(f"high-level command: unknown type {kind}")


def encode_opponent_state(position: Any, velocity: Any, engage: bool, sequence: int) -> bytes:
    """The app-channel packet the onboard app reads (``OPPONENT_STATE_LAYOUT``)."""
    values = [float(value) for value in (*position, *velocity)]
    if len(values) != 6 or not all(math.isfinite(value) for value in values):
        raise PacketError(f"opponent state needs 6 finite numbers, got {values}")
    return struct.pack(OPPONENT_STATE_LAYOUT, *values, ENGAGE_FLAG if engage else 0, int(sequence) % 256)


def _opponent_state(data: bytes) -> Command:
    """The onboard app's packet: opponent position and velocity, engage flag, sequence."""
    *values, flags, sequence = _unpack(OPPONENT_STATE_LAYOUT, data, "opponent state")
    if flags & ~ENGAGE_FLAG:
        raise PacketError(f"opponent state: unknown flags {flags:#04x}")
    return Command("send_opponent_state", (tuple(values[:3]), tuple(values[3:]), bool(flags & ENGAGE_FLAG),
                                           sequence))


def decode_packet(port: int, channel: int, data: bytes | bytearray,
                  platform: Platform | str = Platform.CF21_BRUSHLESS) -> Command:
    """Decode one CRTP packet into a ``Command``; ``PacketError`` for anything the firmware would drop."""
    data = bytes(data)
    if not data:
        raise PacketError(f"empty packet on port {port} channel {channel}")
    if len(data) > 30:
        raise PacketError(f"packet of {len(data)} bytes exceeds the CRTP payload of 30")
    platform = Platform(platform)
    if port == COMMANDER_GENERIC and channel == 0:
        return _generic(data, platform)
    if port == COMMANDER_GENERIC and channel == 1:
        kind, _remain_valid_ms = _unpack("<BI", data, "meta command")
        if kind != _META_NOTIFY_STOP:
            raise PacketError(f"meta command: unknown type {kind}")
        return Command("notify_setpoint_stop")
    if port == COMMANDER and channel == 0:
        roll, pitch, yaw, thrust = _unpack("<fffH", data, "legacy setpoint")
        return Command("legacy_setpoint", (roll, pitch, yaw, thrust))
    if port == LOCALIZATION and channel == 1:
        kind, x, y, z, qx, qy, qz, qw = _unpack("<Bfffffff", data, "external pose")
        if kind != _EXT_POSE:
            raise PacketError(f"localization: unknown type {kind}")
        if qx * qx + qy * qy + qz * qz + qw * qw < 1e-6:
            raise PacketError("external pose: zero quaternion")
        return Command("send_extpose", ((x, y, z), (qw, qx, qy, qz)))
    if port == SETPOINT_HL:
        return _high_level(data)
    if port == PLATFORM and channel == APP_CHANNEL:
        return _opponent_state(data)
    if port == SUPERVISOR and channel == 1:
        if data[0] == _SUPERVISOR_ARM and len(data) == 2 and data[1] in (0, 1):
            return Command("arm", (bool(data[1]),))
        if data[0] == _SUPERVISOR_EMERGENCY_STOP and len(data) == 1:
            return Command("emergency_stop")
        raise PacketError(f"supervisor: unknown command {data.hex()}")
    raise PacketError(f"no handler for port {port} channel {channel}")
