"""State estimation from motion capture with filterpy: one position and one attitude filter per drone.

- ``PositionFilter``: a linear Kalman filter on ``[p, v, a]`` (constant acceleration, white jerk), whose
  ``F`` and ``Q`` are rebuilt from the real interval between frames, so dropped frames just mean a longer
  prediction. Frames older than the filter's time (late, out of order) are dropped and counted; frames
  failing a chi-square gate (marker swaps, reflections) are rejected and counted.
- ``AttitudeFilter``: a multiplicative (error-state) Kalman filter: the nominal quaternion is propagated
  with the estimated body rate, the filter state is ``[dtheta, omega, omega_dot]`` in the body frame, the
  measurement is the rotation vector from the nominal to the measured attitude; after each update the
  error is folded into the nominal quaternion. It gives the body rates the policies observe.
- ``DroneEstimator`` joins both and returns the ``QuadrotorState`` rows that ``skyduel.game.observe`` reads
  (rotor speeds are not observed; they are filled with the hover speed and no policy reads them).
"""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np
from filterpy.kalman import KalmanFilter

from skyduel.config import Checked, positive
from skyduel.dynamics.params import GRAVITY
from skyduel.dynamics.state import QuadrotorState
from skyduel.hardware.mocap import PoseSample
from skyduel.hardware.rotations import quat_conjugate, quat_exp, quat_log, quat_multiply, quat_to_matrix

__all__ = ["AttitudeFilter", "DroneEstimator", "EstimatorConfig", "PositionFilter", "estimates_to_state"]

CHI2_GATE_3DOF = 16.27  # chi-square 99.9% quantile with 3 degrees of freedom


@dataclasses.dataclass(frozen=True)
class EstimatorConfig(Checked):
    """Noise settings of the motion-capture filters."""

    config_label: ClassVar[str] = "EstimatorConfig."

    position_noise: float = positive(1e-3)
    """Std of a position measurement [m] (Vicon/OptiTrack: well under 1 mm; 1 mm leaves margin)."""
    attitude_noise: float = positive(math.radians(0.5))
    """Std of an attitude measurement per axis [rad]."""
    jerk_density: float = positive(20.0)
    """Power spectral density of the jerk driving the position model [m^2/s^5]; larger follows sharper
    manoeuvres with less lag but more noise (tests/hardware/test_estimation.py measures the trade-off)."""
    angular_jerk_density: float = positive(3.0)
    """Power spectral density of the unmodelled angular acceleration on the body rate [rad^2/s^3]."""
    rate_time_constant: float = positive(0.03)
    """Closed body-rate loop time constant used to predict the rate from its command [s]; with
    ``motor_time_constant`` it matches the simulator's step response (rate PID Kp = 20 1/s, 63% at ~55 ms)."""
    motor_time_constant: float = positive(0.025)
    """Motor lag in front of the rate loop [s] (``QuadrotorParams.tau_mot``)."""
    max_prediction: float = positive(0.5)
    """Longest gap [s] the filters bridge; after that they restart from the next frame."""
    gate: bool = True
    """Reject measurements outside the chi-square gate."""
    max_rejections: int = 3
    """After this many consecutive rejections the filter restarts from the measurement (it was the filter,
    not the measurements, that was wrong)."""


_IDENTITY3 = np.eye(3)


def _per_axis(scalar: np.ndarray) -> np.ndarray:
    """``np.kron(scalar, I3)``: the same (n, m) model on each of three axes, as a (3n, 3m) matrix.

    One broadcast product (the same multiplications as ``np.kron``, bit for bit); ``np.kron`` and
    ``np.block`` spent most of the estimator's time on these 9 x 9 matrices at 100 Hz per drone.
    """
    rows, columns = scalar.shape
    return (scalar[:, None, :, None] * _IDENTITY3[None, :, None, :]).reshape(3 * rows, 3 * columns)


def _transition(dt: float) -> np.ndarray:
    """(9, 9) constant-acceleration transition for three axes laid out [x(3), x'(3), x''(3)]."""
    return _per_axis(np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]]))


