"""The simulated Crazyflie's packet decoder: every packet ``CflibLink`` sends through a real cflib
``Crazyflie`` decodes to the call that produced it, and random bytes are refused with ``PacketError``
(never another exception) without touching the drone."""

from __future__ import annotations

import contextlib
import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyduel.hardware.clock import SimulatedClock
from skyduel.hardware.crtp import PacketError, decode_packet
from skyduel.hardware.link import LinkError
from skyduel.hardware.sim_link import SimulatedFleet
from tests.hardware.test_cflib_packets import _build_link


def test_cflib_packets_decode_to_the_calls_that_made_them() -> None:
    link, driver = _build_link(12)
    link.arm(True)
    link.takeoff(1.0, 2.0)
    link.go_to((0.5, -1.5, 1.0), 0.25, 2.0)
    link.send_rate_thrust(1.0, -0.5, 0.25, 0.3934)
    link.send_velocity_world(0.5, -0.25, 0.1, 0.2)
    link.send_extpose((1.0, -2.0, 0.5), (0.9, 0.1, -0.2, 0.3))
    link.notify_setpoint_stop()
    link.land(0.0, 2.0)
    link.stop_motors()
    link.emergency_stop()
    decoded = [decode_packet(port, channel, data) for port, channel, data in driver.sent]
    methods = [command.method for command in decoded]
    assert methods == ["arm", "takeoff", "go_to", "send_rate_thrust", "send_velocity_world", "send_extpose",
                       "notify_setpoint_stop", "land", "stop_motors", "emergency_stop"]
    by_method = {command.method: command.args for command in decoded}
    assert by_method["takeoff"] == pytest.approx((1.0, 2.0))
    position, yaw, duration = by_method["go_to"]
    assert position == pytest.approx((0.5, -1.5, 1.0)) and (yaw, duration) == pytest.approx((0.25, 2.0))
    assert by_method["send_rate_thrust"] == pytest.approx((1.0, -0.5, 0.25, 0.3934), rel=1e-4)
    assert by_method["send_velocity_world"] == pytest.approx((0.5, -0.25, 0.1, 0.2), rel=1e-6)
    extpose_position, quaternion_wxyz = by_method["send_extpose"]
    assert extpose_position == pytest.approx((1.0, -2.0, 0.5))
    assert quaternion_wxyz == pytest.approx((0.9, 0.1, -0.2, 0.3))
    assert by_method["arm"] == (True,)


@pytest.mark.parametrize(("port", "channel", "data", "needle"), [
    (7, 0, struct.pack("<BfffHB", 11, math.nan, 0.0, 0.0, 30000, 1), "non-finite"),
    (7, 0, struct.pack("<BfffHB", 11, 0.0, 0.0, 0.0, 30000, 0), "rate mode"),
    (7, 0, struct.pack("<BfffH", 11, 0.0, 0.0, 0.0, 30000), "expected 16 bytes"),
    (8, 0, struct.pack("<BBff?f", 7, 0, 1.0, 0.0, False, 0.0), "duration"),
    (8, 0, struct.pack("<BBff?f", 7, 0, 1.0, 0.0, False, -math.inf), "non-finite"),
    (9, 1, bytes([1, 7]), "supervisor"),
    (5, 0, bytes([1]), "no handler"),
    (7, 0, b"", "empty"),
    (7, 0, bytes(31), "exceeds"),
])
def test_malformed_packets_are_refused_with_the_reason(port, channel, data, needle) -> None:
    with pytest.raises(PacketError, match=needle):
        decode_packet(port, channel, data)


def _fresh_drone():
    fleet = SimulatedFleet(SimulatedClock(), ["cf1"], [[0.0, 0.0, 0.0]], seed=0)
    drone = fleet.link("cf1")
    drone.connect()
    return fleet, drone


FLEET, DRONE = _fresh_drone()
PORTS = st.sampled_from([0, 3, 5, 6, 7, 8, 9, 13, 15, 255]) | st.integers(0, 255)
HEADERS = st.sampled_from([b"", b"\x00", b"\x01", b"\x03", b"\x07", b"\x08", b"\x0b", b"\x0c"])


@settings(max_examples=200, deadline=None, derandomize=True)
@given(port=PORTS, channel=st.integers(0, 3), header=HEADERS, body=st.binary(max_size=32))
def test_random_bytes_are_refused_cleanly_or_decode_to_finite_commands(port, channel, header, body) -> None:
    data = header + body
    try:
        command = decode_packet(port, channel, data)
    except PacketError:
        with pytest.raises(PacketError):
            DRONE.receive_packet(port, channel, data)  # refused by the drone too, unapplied
        return
    flat = [value for arg in command.args for value in (arg if isinstance(arg, tuple) else (arg,))]
    assert all(math.isfinite(value) for value in flat if isinstance(value, float))
    with contextlib.suppress(LinkError):  # decodable, but not implemented here (legacy/stop setpoints)
        DRONE.receive_packet(port, channel, data)
