"""``SimulatedFleet``: Crazyflies simulated by ``skyduel.dynamics``, each reached through its link.

A ``SimulatedFleet`` owns one ``QuadrotorSim`` for all its drones (stepped at the 500 Hz physics rate,
vectorized over drones) and emulates, per drone, what the firmware does with the packets it receives:

- rate/thrust setpoints go straight to the simulator's body-rate PID (the same PID training used);
- the high-level commander (takeoff, go_to, land) and velocity setpoints run the cascaded position/velocity
  controller of ``skyduel.dynamics.cascade`` on minimum-jerk position references;
- the supervisor's setpoint watchdog: with low-level streaming and no setpoint for 0.5 s the drone levels
  out (roll/pitch to zero, last thrust kept), after 2 s the motors stop and the drone is locked;
- the Brushless' arming: a takeoff without arming is ignored, like motors that refuse to spin;
- the ground: the floor at z = 0 stops the drone (velocity and body rates zeroed, attitude levelled);
  touching down faster than ``crash_speed`` is recorded as a crash.

The radio can be degraded: every packet is delayed by ``latency`` and lost with ``packet_loss``;
``cut_link(time)`` loses everything from ``time`` on. The simulated onboard estimator is perfect (it reads
the true state), so ``send_extpose`` is only counted. The battery is a coarse model: it drains with the
thrust and sags under load; ``set_battery`` injects a voltage. ``link(name)`` gives a drone's
``SimulatedCrazyflie`` (``skyduel.hardware.sim_crazyflie``), the ``CrazyflieLink`` that turns calls and raw
CRTP packets into the packets this fleet delivers. ``install_app(name, app)`` puts the onboard skyduel app
(``skyduel.hardware.sim_onboard``) on a drone: it receives the opponent-state packets of the app channel and
flies the exported C policy at 50 Hz (``skyduel fly --onboard``).
"""

from __future__ import annotations

import bisect
import heapq
import math
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np

from skyduel.dynamics import QuadrotorParams, QuadrotorState
from skyduel.dynamics.actions import command_to_action
from skyduel.dynamics.cascade import CascadeController, rotation_from_quaternion
from skyduel.hardware.clock import SimulatedClock
from skyduel.hardware.link import FlightPhase
from skyduel.hardware.rotations import quat_exp, yaw_of
from skyduel.hardware.sim_crazyflie import SimulatedCrazyflie
from skyduel.hardware.sim_firmware import FirmwareConfig, FirmwareState, MinimumJerkPlan

__all__ = ["FirmwareConfig", "SimulatedFleet"]


