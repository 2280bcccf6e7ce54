"""Motion capture: ``PoseSource``, ``MotionCaptureSource`` over ``motioncapture``, and a simulated source.

Frames carry no timestamps in ``motioncapture`` (and network delay varies), so every sample is stamped with
the client clock when it is received; the estimator treats that stamp as the measurement time, which makes
the system latency (typically 5-15 ms for Vicon/OptiTrack over Ethernet) part of what the filter lags by.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from skyduel.hardware.clock import Clock, RealClock, SimulatedClock

__all__ = ["MotionCaptureSource", "PoseSample", "PoseSource", "SimulatedPoseSource", "TruthFunction"]

TruthFunction = Callable[[str, float], tuple[np.ndarray, np.ndarray]]
"""``truth(name, time) -> (position (3,), quaternion wxyz (4,))`` of a rigid body."""


@dataclasses.dataclass(frozen=True)
class PoseSample:
    """One rigid-body pose as received by the client."""

    name: str
    time: float  # client clock at receipt [s]
    position: np.ndarray  # (3,) world [m]
    quaternion: np.ndarray  # (4,) w, x, y, z, body -> world


@runtime_checkable
class PoseSource(Protocol):
    """A stream of rigid-body poses; ``read`` returns what arrived since the previous call."""

    names: tuple[str, ...]

    def start(self) -> None:
        """Begin receiving frames."""
        ...

    def stop(self) -> None:
        """Stop receiving frames."""
        ...

    def read(self) -> list[PoseSample]:
        """Return the samples received since the last ``read``, oldest first."""
        ...


class MotionCaptureSource:
    """Poses from a motion-capture system through ``motioncapture.connect(kind, options)``.

    ``kind`` is any type the package knows (``vicon``, ``optitrack``, ``qualisys``, ``vrpn``, ``mock`` ...);
    ``options`` its settings (``{"hostname": ...}``; ``mock`` takes
    ``{"rigid_bodies": "cf1(x,y,z,qw,qx,qy,qz)"}``).
    A daemon thread blocks in ``waitForNextFrame`` and stamps each frame with ``clock.now()`` on receipt.
    """

    def __init__(self, kind: str, options: Mapping[str, str], names: Sequence[str],
                 clock: Clock | None = None) -> None:
        """Prepare a source for the rigid bodies ``names``."""
        self.kind = kind
        self.options = {str(key): str(value) for key, value in options.items()}
        self.names = tuple(names)
        self._clock = clock or RealClock()
        self._lock = threading.Lock()
        self._pending: list[PoseSample] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._connection: Any | None = None
        self.frames_received = 0

    def start(self) -> None:
        """Connect and start the receiving thread."""
        import motioncapture

        self._connection = motioncapture.connect(self.kind, self.options)
        self._stop.clear()
        self._thread = threading.Thread(target=self._receive, name=f"mocap-{self.kind}", daemon=True)
        self._thread.start()

    def _receive(self) -> None:
        """Loop: wait for a frame, stamp it, keep the bodies we track."""
        while not self._stop.is_set():
            self._connection.waitForNextFrame()
            stamp = self._clock.now()
            bodies = self._connection.rigidBodies
            samples = []
            for name in self.names:
                body = bodies.get(name)
                if body is None:
                    continue
                rotation = body.rotation
                quaternion = np.array([rotation.w, rotation.x, rotation.y, rotation.z], dtype=np.float64)
                position = np.asarray(body.position, dtype=np.float64).copy()
                if np.all(np.isfinite(position)) and np.all(np.isfinite(quaternion)):
                    samples.append(PoseSample(name, stamp, position, quaternion))
            with self._lock:
                self._pending.extend(samples)
                self.frames_received += 1

    def stop(self) -> None:
        """Ask the thread to stop (it ends after its current frame)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)

    def read(self) -> list[PoseSample]:
        """Return and clear the samples received so far."""
        with self._lock:
            samples, self._pending = self._pending, []
        return samples


