"""Motion-capture sources: the ``motioncapture`` mock type and the simulated source."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from skyduel.hardware.clock import SimulatedClock
from skyduel.hardware.mocap import MotionCaptureSource, PoseSource, SimulatedPoseSource


def test_motioncapture_mock_frames_are_stamped_on_receipt():
    pytest.importorskip("motioncapture")  # the optional "mocap" extra
    options = {"rigid_bodies": "cf1(1.0,2.0,0.5,1,0,0,0);cf2(0,-1.5,1,0.7071068,0,0,0.7071068)",
               "frequency": "100"}
    source = MotionCaptureSource("mock", options, ["cf1", "cf2", "missing"])
    assert isinstance(source, PoseSource)
    before = time.monotonic()
    source.start()
    deadline = time.monotonic() + 2.0
    samples = []
    while len(samples) < 6 and time.monotonic() < deadline:
        time.sleep(0.02)
        samples += source.read()
    source.stop()
    assert {sample.name for sample in samples} == {"cf1", "cf2"}
    cf1 = next(sample for sample in samples if sample.name == "cf1")
    cf2 = next(sample for sample in samples if sample.name == "cf2")
    assert cf1.position == pytest.approx([1.0, 2.0, 0.5])
    assert cf2.quaternion == pytest.approx([0.7071068, 0.0, 0.0, 0.7071068], abs=1e-6)
    assert all(before <= sample.time <= time.monotonic() for sample in samples)


def test_simulated_source_rate_latency_drops_and_blackout():
    clock = SimulatedClock()
    truth = lambda name, t: (np.array([t, 0.0, 1.0]), np.array([1.0, 0.0, 0.0, 0.0]))  # noqa: E731
    source = SimulatedPoseSource(["a", "b"], truth, clock, rate_hz=100.0, latency=0.01,
                                 drop_probability=0.1, position_noise=1e-3, seed=1)
    source.blackout("b", 0.5, 0.7)
    source.start()
    samples = []
    for tick in range(1, 51):
        clock.sleep_until(tick / 50.0)
        samples += source.read()
    a = [sample for sample in samples if sample.name == "a"]
    b = [sample for sample in samples if sample.name == "b"]
    assert 80 <= len(a) <= 100  # 100 frames in 1 s minus ~10% drops (the last one still in flight)
    assert not any(0.51 <= sample.time < 0.71 for sample in b)
    # stamped on receipt: the position (= capture time in x) lags the stamp by the latency
    lags = [sample.time - sample.position[0] for sample in a]
    assert np.mean(lags) == pytest.approx(0.01, abs=1e-3)
    assert np.std([sample.position[2] - 1.0 for sample in a]) == pytest.approx(1e-3, rel=0.3)
    assert all(math.isclose(np.linalg.norm(sample.quaternion), 1.0) for sample in samples)
