"""Golden packets: a real ``cflib.crazyflie.Crazyflie`` over a recording link driver, every packet decoded."""

from __future__ import annotations

import math
import queue
import struct

import pytest
from cflib.crazyflie import Crazyflie
from cflib.crtp.crtpdriver import CRTPDriver
from cflib.crtp.crtpstack import CRTPPort

from skyduel.hardware.cflib_link import CflibLink, RateMode, rate_mode_for
from skyduel.hardware.link import LinkError
from skyduel.hardware.thrust import Platform, thrust_command, thrust_newton


class RecordingDriver(CRTPDriver):
    """A CRTP link driver that records what cflib sends and never receives anything."""

    def __init__(self) -> None:
        super().__init__()
        self.needs_resending = False
        self.sent: list[tuple[int, int, bytes]] = []
        self._incoming: queue.Queue = queue.Queue()

    def send_packet(self, pk) -> None:
        self.sent.append((pk.port, pk.channel, bytes(pk.data)))

    def receive_packet(self, wait=0):
        try:
            return self._incoming.get(timeout=max(wait, 0.001)) if wait else None
        except queue.Empty:
            return None

    def close(self) -> None:
        pass


def _build_link(protocol_version: int, platform: Platform = Platform.CF21_BRUSHLESS):
    driver = RecordingDriver()
    crazyflie = Crazyflie(link=driver)
    crazyflie.platform._protocolVersion = protocol_version  # what connect() would have read from the vehicle
    link = CflibLink("radio://0/80/2M/E7E7E7E701", "cf1", platform, crazyflie=crazyflie,
                     protocol_version=protocol_version)
    return link, driver


def test_rate_setpoint_uses_manual_packet_with_rate_flag_and_raw_thrust():
    link, driver = _build_link(12)
    link.send_rate_thrust(1.0, -0.5, 0.25, 0.3934)
    ((port, channel, data),) = driver.sent
    assert (port, channel) == (CRTPPort.COMMANDER_GENERIC, 0)
    kind, roll, pitch, yaw, thrust, rate = struct.unpack("<BfffHB", data)
    assert kind == 11 and rate == 1
    assert roll == pytest.approx(math.degrees(1.0), rel=1e-6)
    assert pitch == pytest.approx(math.degrees(0.5), rel=1e-6)  # pitch negated on the wire, like cflib
    assert yaw == pytest.approx(math.degrees(0.25), rel=1e-6)
    assert thrust == round(0.3934 / 0.8 * 65535)  # ~ hover of the 39 g Brushless: about 32.2k


def test_rate_mode_matches_cflib_send_setpoint_manual_layout():
    link, driver = _build_link(12)
    link._cf.commander.send_setpoint_manual(10.0, 20.0, 30.0, 50.0, True)
    link.send_rate_thrust(math.radians(10.0), math.radians(20.0), math.radians(30.0), 0.0)
    reference, ours = (struct.unpack("<BfffHB", data) for _, _, data in driver.sent)
    assert ours[:4] == pytest.approx(reference[:4]) and ours[5] == reference[5]


def test_legacy_rate_mode_needs_unlock_inverts_yaw_and_caps_thrust():
    link, driver = _build_link(8)
    assert link.rate_mode == RateMode.LEGACY_RPYT
    with pytest.raises(LinkError, match="unlock_thrust"):
        link.send_rate_thrust(0.0, 0.0, 0.0, 0.4)
    link.unlock_thrust()
    link.send_rate_thrust(0.5, 0.2, 0.3, 10.0)
    (unlock, setpoint) = driver.sent
    assert unlock[0] == CRTPPort.COMMANDER and struct.unpack("<fffH", unlock[2]) == (0.0, 0.0, 0.0, 0)
    roll, pitch, yaw, thrust = struct.unpack("<fffH", setpoint[2])
    assert setpoint[0] == CRTPPort.COMMANDER
    assert roll == pytest.approx(math.degrees(0.5), rel=1e-6)
    assert pitch == pytest.approx(-math.degrees(0.2), rel=1e-6)
    assert yaw == pytest.approx(-math.degrees(0.3), rel=1e-6)
    assert thrust == 60000