class SimulatedPoseSource:
    """A motion-capture system in simulation: frames at ``rate_hz`` with noise, latency and drops.

    Frames are captured at exact multiples of ``1 / rate_hz`` from ``truth(name, time)`` and become
    readable ``latency`` (+ uniform ``jitter``) seconds later, stamped with that receipt time. Each body
    is missing from a frame with probability ``drop_probability``; ``blackout(name, start, end)`` removes a
    body entirely for a while (lost tracking). Position noise is Gaussian with std ``position_noise`` [m];
    attitude noise is a random rotation with std ``attitude_noise`` [rad] per axis.
    """

    def __init__(self, names: Sequence[str], truth: TruthFunction, clock: SimulatedClock, *,
                 rate_hz: float = 100.0, position_noise: float = 1e-3,
                 attitude_noise: float = math.radians(0.5), latency: float = 5e-3, jitter: float = 0.0,
                 drop_probability: float = 0.0, seed: int | np.random.Generator | None = None) -> None:
        """Build the source; it captures frames whenever ``clock`` advances."""
        if rate_hz <= 0 or latency < 0 or jitter < 0 or not 0 <= drop_probability < 1:
            raise ValueError("rate_hz must be > 0, latency and jitter >= 0, drop_probability in [0, 1)")
        self.names = tuple(names)
        self._truth = truth
        self._clock = clock
        self.rate_hz = float(rate_hz)
        self.position_noise = float(position_noise)
        self.attitude_noise = float(attitude_noise)
        self.latency = float(latency)
        self.jitter = float(jitter)
        self.drop_probability = float(drop_probability)
        self._rng = np.random.default_rng(seed)
        self._next_frame = math.ceil(clock.now() * self.rate_hz)
        self._in_flight: list[tuple[float, int, PoseSample]] = []
        self._ready: list[PoseSample] = []
        self._sequence = 0
        self._blackouts: list[tuple[str, float, float]] = []
        self._running = False
        clock.on_advance(self._advance)

    def blackout(self, name: str, start: float, end: float) -> None:
        """Lose ``name`` from every frame captured in ``[start, end)``."""
        self._blackouts.append((name, float(start), float(end)))

    def start(self) -> None:
        """Begin capturing frames."""
        self._running = True
        self._next_frame = math.ceil(self._clock.now() * self.rate_hz)

    def stop(self) -> None:
        """Stop capturing frames."""
        self._running = False

    def _advance(self, now: float) -> None:
        """Capture every frame due up to ``now`` and deliver those whose latency has passed."""
        while self._running and self._next_frame / self.rate_hz <= now + 1e-12:
            self._capture(self._next_frame / self.rate_hz)
            self._next_frame += 1
        while self._in_flight and self._in_flight[0][0] <= now + 1e-12:
            self._ready.append(heapq.heappop(self._in_flight)[2])

    def _capture(self, time: float) -> None:
        """Record one noisy frame captured at ``time``."""
        for name in self.names:
            if self._rng.random() < self.drop_probability or self._blacked_out(name, time):
                continue
            position, quaternion = self._truth(name, time)
            noisy_position = np.asarray(position, dtype=np.float64) + self._rng.normal(
                0.0, self.position_noise, 3)
            noisy_quaternion = _perturb(np.asarray(quaternion, dtype=np.float64),
                                        self._rng.normal(0.0, self.attitude_noise, 3))
            receipt = time + self.latency + (self._rng.uniform(0.0, self.jitter) if self.jitter else 0.0)
            self._sequence += 1
            heapq.heappush(self._in_flight, (receipt, self._sequence,
                                             PoseSample(name, receipt, noisy_position, noisy_quaternion)))

    def _blacked_out(self, name: str, time: float) -> bool:
        """True when ``name`` is inside one of its blackout windows."""
        return any(body == name and start <= time < end for body, start, end in self._blackouts)

    def read(self) -> list[PoseSample]:
        """Return and clear the delivered samples, oldest receipt first."""
        samples, self._ready = self._ready, []
        return samples


def _perturb(quaternion: np.ndarray, rotation_vector: np.ndarray) -> np.ndarray:
    """Return ``quaternion`` rotated by the small body-frame ``rotation_vector`` [rad]."""
    from skyduel.hardware.rotations import quat_exp, quat_multiply

    result = quat_multiply(quaternion, quat_exp(rotation_vector))
    return result / np.linalg.norm(result)
