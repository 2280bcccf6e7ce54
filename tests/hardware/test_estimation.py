"""Motion-capture state estimation: accuracy at 1 mm / 0.5 deg noise with 5% dropped frames, robustness."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skyduel.hardware.clock import SimulatedClock
from skyduel.hardware.estimation import DroneEstimator, EstimatorConfig, estimates_to_state
from skyduel.hardware.mocap import PoseSample, SimulatedPoseSource
from skyduel.hardware.rotations import quat_conjugate, quat_exp, quat_log, quat_multiply

# Bounds on the estimation error of an agile manoeuvre (1.5 m/s circle of radius 0.8 m, 2.8 m/s^2
# centripetal, body rates up to ~3 rad/s) seen at 100 Hz with 1 mm / 0.5 deg noise and 5% dropped frames.
VELOCITY_RMSE_BOUND = 0.06  # m/s (measured 0.045 with the default EstimatorConfig)
BODY_RATE_RMSE_BOUND = 0.35  # rad/s (measured 0.25)
POSITION_RMSE_BOUND = 2e-3  # m (measured 1.2e-3)


def _truth_pose(time: float) -> tuple[np.ndarray, np.ndarray]:
    """A circle at 1.5 m/s with yaw turning and a roll/pitch wobble (body rates ~1-3 rad/s)."""
    radius, speed = 0.8, 1.5
    phase = speed / radius * time
    position = np.array([radius * math.cos(phase), radius * math.sin(phase), 1.0 + 0.2 * math.sin(time)])
    roll, pitch, yaw = 0.3 * math.sin(3.0 * time), 0.2 * math.cos(2.0 * time), 0.8 * time
    q = quat_multiply(quat_exp(np.array([0.0, 0.0, yaw])),
                      quat_multiply(quat_exp(np.array([0.0, pitch, 0.0])), quat_exp(np.array([roll, 0, 0]))))
    return position, q


def _truth_rates(time: float, step: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    """World velocity and body rate of the truth by central differences."""
    p0, q0 = _truth_pose(time - step)
    p1, q1 = _truth_pose(time + step)
    velocity = (p1 - p0) / (2 * step)
    omega = quat_log(quat_multiply(quat_conjugate(q0), q1)) / (2 * step)
    return velocity, omega


def _run(drop_probability: float, seconds: float = 6.0, seed: int = 3, latency: float = 0.0):
    clock = SimulatedClock()
    source = SimulatedPoseSource(["cf1"], lambda name, t: _truth_pose(t), clock, rate_hz=100.0,
                                 position_noise=1e-3, attitude_noise=math.radians(0.5), latency=latency,
                                 drop_probability=drop_probability, seed=seed)
    estimator = DroneEstimator("cf1", EstimatorConfig())
    source.start()
    errors = {"pos": [], "vel": [], "omega": []}
    for tick in range(1, int(seconds * 50) + 1):
        now = tick / 50.0
        clock.sleep_until(now)
        for sample in source.read():
            estimator.update(sample)
        if now < 1.0:  # let the filters converge
            continue
        estimate = estimator.estimate(now - latency)
        position, _ = _truth_pose(now - latency)
        velocity, omega = _truth_rates(now - latency)
        errors["pos"].append(estimate["pos"] - position)
        errors["vel"].append(estimate["vel"] - velocity)
        errors["omega"].append(estimate["omega"] - omega)
    rmse = {key: float(np.sqrt(np.mean(np.sum(np.square(value), axis=1)))) for key, value in errors.items()}
    return rmse, estimator


def test_accuracy_at_1mm_half_degree_noise_with_5_percent_dropped_frames():
    rmse, estimator = _run(drop_probability=0.05)
    print(f"position RMSE {rmse['pos'] * 1e3:.2f} mm, velocity RMSE {rmse['vel']:.4f} m/s, "
          f"body-rate RMSE {rmse['omega']:.3f} rad/s")
    assert rmse["pos"] < POSITION_RMSE_BOUND
    assert rmse["vel"] < VELOCITY_RMSE_BOUND
    assert rmse["omega"] < BODY_RATE_RMSE_BOUND
    assert estimator.frames < 600  # some frames really were dropped


def test_dropping_frames_costs_little_accuracy():
    clean, _ = _run(drop_probability=0.0)
    dropped, _ = _run(drop_probability=0.05)
    assert dropped["vel"] < 1.5 * clean["vel"] + 5e-3
    assert dropped["omega"] < 1.5 * clean["omega"] + 0.05


def test_late_frames_are_skipped_and_outliers_gated():
    estimator = DroneEstimator("cf1", EstimatorConfig())
    q = np.array([1.0, 0.0, 0.0, 0.0])
    for k in range(50):
        estimator.update(PoseSample("cf1", k / 100.0, np.array([0.0, 0.0, 1.0]), q))
    estimator.update(PoseSample("cf1", 0.2, np.array([5.0, 0.0, 1.0]), q))  # late and wrong
    assert estimator.late_frames == 1
    estimator.update(PoseSample("cf1", 0.5, np.array([0.5, 0.0, 1.0]), q))  # 50 cm jump in 10 ms: swap
    assert estimator.position.rejected == 1
    estimate = estimator.estimate(0.5)
    assert np.allclose(estimate["pos"], [0.0, 0.0, 1.0], atol=2e-3)
    state = estimates_to_state([estimate, estimate])
    assert state.pos.shape == (2, 3) and state.pos.dtype == np.float32


def test_long_gap_restarts_the_filter_from_the_next_frame():
    estimator = DroneEstimator("cf1", EstimatorConfig(max_prediction=0.3))
    q = np.array([1.0, 0.0, 0.0, 0.0])
    for k in range(20):
        estimator.update(PoseSample("cf1", k / 100.0, np.array([0.01 * k, 0.0, 1.0]), q))
    estimator.update(PoseSample("cf1", 2.0, np.array([1.0, 1.0, 1.0]), q))
    assert estimator.estimate(2.0)["pos"] == pytest.approx([1.0, 1.0, 1.0])
    assert np.allclose(estimator.estimate(2.0)["vel"], 0.0)