def _jerk_noise(dt: float, density: float) -> np.ndarray:
    """(9, 9) process noise of white jerk with spectral density ``density`` over ``dt``."""
    block = np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6],
                      [dt**4 / 8, dt**3 / 3, dt**2 / 2],
                      [dt**3 / 6, dt**2 / 2, dt]]) * density
    return _per_axis(block)


def _new_filter(measurement_std: float) -> KalmanFilter:
    """A filterpy filter over 9 states measuring the first three."""
    kalman = KalmanFilter(dim_x=9, dim_z=3)
    kalman.H = np.hstack([np.eye(3), np.zeros((3, 6))])
    kalman.R = np.eye(3) * measurement_std**2
    return kalman


class PositionFilter:
    """Position, velocity and unmodelled acceleration of one rigid body from position fixes.

    With a known command (``set_input``: the world acceleration the commanded thrust and the estimated
    attitude produce) the prediction adds it, and the acceleration state only carries what the model
    misses (drag, thrust-mapping error); without one it is the whole acceleration.
    """

    def __init__(self, config: EstimatorConfig) -> None:
        """Create an uninitialized filter."""
        self.config = config
        self.kalman = _new_filter(config.position_noise)
        self.time: float | None = None
        self.rejected = 0
        self.consecutive_rejections = 0
        self.input_acceleration = np.zeros(3)

    def reset(self, position: np.ndarray, time: float) -> None:
        """Start at ``position`` at rest."""
        self.kalman.x = np.concatenate([position, np.zeros(6)]).reshape(9, 1)
        self.kalman.P = np.diag([self.config.position_noise**2] * 3 + [1.0] * 3 + [25.0] * 3)
        self.time = time

    def _input(self, dt: float) -> np.ndarray:
        """State increment of the known acceleration over ``dt``."""
        a = self.input_acceleration
        return np.concatenate([0.5 * dt * dt * a, dt * a, np.zeros(3)]).reshape(9, 1)

    def predict_to(self, time: float) -> None:
        """Propagate the estimate to ``time``."""
        dt = time - self.time
        if dt > 0:
            density = self.config.jerk_density
            self.kalman.predict(F=_transition(dt), Q=_jerk_noise(dt, density))
            self.kalman.x += self._input(dt)
            self.time = time

    def update(self, position: np.ndarray, time: float) -> bool:
        """Fuse one fix; returns False when it was gated out."""
        if self.time is None or time - self.time > self.config.max_prediction:
            self.reset(position, time)
            return True
        self.predict_to(time)
        residual = position.reshape(3, 1) - self.kalman.H @ self.kalman.x
        innovation = self.kalman.H @ self.kalman.P @ self.kalman.H.T + self.kalman.R
        distance = float((residual.T @ np.linalg.solve(innovation, residual))[0, 0])
        if self.config.gate and distance > CHI2_GATE_3DOF:
            self.rejected += 1
            self.consecutive_rejections += 1
            if self.consecutive_rejections > self.config.max_rejections:
                self.reset(position, time)
                self.consecutive_rejections = 0
                return True
            return False
        self.consecutive_rejections = 0
        self.kalman.update(position.reshape(3, 1))
        return True

    def estimate_at(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity extrapolated to ``time`` (the filter itself is not changed)."""
        dt = max(time - self.time, 0.0)
        x = _transition(dt) @ self.kalman.x + self._input(dt)
        return x[0:3, 0].copy(), x[3:6, 0].copy()


def _rate_model(dt: float, motor_time_constant: float, loop_time_constant: float,
                aided: bool) -> tuple[np.ndarray, np.ndarray]:
    """Discrete transition (9, 9) of [dtheta, omega, omega_f] and input matrix (9, 3) of the rate command.

    Aided: the onboard rate loop as two first-order lags in series, the motors (``omega_f`` follows the
    command with ``motor_time_constant``) and the closed rate loop (``omega`` follows ``omega_f`` with
    ``loop_time_constant``), discretized exactly for a command held over ``dt``. Unaided: ``omega`` is a
    random walk.
    """
    if not aided:
        scalar = np.array([[1.0, dt, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        return _per_axis(scalar), np.zeros((9, 3))
    tm, tc = motor_time_constant, loop_time_constant
    if abs(tm - tc) < 1e-6:
        tc = tm * (1.0 + 1e-3)  # the closed form below needs distinct time constants
    a, c = math.exp(-dt / tm), math.exp(-dt / tc)
    ratio = tm / (tm - tc)
    g = ratio * (a - c)  # omega response to a unit motor-state deviation
    h = ratio * (tm * (1.0 - a) - tc * (1.0 - c))  # its integral (dtheta)
    scalar = np.array([[1.0, tc * (1.0 - c), h],
                       [0.0, c, g],
                       [0.0, 0.0, a]])
    inputs = np.array([[dt - tc * (1.0 - c) - h], [1.0 - c - g], [1.0 - a]])
    return _per_axis(scalar), _per_axis(inputs)


class AttitudeFilter:
    """Attitude and body rates of one rigid body from attitude fixes (multiplicative Kalman filter).

    The state is ``[dtheta, omega, omega_f]`` (body frame). With a known body-rate command (``set_input``)
    the rate is predicted through the onboard rate loop's response (``_rate_model``), which removes most of
    the lag a pure differentiator has; without one the rate is a random walk.
    """

    def __init__(self, config: EstimatorConfig) -> None:
        """Create an uninitialized filter."""
        self.config = config
        self.kalman = KalmanFilter(dim_x=9, dim_z=3)
        self.kalman.H = np.hstack([np.eye(3), np.zeros((3, 6))])
        self.kalman.R = np.eye(3) * config.attitude_noise**2
        self.quaternion = np.array([1.0, 0.0, 0.0, 0.0])
        self.time: float | None = None
        self.rejected = 0
        self.consecutive_rejections = 0
        self.rate_command: np.ndarray | None = None

    def reset(self, quaternion: np.ndarray, time: float) -> None:
        """Start at ``quaternion`` with zero body rate."""
        self.quaternion = quaternion / np.linalg.norm(quaternion)
        self.kalman.x = np.zeros((9, 1))
        self.kalman.P = np.diag([self.config.attitude_noise**2] * 3 + [4.0] * 6)
        self.time = time

    def _propagate(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Transition, predicted state and rotation increment over ``dt``."""
        aided = self.rate_command is not None
        transition, inputs = _rate_model(dt, self.config.motor_time_constant,
                                         self.config.rate_time_constant, aided)
        state = transition @ self.kalman.x
        if aided:
            state = state + inputs @ self.rate_command.reshape(3, 1)
        else:
            state[6:9] = state[3:6]  # keep the motor state on the rate while unaided
        return transition, state, state[0:3, 0].copy()

    def predict_to(self, time: float) -> None:
        """Propagate the nominal attitude with the estimated body rate and the error covariance."""
        dt = time - self.time
        if dt <= 0:
            return
        transition, state, rotation = self._propagate(dt)
        noise = self.config.angular_jerk_density * dt  # white angular acceleration on omega
        q = np.zeros((9, 9))
        q[0:3, 0:3] = np.eye(3) * noise * dt * dt / 3
        q[0:3, 3:6] = q[3:6, 0:3] = np.eye(3) * noise * dt / 2
        q[3:6, 3:6] = np.eye(3) * noise
        self.kalman.P = transition @ self.kalman.P @ transition.T + q
        self.kalman.x = state
        self.quaternion = quat_multiply(self.quaternion, quat_exp(rotation))
        self.quaternion /= np.linalg.norm(self.quaternion)
        self.kalman.x[0:3, 0] = 0.0  # the rotation now lives in the nominal quaternion
        self.time = time

    def update(self, quaternion: np.ndarray, time: float) -> bool:
        """Fuse one attitude fix; returns False when it was gated out."""
        if self.time is None or time - self.time > self.config.max_prediction:
            self.reset(quaternion, time)
            return True
        self.predict_to(time)
        error = quat_log(quat_multiply(quat_conjugate(self.quaternion), quaternion)).reshape(3, 1)
        innovation = self.kalman.P[0:3, 0:3] + self.kalman.R
        if self.config.gate and float((error.T @ np.linalg.solve(innovation, error))[0, 0]) > CHI2_GATE_3DOF:
            self.rejected += 1
            self.consecutive_rejections += 1
            if self.consecutive_rejections > self.config.max_rejections:
                self.reset(quaternion, time)
                self.consecutive_rejections = 0
                return True
            return False
        self.consecutive_rejections = 0
        self.kalman.update(error)
        correction = self.kalman.x[0:3, 0].copy()
        self.quaternion = quat_multiply(self.quaternion, quat_exp(correction))
        self.quaternion /= np.linalg.norm(self.quaternion)
        self.kalman.x[0:3, 0] = 0.0
        return True

    def estimate_at(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Attitude (w, x, y, z) and body rate extrapolated to ``time``."""
        dt = max(time - self.time, 0.0)
        _, state, rotation = self._propagate(dt)
        quaternion = quat_multiply(self.quaternion, quat_exp(rotation))
        return quaternion / np.linalg.norm(quaternion), state[3:6, 0].copy()


class DroneEstimator:
    """Position/velocity and attitude/body-rate estimate of one drone from ``PoseSample``s."""

    def __init__(self, name: str, config: EstimatorConfig | None = None,
                 hover_rotor_speed: float = 0.0) -> None:
        """Create the two filters for rigid body ``name``."""
        self.name = name
        self.config = config or EstimatorConfig()
        self.position = PositionFilter(self.config)
        self.attitude = AttitudeFilter(self.config)
        self.hover_rotor_speed = float(hover_rotor_speed)
        self.last_sample_time: float | None = None
        self.late_frames = 0
        self.frames = 0
        self._specific_thrust: float | None = None

    def update(self, sample: PoseSample) -> None:
        """Fuse one sample; samples not newer than the last fused one are counted as late and skipped."""
        if self.last_sample_time is not None and sample.time <= self.last_sample_time:
            self.late_frames += 1
            return
        self.attitude.update(np.asarray(sample.quaternion, dtype=np.float64), sample.time)
        self.position.update(np.asarray(sample.position, dtype=np.float64), sample.time)
        self.last_sample_time = sample.time
        self._refresh_input()
        self.frames += 1

    def set_command(self, rate_command: np.ndarray | None, thrust: float | None = None,
                    mass: float | None = None) -> None:
        """Tell the filters the command (body rates [rad/s], thrust [N]); None: unknown (high level)."""
        self.attitude.rate_command = None if rate_command is None else np.asarray(rate_command, float)
        known = rate_command is not None and thrust is not None and mass is not None
        self._specific_thrust = float(thrust) / float(mass) if known else None
        self._refresh_input()

    def _refresh_input(self) -> None:
        """World acceleration of the commanded thrust along the current attitude estimate."""
        if self._specific_thrust is None or not self.initialized:
            self.position.input_acceleration = np.zeros(3)
            return
        axis = quat_to_matrix(self.attitude.quaternion)[:, 2]
        self.position.input_acceleration = axis * self._specific_thrust - np.array([0.0, 0.0, GRAVITY])

    @property
    def initialized(self) -> bool:
        """True once a frame has been fused."""
        return self.last_sample_time is not None

    def age(self, time: float) -> float:
        """Seconds since the last fused frame (inf before the first)."""
        return math.inf if self.last_sample_time is None else time - self.last_sample_time

    def estimate(self, time: float) -> dict[str, np.ndarray]:
        """Return ``pos``, ``quat``, ``vel``, ``omega`` (numpy float64) extrapolated to ``time``."""
        if not self.initialized:
            raise RuntimeError(f"{self.name}: no motion-capture frame received yet")
        pos, vel = self.position.estimate_at(time)
        quat, omega = self.attitude.estimate_at(time)
        return {"pos": pos, "quat": quat, "vel": vel, "omega": omega}


def estimates_to_state(estimates: list[dict[str, np.ndarray]],
                       hover_rotor_speed: float = 0.0) -> QuadrotorState:
    """Stack per-drone estimates into a float32 ``QuadrotorState`` (rotors at ``hover_rotor_speed``)."""
    fields = {name: np.stack([e[name] for e in estimates]).astype(np.float32)
              for name in ("pos", "quat", "vel", "omega")}
    rotor = np.full((len(estimates), 4), hover_rotor_speed, dtype=np.float32)
    return QuadrotorState(rotor=rotor, **fields)