def test_extpose_packet_carries_position_and_xyzw_quaternion():
    link, driver = _build_link(12)
    link.send_extpose((1.0, -2.0, 0.5), (0.9, 0.1, -0.2, 0.3))
    ((port, channel, data),) = driver.sent
    assert (port, channel) == (CRTPPort.LOCALIZATION, 1)
    kind, *values = struct.unpack("<Bfffffff", data)
    assert kind == 8  # Localization.EXT_POSE
    assert values == pytest.approx([1.0, -2.0, 0.5, 0.1, -0.2, 0.3, 0.9])


def test_arming_emergency_stop_and_notify_stop_packets():
    link, driver = _build_link(12)
    link.arm(True)
    link.emergency_stop()
    link.notify_setpoint_stop()
    arm, stop, notify = driver.sent
    assert arm[:2] == (CRTPPort.SUPERVISOR, 1) and arm[2] == bytes([1, 1])  # CMD_ARM_SYSTEM, do_arm
    assert stop[:2] == (CRTPPort.SUPERVISOR, 1) and stop[2] == bytes([3])  # CMD_EMERGENCY_STOP
    assert notify[:2] == (CRTPPort.COMMANDER_GENERIC, 1)  # META_COMMAND_CHANNEL
    assert struct.unpack("<BI", notify[2]) == (0, 0)  # NOTIFY_SETPOINT_STOP, remain valid 0 ms


def test_high_level_commands_after_streaming_send_notify_stop_first():
    link, driver = _build_link(12)
    link.takeoff(1.0, 2.0)
    link.send_rate_thrust(0.0, 0.0, 0.0, 0.4)
    link.go_to((0.0, -1.5, 1.0), 0.0, 2.0)
    link.land(0.0, 2.0)
    ports = [(port, data[0]) for port, _, data in driver.sent]
    assert ports == [(CRTPPort.SETPOINT_HL, 7), (CRTPPort.COMMANDER_GENERIC, 11),
                     (CRTPPort.COMMANDER_GENERIC, 0), (CRTPPort.SETPOINT_HL, 12), (CRTPPort.SETPOINT_HL, 8)]
    _, _group, height, _yaw, use_current, duration = struct.unpack("<BBff?f", driver.sent[0][2])
    assert (height, duration, use_current) == (1.0, 2.0, False)
    _, _, relative, _linear, x, y, z, _yaw, duration = struct.unpack("<BBBBfffff", driver.sent[3][2])
    assert (x, y, z, duration, relative) == pytest.approx((0.0, -1.5, 1.0, 2.0, 0))
    _, _, height, _, _, duration = struct.unpack("<BBff?f", driver.sent[4][2])
    assert (height, duration) == (0.0, 2.0)


def test_velocity_world_setpoint_packet():
    link, driver = _build_link(12)
    link.send_velocity_world(0.5, -0.25, 0.1, 0.2)
    ((port, channel, data),) = driver.sent
    kind, vx, vy, vz, yaw_rate = struct.unpack("<Bffff", data)
    assert (port, channel, kind) == (CRTPPort.COMMANDER_GENERIC, 0, 8)
    assert (vx, vy, vz, yaw_rate) == pytest.approx((0.5, -0.25, 0.1, math.degrees(0.2)))


def test_high_level_stop_packet_turns_the_motors_off():
    link, driver = _build_link(12)
    link.stop_motors()
    ((port, _, data),) = driver.sent
    assert port == CRTPPort.SETPOINT_HL and struct.unpack("<BB", data) == (3, 0)  # COMMAND_STOP, all groups


def test_close_refused_while_flying():
    link, _ = _build_link(12)
    link.takeoff(1.0, 2.0)
    with pytest.raises(LinkError, match="flying"):
        link.close()


@pytest.mark.parametrize("version", [-1, 0, 3])
def test_old_or_unknown_firmware_is_refused_with_its_version(version):
    with pytest.raises(LinkError, match=f"version {version}"):
        rate_mode_for(version)


def test_thrust_mapping_per_platform_round_trips_and_clamps():
    assert thrust_command(0.8, Platform.CF21_BRUSHLESS) == 65535
    assert thrust_command(0.48, Platform.CF21) == 65535
    assert thrust_command(-1.0, Platform.CF21) == 0
    assert thrust_command(5.0, Platform.CF21, cap=60000) == 60000
    command = thrust_command(0.0393 * 9.81, Platform.CF21_BRUSHLESS)
    assert 31000 < command < 32000  # 0.386 N of 4 x 0.2 N (platform_defaults_cf21bl.h): 31.6k
    assert thrust_newton(command, Platform.CF21_BRUSHLESS) == pytest.approx(0.0393 * 9.81, abs=2e-5)
