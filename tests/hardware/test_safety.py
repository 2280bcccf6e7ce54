"""Safety checks in isolation: fences with look-ahead, tracking ages, link and battery thresholds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skyduel.errors import ConfigError
from skyduel.hardware.link import FlightPhase, Telemetry
from skyduel.hardware.safety import SafetyAction, SafetyConfig, SafetyMonitor


def _telemetry(voltage: float = 4.1, link_ok: bool = True) -> Telemetry:
    return Telemetry(voltage, FlightPhase.LOW_LEVEL, True, link_ok, 1.0)


def test_geofence_look_ahead_soft_and_hard():
    monitor = SafetyMonitor(SafetyConfig())
    inside, still = np.array([1.9, 0.0, 1.0]), np.zeros(3)
    assert monitor.check_geofence("p", inside, still) == []
    (soft,) = monitor.check_geofence("p", inside, np.array([2.0, 0.0, 0.0]))  # 1.9 + 0.6 > 2.3
    assert soft.kind == "geofence_soft" and soft.action is SafetyAction.ABORT
    (hard,) = monitor.check_geofence("p", np.array([2.61, 0.0, 1.0]), still)
    assert hard.kind == "geofence_hard" and hard.action is SafetyAction.EMERGENCY_STOP
    # the floor is a hard boundary too, and a descending drone may land when not airborne
    assert monitor.check_geofence("p", np.array([0.0, 0.0, 0.2]), np.array([0.0, 0.0, -1.0]))
    assert monitor.check_geofence("p", np.array([0.0, 0.0, 0.2]), np.array([0.0, 0.0, -1.0]),
                                  airborne=False) == []


@pytest.mark.parametrize(("age", "expected"), [(0.1, None), (0.2, "tracking_lost"), (0.6, "tracking_timeout"),
                                               (math.inf, "tracking_timeout")])
def test_tracking_age_thresholds(age, expected):
    events = SafetyMonitor(SafetyConfig()).check_tracking("e", age)
    assert [event.kind for event in events] == ([expected] if expected else [])


def test_link_and_battery():
    monitor = SafetyMonitor(SafetyConfig())
    assert monitor.check_link("p", _telemetry(link_ok=False))[0].action is SafetyAction.ABORT
    assert monitor.check_battery("p", _telemetry(3.7), before_trial=True)[0].action is SafetyAction.REFUSE
    assert monitor.check_battery("p", _telemetry(3.7), before_trial=False) == []
    assert monitor.check_battery("p", _telemetry(3.2), before_trial=False)[0].action is SafetyAction.ABORT
    assert monitor.check_battery("p", _telemetry(math.nan), before_trial=True) == []


def test_config_validation_names_the_field():
    with pytest.raises(ConfigError, match="hard_margin"):
        SafetyConfig(soft_margin=0.5, hard_margin=0.4)
    with pytest.raises(ConfigError, match="tracking_stop_s"):
        SafetyConfig(tracking_abort_s=0.5, tracking_stop_s=0.2)
    with pytest.raises(ConfigError, match="lookahead"):
        SafetyConfig(lookahead=-1.0)
