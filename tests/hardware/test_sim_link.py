"""The simulated Crazyflie: arming, high-level takeoff and landing on the floor, radio faults."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.hardware.clock import SimulatedClock
from skyduel.hardware.link import CrazyflieLink, FlightPhase, LinkError
from skyduel.hardware.sim_link import FirmwareConfig, SimulatedFleet


def _fleet(**firmware):
    clock = SimulatedClock()
    fleet = SimulatedFleet(clock, ["a"], np.array([[0.0, 0.0, 0.0]]), firmware=FirmwareConfig(**firmware),
                           seed=0)
    return clock, fleet, fleet.link("a")


def test_takeoff_needs_arming_then_hover_and_land_on_the_floor():
    clock, fleet, link = _fleet()
    assert isinstance(link, CrazyflieLink)
    link.takeoff(1.0, 1.5)
    clock.sleep(2.0)
    assert fleet.true_state().pos[0, 2] == pytest.approx(0.0)  # not armed: motors refuse to spin
    link.arm(True)
    clock.sleep(0.05)
    link.takeoff(1.0, 1.5)
    clock.sleep(2.5)
    assert fleet.true_state().pos[0, 2] == pytest.approx(1.0, abs=0.03)
    with pytest.raises(LinkError, match="flying"):
        link.close()
    link.land(0.0, 1.5)
    clock.sleep(2.5)
    assert link.telemetry().phase is FlightPhase.IDLE
    assert fleet.true_state().pos[0, 2] == pytest.approx(0.0, abs=0.01) and not link.firmware.crashed
    link.close()


def test_latency_delays_and_a_cut_link_loses_packets():
    clock, fleet, link = _fleet(latency=0.05, requires_arming=False)
    link.takeoff(1.0, 1.0)
    clock.sleep(0.04)
    assert link.telemetry().phase is FlightPhase.IDLE  # still in flight over the radio
    clock.sleep(0.02)
    assert link.telemetry().phase is FlightPhase.HIGH_LEVEL
    fleet.cut_link("a", clock.now())
    link.land(0.0, 1.0)
    clock.sleep(0.5)
    assert link.firmware.packets_lost == 1 and not link.telemetry().link_ok


def test_emergency_stop_falls_and_is_logged_as_a_crash():
    clock, _, link = _fleet(requires_arming=False)
    link.takeoff(1.5, 1.0)
    clock.sleep(2.0)
    link.emergency_stop()
    clock.sleep(1.0)
    assert link.telemetry().phase is FlightPhase.LOCKED and link.firmware.crashed
    assert any("crash" in text for _, text in link.firmware.log)


def test_packet_loss_drops_about_the_configured_share():
    clock, _, link = _fleet(packet_loss=0.3, requires_arming=False)
    for _ in range(500):
        link.send_extpose((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))
    clock.sleep(0.1)
    lost = link.firmware.packets_lost
    assert 100 < lost < 200 and link.firmware.extposes == 500 - lost


def test_high_level_commands_wait_for_notify_setpoint_stop():
    clock, fleet, link = _fleet(requires_arming=False)
    link.takeoff(1.0, 1.0)
    clock.sleep(1.5)
    link.send_rate_thrust(0.0, 0.0, 0.0, 0.3855)
    clock.sleep(0.02)
    fleet.send(0, "land", (0.0, 1.0))  # a raw land packet while streaming: outranked, ignored
    clock.sleep(0.02)
    assert link.telemetry().phase is FlightPhase.LOW_LEVEL
    assert any("land ignored" in text for _, text in link.firmware.log)
    link.land(0.0, 1.0)  # the link sends notify_setpoint_stop first, like CflibLink
    clock.sleep(2.0)
    assert link.telemetry().phase is FlightPhase.IDLE