class SimulatedFleet:
    """Simulated Crazyflies sharing one simulator and one clock; ``link(name)`` gives each one's link."""

    def __init__(self, clock: SimulatedClock, names: Sequence[str], positions: np.ndarray, *,
                 params: QuadrotorParams | None = None, firmware: FirmwareConfig | None = None,
                 physics_hz: int = 500, seed: int | None = None, yaws: Sequence[float] | None = None) -> None:
        """Place the drones at rest at ``positions`` (N, 3) (z = 0: on the floor)."""
        from skyduel.dynamics import QuadrotorSim

        self.clock = clock
        self.names = tuple(names)
        self.params = params or QuadrotorParams.crazyflie_brushless()
        self.config = firmware or FirmwareConfig()
        self.dt = 1.0 / physics_hz
        count = len(self.names)
        self.sim = QuadrotorSim(count, self.params, seed=seed, physics_hz=physics_hz, policy_hz=physics_hz)
        state = QuadrotorState.at_rest(np.asarray(positions, dtype=np.float32).reshape(count, 3))
        if yaws is not None:
            state.quat[:] = np.stack([quat_exp(np.array([0.0, 0.0, yaw])) for yaw in yaws]).astype(np.float32)
        self.sim.reset(np.ones(count, dtype=bool), state)
        # The firmware runs its position controller at 100 Hz (stabilizer POSITION_RATE), rates at 500 Hz.
        self._position_divider = max(1, round(physics_hz / 100))
        self.cascade = CascadeController(self.params, dt=self.dt * self._position_divider, num_slots=count)
        self._onboard = np.zeros(count, dtype=bool)
        self._onboard_actions = np.zeros((count, 4), dtype=np.float32)
        self._step_count = 0
        self.firmware = [FirmwareState() for _ in self.names]
        self._rng = np.random.default_rng(seed)
        self._queue: list[tuple[float, int, int, str, tuple]] = []
        self._sequence = 0
        self.time = clock.now()
        self._history_times: deque[float] = deque(maxlen=1000)
        self._history: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=1000)
        self.apps: dict[int, Any] = {}
        self._app_divider = max(1, round(physics_hz / 50))
        self._record()
        clock.on_advance(self._advance)

    # ----------------------------------------------------------------------------- radio
    def link(self, name: str) -> SimulatedCrazyflie:
        """The ``CrazyflieLink`` of drone ``name``."""
        if name not in self.names:
            raise KeyError(f"no simulated drone {name!r}; drones: {', '.join(self.names)}")
        return SimulatedCrazyflie(self, self.names.index(name))

    def send(self, drone: int, kind: str, payload: tuple = ()) -> None:
        """Queue a packet for delivery after the radio latency (or lose it)."""
        firmware = self.firmware[drone]
        now = self.clock.now()
        if now >= firmware.link_cut_at or self._rng.random() < self.config.packet_loss:
            firmware.packets_lost += 1
            return
        self._sequence += 1
        heapq.heappush(self._queue, (now + self.config.latency, self._sequence, drone, kind, payload))

    def cut_link(self, name: str, time: float) -> None:
        """Lose every packet to and from ``name`` from ``time`` on."""
        self.firmware[self.names.index(name)].link_cut_at = float(time)

    def install_app(self, name: str, app: Any) -> None:
        """Run the onboard ``app`` (a ``SimulatedOnboardApp``) on drone ``name``."""
        self.apps[self.names.index(name)] = app

    def set_battery(self, name: str, voltage: float | None) -> None:
        """Force the battery reading of ``name`` (None: back to the model)."""
        self.firmware[self.names.index(name)].battery_override = voltage

    # ----------------------------------------------------------------------------- truth
    def true_state(self) -> QuadrotorState:
        """A numpy copy of the simulated state of all drones."""
        return self.sim.state.to_numpy()

    def true_pose_at(self, name: str, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and attitude of ``name`` at the physics step nearest ``time`` (last ~2 s kept)."""
        index = self.names.index(name)
        position = bisect.bisect_left(self._history_times, time)
        position = min(max(position, 0), len(self._history_times) - 1)
        times = self._history_times
        if position > 0 and abs(times[position - 1] - time) < abs(times[position] - time):
            position -= 1
        pos, quat = self._history[position]
        return pos[index].astype(np.float64), quat[index].astype(np.float64)

    def _record(self) -> None:
        """Append the current poses to the history."""
        state = self.sim.state
        self._history_times.append(self.time)
        self._history.append((np.array(state.pos, dtype=np.float64), np.array(state.quat, dtype=np.float64)))

    # ----------------------------------------------------------------------------- firmware
    def _advance(self, now: float) -> None:
        """Run physics steps up to ``now``."""
        while self.time + self.dt <= now + 1e-9:
            self.time += self.dt
            while self._queue and self._queue[0][0] <= self.time + 1e-12:
                _, _, drone, kind, payload = heapq.heappop(self._queue)
                self._deliver(drone, kind, payload)
            if self.apps and self._step_count % self._app_divider == 0:
                self._run_apps()
            self.sim.step(self._actions())
            self._ground_contact()
            self._record()

    def _deliver(self, drone: int, kind: str, payload: tuple) -> None:
        """Apply one received packet to the firmware state of ``drone``."""
        firmware = self.firmware[drone]
        firmware.packets_received += 1
        if kind == "extpose":
            firmware.extposes += 1
            return
        if kind == "emergency_stop":
            self._lock(drone, "emergency stop")
            return
        if kind == "app":
            if drone in self.apps:
                self.apps[drone].receive(self.time, *payload)
            return
        if firmware.phase is FlightPhase.LOCKED:
            return  # locked until restart
        if kind == "arm":
            firmware.armed = bool(payload[0])
        elif kind in ("rate", "velocity"):
            if firmware.phase is FlightPhase.IDLE and not firmware.armed and self.config.requires_arming:
                return
            firmware.phase, firmware.setpoint_kind = FlightPhase.LOW_LEVEL, kind
            firmware.setpoint = np.asarray(payload, dtype=np.float64)
            firmware.last_setpoint = self.time
        elif kind == "notify_stop":
            if firmware.phase in (FlightPhase.LOW_LEVEL, FlightPhase.LEVEL_OUT):
                self._plan(drone, self._position(drone), None, 0.0)
        elif kind in ("takeoff", "go_to", "land"):
            if firmware.phase is FlightPhase.IDLE and (kind != "takeoff" or (
                    self.config.requires_arming and not firmware.armed)):
                return
            if firmware.phase in (FlightPhase.LOW_LEVEL, FlightPhase.LEVEL_OUT):
                # streamed setpoints outrank the high-level commander until notify_setpoint_stop
                firmware.log.append((self.time, f"{kind} ignored: low-level setpoints have priority"))
                return
            self._high_level(drone, kind, payload)
        elif kind == "stop":
            firmware.phase, firmware.plan = FlightPhase.IDLE, None
            firmware.log.append((self.time, "motors stopped by high-level stop"))

    def _run_apps(self) -> None:
        """One period of every onboard app: its decision becomes a setpoint or a high-level plan."""
        state = self.sim.state.to_numpy()
        rows = np.concatenate([state.pos, state.quat, state.vel, state.omega], axis=1)
        for drone, app in self.apps.items():
            firmware = self.firmware[drone]
            if firmware.phase in (FlightPhase.LOCKED, FlightPhase.IDLE):
                continue
            decision = app.tick(self.time, rows[drone], self.battery_voltage(drone))
            if decision.reason:
                firmware.log.append((self.time, decision.reason))
            if decision.kind == "rate":
                firmware.phase, firmware.setpoint_kind = FlightPhase.LOW_LEVEL, "rate"
                firmware.setpoint, firmware.last_setpoint = decision.setpoint, self.time
            elif decision.kind == "release":
                self._plan(drone, self._position(drone), None, 0.0)
            elif decision.kind == "hold":
                self._plan(drone, decision.target, None, app.config.hold_duration)
            elif decision.kind == "land":
                here = self._position(drone)
                self._plan(drone, np.array([here[0], here[1], 0.0]), None, app.config.land_duration, True)
            elif decision.kind == "stop":
                self._lock(drone, "onboard app: motors off")

    def _position(self, drone: int) -> np.ndarray:
        """Current true position of ``drone``."""
        return np.array(self.sim.state.pos[drone], dtype=np.float64)

    def _plan(self, drone: int, goal: np.ndarray, yaw: float | None, duration: float,
              landing: bool = False) -> None:
        """Start a high-level trajectory to ``goal``."""
        firmware = self.firmware[drone]
        if yaw is None:
            yaw = yaw_of(np.asarray(self.sim.state.quat[drone], dtype=np.float64))
        if firmware.phase is not FlightPhase.HIGH_LEVEL:
            mask = np.zeros(len(self.names), dtype=bool)
            mask[drone] = True
            self.cascade.reset(mask)
        firmware.plan = MinimumJerkPlan(self._position(drone), np.asarray(goal, dtype=np.float64), float(yaw),
                              self.time, max(float(duration), 1e-3), landing)
        firmware.phase = FlightPhase.HIGH_LEVEL

    def _high_level(self, drone: int, kind: str, payload: tuple) -> None:
        """Takeoff, go_to or land."""
        here = self._position(drone)
        if kind == "takeoff":
            height, duration = payload
            self._plan(drone, np.array([here[0], here[1], height]), None, duration)
        elif kind == "go_to":
            position, yaw, duration = payload
            self._plan(drone, np.asarray(position, dtype=np.float64), yaw, duration)
        else:
            height, duration = payload
            self._plan(drone, np.array([here[0], here[1], height]), None, duration, landing=True)

    def _lock(self, drone: int, reason: str) -> None:
        """Motors off until restart."""
        firmware = self.firmware[drone]
        firmware.phase, firmware.plan = FlightPhase.LOCKED, None
        firmware.log.append((self.time, f"locked: {reason}"))

    def _actions(self) -> np.ndarray:
        """Normalized actions (N, 4) of every drone for the next physics step."""
        count = len(self.names)
        for drone in range(count):
            self._watchdog(drone)
        phases = [firmware.phase for firmware in self.firmware]
        onboard = np.array([(phase is FlightPhase.HIGH_LEVEL and firmware.plan is not None) or (
            phase is FlightPhase.LOW_LEVEL and firmware.setpoint_kind == "velocity")
            for phase, firmware in zip(phases, self.firmware, strict=True)])
        self._step_count += 1
        entered = onboard & ~self._onboard
        if onboard.any() and (self._step_count % self._position_divider == 0 or entered.any()):
            self._onboard_actions[onboard] = self._position_controller(np.flatnonzero(onboard))
        self._onboard = onboard
        actions = np.zeros((count, 4), dtype=np.float32)
        actions[:, 3] = -1.0  # motors off unless something commands them
        actions[onboard] = self._onboard_actions[onboard]
        rotation = None
        for drone, firmware in enumerate(self.firmware):
            if firmware.phase is FlightPhase.LOW_LEVEL and firmware.setpoint_kind == "rate":
                omega, thrust = firmware.setpoint[:3], firmware.setpoint[3]
                actions[drone] = command_to_action(omega[None], np.array([thrust]), self.params)[0]
            elif firmware.phase is FlightPhase.LEVEL_OUT:
                if rotation is None:
                    rotation = rotation_from_quaternion(np.asarray(self.sim.state.quat, dtype=np.float32))
                actions[drone] = self._level_out(rotation[drone], firmware)
            self._drain_battery(firmware, actions[drone])
        return actions

    def _position_controller(self, drones: np.ndarray) -> np.ndarray:
        """The onboard position/velocity controller (cascade at 100 Hz) for ``drones``, vectorized."""
        state = self.sim.state
        rotation = rotation_from_quaternion(np.asarray(state.quat, dtype=np.float32)[drones])
        position = np.asarray(state.pos, dtype=np.float32)[drones]
        velocity = np.asarray(state.vel, dtype=np.float32)[drones]
        reference = position.copy()
        feed_forward = np.zeros_like(position)
        yaw = np.zeros(len(drones), dtype=np.float32)
        velocity_mode = np.zeros(len(drones), dtype=bool)
        for row, drone in enumerate(drones):
            firmware = self.firmware[drone]
            if firmware.phase is FlightPhase.HIGH_LEVEL:
                target, speed = firmware.plan.reference(self.time)
                reference[row], feed_forward[row], yaw[row] = target, speed, firmware.plan.yaw
            else:
                velocity_mode[row], feed_forward[row] = True, firmware.setpoint[:3]
                yaw[row] = math.atan2(rotation[row, 1, 0], rotation[row, 0, 0])
        # velocity mode: zero position gain through a reference on the current position
        actions = self.cascade.position_action(rotation, position, velocity, reference, feed_forward,
                                               yaw_ref=yaw, index=drones)
        for row, drone in enumerate(drones):
            if velocity_mode[row]:
                actions[row, 2] = self.firmware[drone].setpoint[3] / self.params.omega_max_z
        return actions

    def _watchdog(self, drone: int) -> None:
        """The supervisor's setpoint watchdog (low-level streaming only) and the end of a landing."""
        firmware = self.firmware[drone]
        plan = firmware.plan
        if plan is not None and plan.landing and self.time >= plan.t0 + plan.duration and \
                float(self.sim.state.pos[drone, 2]) < plan.goal[2] + 0.03:
            firmware.phase, firmware.plan = FlightPhase.IDLE, None
            firmware.log.append((self.time, "landed: motors off"))
            return
        if firmware.phase not in (FlightPhase.LOW_LEVEL, FlightPhase.LEVEL_OUT):
            return
        silence = self.time - firmware.last_setpoint
        if silence > self.config.motors_off_after:
            self._lock(drone, f"watchdog: no setpoint for {silence:.2f} s")
        elif silence > self.config.level_out_after and firmware.phase is FlightPhase.LOW_LEVEL:
            firmware.phase = FlightPhase.LEVEL_OUT
            firmware.log.append((self.time, f"watchdog: level out after {silence:.2f} s without setpoint"))

    def _level_out(self, rotation: np.ndarray, firmware: FirmwareState) -> np.ndarray:
        """Roll and pitch back to level, yaw rate zero, last thrust kept."""
        axis = rotation[:, 2]
        tilt_world = np.cross(axis, np.array([0.0, 0.0, 1.0]))
        body = rotation.T @ tilt_world
        omega = np.array([self.config.level_out_gain * body[0], self.config.level_out_gain * body[1], 0.0])
        thrust = firmware.setpoint[3] if firmware.setpoint_kind == "rate" else self.params.mass * 9.81
        return command_to_action(omega[None], np.array([thrust]), self.params)[0]

    def _drain_battery(self, firmware: FirmwareState, action: np.ndarray) -> None:
        """Integrate the hover-equivalent thrust time."""
        thrust = (float(action[3]) + 1.0) * 0.5 * self.params.thrust_max
        firmware.energy += thrust / (self.params.mass * 9.81) * self.dt
        firmware.battery_offset = self.config.battery_sag * thrust / self.params.thrust_max

    def _ground_contact(self) -> None:
        """Stop drones at the floor z = 0; a hard touch-down is a crash."""
        state = self.sim.state
        below = np.asarray(state.pos[:, 2]) < 0.0
        if not below.any():
            return
        grounded = self.sim.state.to_numpy()[below]
        for row, drone in enumerate(np.flatnonzero(below)):
            speed = float(np.linalg.norm(grounded.vel[row]))
            firmware = self.firmware[drone]
            if speed > self.config.crash_speed and not firmware.crashed:
                firmware.crashed = True
                firmware.log.append((self.time, f"crash: hit the floor at {speed:.2f} m/s"))
            yaw = yaw_of(grounded.quat[row].astype(np.float64))
            grounded.quat[row] = quat_exp(np.array([0.0, 0.0, yaw])).astype(np.float32)
        grounded.pos[:, 2] = 0.0
        grounded.vel[:] = 0.0
        grounded.omega[:] = 0.0
        self.sim.reset(below, grounded)

    def battery_voltage(self, drone: int) -> float:
        """Battery voltage of ``drone`` [V]."""
        firmware = self.firmware[drone]
        if firmware.battery_override is not None:
            return float(firmware.battery_override)
        drained = self.config.battery_drain * firmware.energy
        return self.config.battery_full - drained - firmware.battery_offset
