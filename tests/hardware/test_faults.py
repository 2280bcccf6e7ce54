"""Fault injection on simulated trials: each fault ends in its documented safe action and a log saying so."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.hardware.link import FlightPhase
from skyduel.hardware.runner import ABORTED, REFUSED
from skyduel.hardware.safety import SafetyConfig
from skyduel.hardware.sim_link import FirmwareConfig
from tests.hardware.conftest import VelocityPolicy

HOLD = (VelocityPolicy("pursuer"), VelocityPolicy("evader"))


def _events(result) -> list[str]:
    return [text for text in result.log["event"] if text]


def _landed(session, role_index: int) -> bool:
    firmware = session.fleet.firmware[role_index]
    state = session.fleet.true_state()
    return firmware.phase in (FlightPhase.IDLE, FlightPhase.LOCKED) and float(state.pos[role_index, 2]) < 0.02


def _assert_landed_softly(session, role_index: int) -> None:
    assert _landed(session, role_index)
    assert not session.fleet.firmware[role_index].crashed
    assert session.fleet.firmware[role_index].phase is FlightPhase.IDLE


def test_soft_geofence_breach_aborts_and_both_land(session_factory):
    session = session_factory()
    result = session.runner.run_trial(VelocityPolicy("pursuer", (2.5, 0.0, 0.0)), HOLD[1], 0)
    assert result.outcome == ABORTED
    assert any("pursuer: geofence_soft: ABORT" in text for text in _events(result))
    abort = result.log[result.log["phase"] == "abort"]
    assert len(abort) > 0 and abort["pursuer_x"].max() < 2.0 + 0.3  # stopped before the soft fence
    _assert_landed_softly(session, 0)
    _assert_landed_softly(session, 1)


def test_hard_geofence_breach_cuts_the_motors(session_factory):
    safety = SafetyConfig(soft_margin=0.05, hard_margin=0.1, lookahead=0.0)
    session = session_factory(safety=safety)
    result = session.runner.run_trial(VelocityPolicy("pursuer", (3.0, 0.0, 0.0)), HOLD[1], 0)
    events = _events(result)
    assert result.outcome == "PURSUER_OOB"  # the game ended it first, the overshoot then hit the hard fence
    assert any("pursuer: geofence_hard: EMERGENCY_STOP" in text for text in events)
    assert any("pursuer: emergency_stop" in text for text in events)
    assert session.fleet.firmware[0].phase is FlightPhase.LOCKED
    _assert_landed_softly(session, 1)


def test_tracking_loss_aborts_after_150_ms_and_stops_after_half_a_second(session_factory):
    session = session_factory()
    session.poses.blackout("cf2", 4.0, 100.0)  # evader lost for good during the engagement
    result = session.runner.run_trial(*HOLD, 0)
    events = _events(result)
    lost = result.log[result.log["event"].str.contains("evader: tracking_lost")]
    assert result.outcome == ABORTED and len(lost) == 1
    assert 4.15 <= lost["time"].iloc[0] <= 4.15 + 0.05
    stopped = result.log[result.log["event"].str.contains("evader: tracking_timeout: EMERGENCY_STOP")]
    assert len(stopped) == 1 and 4.5 <= stopped["time"].iloc[0] <= 4.56
    assert any("evader: emergency_stop" in text for text in events)
    assert session.fleet.firmware[1].phase is FlightPhase.LOCKED
    _assert_landed_softly(session, 0)


def test_short_tracking_gap_is_bridged_and_the_runner_never_waits_in_real_time(session_factory, monkeypatch):
    import time

    def no_sleep(seconds):  # a wall-clock bound would depend on the machine's load: forbid sleeping instead
        raise AssertionError(f"time.sleep({seconds}) called on a simulated clock")

    session = session_factory()
    session.poses.blackout("cf1", 4.0, 4.1)
    monkeypatch.setattr(time, "sleep", no_sleep)
    result = session.runner.run_trial(*HOLD, 0)
    assert result.outcome == "ESCAPE" and not _events(result)
    assert result.steps == 500 and session.clock.now() > 10.0


def test_link_loss_lands_the_other_drone_and_the_watchdog_stops_the_lost_one(session_factory):
    session = session_factory()
    session.fleet.cut_link("cf1", 4.0)
    result = session.runner.run_trial(*HOLD, 0)
    assert result.outcome == ABORTED
    assert any("pursuer: link_lost: ABORT" in text for text in _events(result))
    log = [text for _, text in session.fleet.firmware[0].log]
    assert any(text.startswith("watchdog: level out") for text in log)
    assert any(text.startswith("locked: watchdog") for text in log)
    assert session.fleet.firmware[0].phase is FlightPhase.LOCKED
    _assert_landed_softly(session, 1)


def test_watchdog_levels_out_then_stops_when_setpoints_stop():
    from skyduel.hardware.clock import SimulatedClock
    from skyduel.hardware.sim_link import SimulatedFleet

    clock = SimulatedClock()
    fleet = SimulatedFleet(clock, ["a"], np.array([[0.0, 0.0, 20.0]]),
                           firmware=FirmwareConfig(requires_arming=False), seed=0)
    link = fleet.link("a")
    for _ in range(25):
        link.send_rate_thrust(2.0, 0.0, 0.0, 0.5)  # rolling: the drone is tilted when setpoints stop
        clock.sleep(0.02)
    clock.sleep(0.45)
    assert link.telemetry().phase is FlightPhase.LOW_LEVEL
    clock.sleep(0.1)
    assert link.telemetry().phase is FlightPhase.LEVEL_OUT
    clock.sleep(1.0)
    quat = fleet.true_state().quat[0]
    assert 1.0 - abs(quat[0]) < 0.01 or abs(quat[1]) < 0.1  # levelled out (roll back near zero)
    clock.sleep(0.5)
    assert link.telemetry().phase is FlightPhase.LOCKED


def test_low_battery_before_the_trial_refuses_to_fly(session_factory):
    session = session_factory()
    session.fleet.set_battery("cf2", 3.6)
    result = session.runner.run_trial(*HOLD, 0)
    assert result.outcome == REFUSED
    assert any("evader: battery_low: REFUSE" in text for text in _events(result))
    assert all(firmware.phase is FlightPhase.IDLE for firmware in session.fleet.firmware)
    assert np.allclose(session.fleet.true_state().pos[:, 2], 0.0)  # nothing took off


def test_low_battery_in_flight_aborts_and_lands(session_factory):
    session = session_factory()
    session.clock.on_advance(lambda now: session.fleet.set_battery("cf1", 3.1) if now >= 4.0 else None)
    result = session.runner.run_trial(*HOLD, 0)
    assert result.outcome == ABORTED
    assert any("pursuer: battery_low: ABORT" in text for text in _events(result))
    _assert_landed_softly(session, 0)
    _assert_landed_softly(session, 1)


def test_ctrl_c_lands_both_and_logs_the_interruption(session_factory):
    session = session_factory()
    fired = []

    def interrupt(now: float) -> None:
        if now >= 4.0 and not fired:
            fired.append(now)
            raise KeyboardInterrupt

    session.clock.on_advance(interrupt)
    with pytest.raises(KeyboardInterrupt):
        session.runner.run_trial(*HOLD, 0)
    log = session.runner.log.finish(ABORTED)
    assert any("both: interrupted: ABORT" in text for text in log["event"] if text)
    assert (log["phase"] == "abort").any()
    _assert_landed_softly(session, 0)
    _assert_landed_softly(session, 1)
