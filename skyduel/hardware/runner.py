"""``TrialRunner``: one pursuit-evasion engagement between two Crazyflies, as in the paper's hardware trials.

A trial (section "Real-hardware deployment"): both drones take off on the onboard cascaded controller
(high-level commander) and hover at the game's evaluation spawn positions; then the two policies act at
50 Hz for the 10 s engagement on the motion-capture estimate; capture, escape and out-of-bounds follow the
game's own rules (``classify_outcome``); both drones hover and land. Safety runs at every control tick
(``skyduel.hardware.safety``). Motion capture is read, fused and forwarded to the onboard estimator at
``mocap_hz`` (100 Hz); control, safety and logging run every ``mocap_hz / policy_hz`` ticks. The runner
only ever waits through its ``Clock``, so simulated trials run faster than real time.

With ``onboard=True`` (``skyduel fly --onboard``) the drones fly the exported C policy themselves (the
skyduel firmware app): during the engagement the runner sends each drone its opponent's estimated position
and velocity on the app channel (``send_opponent_state``, engage flag set) instead of setpoints, and clears
the flag before it lands them; the app's own safety rules are in ``skyduel.hardware.sim_onboard``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from skyduel.dynamics import QuadrotorParams, action_to_command
from skyduel.game import GameConfig, Outcome, observe, sample_spawn
from skyduel.hardware.clock import Clock
from skyduel.hardware.estimation import DroneEstimator, EstimatorConfig, estimates_to_state
from skyduel.hardware.link import CrazyflieLink, FlightPhase
from skyduel.hardware.mocap import PoseSample, PoseSource
from skyduel.hardware.rotations import yaw_of
from skyduel.hardware.safety import SafetyAction, SafetyConfig, SafetyEvent, SafetyMonitor
from skyduel.hardware.trial import (
    ABORTED,
    REFUSED,
    TrialConfig,
    TrialResult,
    classify_outcome,
)
from skyduel.hardware.trial_log import TrialLog
from skyduel.policy import ROLES, Policy

__all__ = ["ABORTED", "REFUSED", "TrialConfig", "TrialResult", "TrialRunner", "classify_outcome"]

LAND_ATTEMPTS = 5
"""How often ``land`` and ``stop_motors`` are sent at most (packets can be lost)."""
LANDED_HEIGHT = 0.1
"""A drone whose estimated height is below this [m] has landed."""
_ROLES = tuple(str(role) for role in ROLES)


class _AbortError(Exception):
    """Internal: a safety event ends the current phase."""

    def __init__(self, events: list[SafetyEvent]) -> None:
        super().__init__("; ".join(f"{event.drone}: {event.kind}" for event in events))
        self.events = events


class TrialRunner:
    """Flies trials with two links (``{"pursuer": link, "evader": link}``) and one pose source."""

    def __init__(self, links: Mapping[str, CrazyflieLink], poses: PoseSource, clock: Clock, *,
                 bodies: Mapping[str, str] | None = None, game: GameConfig | None = None,
                 config: TrialConfig | None = None, safety: SafetyConfig | None = None,
                 estimator: EstimatorConfig | None = None, params: QuadrotorParams | None = None,
                 onboard: bool = False) -> None:
        """``bodies`` maps each role to its rigid-body name in ``poses`` (default: the link names)."""
        if set(links) != set(_ROLES):
            raise ValueError(f"links must have exactly the keys {_ROLES}, got {sorted(links)}")
        self.links = {role: links[role] for role in _ROLES}
        self.bodies = dict(bodies) if bodies is not None else {role: self.links[role].name for role in _ROLES}
        self.poses = poses
        self.clock = clock
        self.game = game or GameConfig()
        self.config = config or TrialConfig()
        if self.config.mocap_hz % self.game.policy_hz:
            raise ValueError(f"mocap_hz ({self.config.mocap_hz}) must be a multiple of the policy rate "
                             f"({self.game.policy_hz})")
        self.safety = SafetyMonitor(safety or SafetyConfig(arena_low=self.game.arena_low,
                                                           arena_high=self.game.arena_high))
        self.params = params or QuadrotorParams.crazyflie_brushless()
        self._estimator_config = estimator or EstimatorConfig()
        self._role_of_body = {body: role for role, body in self.bodies.items()}
        self.estimators: dict[str, DroneEstimator] = {}
        self.log = TrialLog()
        self._stopped: set[str] = set()
        self._lost: set[str] = set()
        self._latest: dict[str, PoseSample] = {}
        self._tick = 0
        self._steps = 0
        self.onboard = bool(onboard)

    # ----------------------------------------------------------------------------- public
    def run_trial(self, pursuer: Policy, evader: Policy, index: int = 0,
                  rng: np.random.Generator | None = None) -> TrialResult:
        """Fly one trial; Ctrl-C lands both drones, logs ``interrupted`` and re-raises."""
        rng = rng if rng is not None else np.random.default_rng(index)
        self._begin(index, pursuer, evader)
        outcome, steps, start_states, events, policy_seed = REFUSED, 0, None, [], None
        try:
            events = self._preflight()
            if any(event.action >= SafetyAction.REFUSE for event in events):
                return self._result(index, REFUSED, 0, events, None)
            spawn = sample_spawn(1, self.game, rng, "evaluation")
            policy_seed = int(rng.integers(2**32))
            self._launch(spawn)
            start_states = self._estimated_states()
            outcome, steps = self._engage(pursuer, evader, np.random.default_rng(policy_seed))
            self._land("land")
        except _AbortError as abort:
            events = abort.events
            outcome, steps = (ABORTED, self._steps) if outcome == REFUSED else (outcome, steps)
            self._safe_end(abort.events)
        except KeyboardInterrupt:
            event = SafetyEvent("interrupted", "both", SafetyAction.ABORT, "Ctrl-C: both drones land")
            self.log.event(self.clock.now(), event)
            self._safe_end([event])
            self.log.finish(ABORTED)
            raise
        result = self._result(index, outcome, steps, events, start_states)
        result.policy_seed = policy_seed
        return result

    # ----------------------------------------------------------------------------- phases
    def _begin(self, index: int, pursuer: Policy, evader: Policy) -> None:
        """Reset per-trial state."""
        self.estimators = {role: DroneEstimator(self.bodies[role], self._estimator_config,
                                                self.params.hover_rotor_speed) for role in _ROLES}
        self._stopped, self._lost, self._latest, self._steps, self._tick = set(), set(), {}, 0, 0
        self.log = TrialLog(trial=index, pursuer=getattr(pursuer, "name", "pursuer"),
                            evader=getattr(evader, "name", "evader"), start=self.clock.now())
        self.poses.read()  # discard frames from before the trial

    def _preflight(self) -> list[SafetyEvent]:
        """Wait for tracking, check link and battery; events with REFUSE mean nothing flies."""
        deadline = self.clock.now() + self.config.preflight_timeout
        while self.clock.now() < deadline and not all(e.initialized for e in self.estimators.values()):
            self._sleep_ticks(1)
            self._fuse()
        events: list[SafetyEvent] = []
        for role in _ROLES:
            telemetry = self.links[role].telemetry()
            events += self.safety.check_link(role, telemetry)
            events += self.safety.check_battery(role, telemetry, before_trial=True)
            if not self.estimators[role].initialized:
                events.append(SafetyEvent("tracking_lost", role, SafetyAction.REFUSE,
                                          f"rigid body {self.bodies[role]!r} not seen by motion capture"))
        events = [dataclasses.replace(e, action=max(e.action, SafetyAction.REFUSE)) for e in events]
        for event in events:
            self.log.event(self.clock.now(), event)
        self._record("preflight")
        return events

    def _launch(self, spawn: Mapping[str, Any]) -> None:
        """Arm, take off to the spawn height, fly to the spawn position and settle."""
        for role in _ROLES:
            link = self.links[role]
            link.arm(True)
            if getattr(link, "rate_mode", None) == "legacy_rpyt":
                link.unlock_thrust()
        self._sleep_ticks(2)
        for role in _ROLES:
            self.links[role].takeoff(float(spawn[role].pos[0, 2]), self.config.takeoff_duration)
        self._hold("takeoff", self.config.takeoff_duration + 0.3)
        for role in _ROLES:
            target = tuple(float(v) for v in spawn[role].pos[0])
            self.links[role].go_to(target, yaw_of(spawn[role].quat[0].astype(np.float64)),
                                   self.config.goto_duration)
        self._hold("hover", self.config.goto_duration + self.config.settle_duration)

    def _engage(self, pursuer: Policy, evader: Policy, rng: np.random.Generator) -> tuple[str, int]:
        """Run the policies at the policy rate until the game ends (reset from ``rng``, pursuer first)."""
        policies = {"pursuer": pursuer, "evader": evader}
        for policy in policies.values():
            policy.reset(None, rng)
        steps = 0
        while True:
            state = self._estimated_states()
            outcome = classify_outcome(state["pursuer"].pos[0], state["evader"].pos[0], steps, self.game)
            if outcome is not Outcome.RUNNING:
                self._record("engage", steps=steps, outcome=outcome)
                return outcome.name, steps
            if self.onboard:
                self._send_opponent_states(state, engage=True, sequence=steps)
                self._record("engage", steps=steps, outcome=outcome)
                steps += 1
                self._steps = steps
                self._control_period(airborne=True)
                continue
            commands = {}
            for role, opponent in (("pursuer", "evader"), ("evader", "pursuer")):
                obs = np.asarray(observe(state[role], state[opponent]), dtype=np.float32)
                action = np.asarray(policies[role].act(obs), dtype=np.float32).reshape(1, 4)
                omega, thrust = action_to_command(action, self.params)
                self.links[role].send_rate_thrust(float(omega[0, 0]), float(omega[0, 1]), float(omega[0, 2]),
                                                  float(thrust[0]))
                commands[role] = (action[0], np.append(omega[0], thrust[0]))
                self.estimators[role].set_command(omega[0], float(thrust[0]), self.params.mass)
            self._record("engage", steps=steps, outcome=outcome, commands=commands)
            steps += 1
            self._steps = steps
            self._control_period(airborne=True)

    def _land(self, phase: str, roles: tuple[str, ...] | None = None) -> None:
        """Hover in place, then land and stop the motors of ``roles`` (default: every drone still flying).

        Radio packets can be lost, so the landing is closed-loop: ``land`` is sent again (up to
        ``LAND_ATTEMPTS`` times) while motion capture still sees a drone above ``LANDED_HEIGHT``, and
        ``stop_motors`` again while the link still reports the drone under a commander.
        """
        for estimator in self.estimators.values():
            estimator.set_command(None)  # the onboard controller flies now: commands unknown
        roles = tuple(r for r in (roles or _ROLES) if r not in self._stopped and r not in self._lost)
        if self.onboard:
            self._release_onboard(roles)
        for role in roles:
            target = self._hold_point(role)
            self.links[role].go_to(target, self._yaw(role), self.config.hold_duration)
        self._hold(phase, self.config.hold_duration, landing=True)
        pending = list(roles)
        for _ in range(LAND_ATTEMPTS):
            for role in pending:
                self.links[role].land(0.0, self.config.land_duration)
            self._hold(phase, self.config.land_duration + 0.5, landing=True)
            pending = [role for role in pending if role not in self._stopped and role not in self._lost
                       and self._airborne(role)]
            if not pending:
                break
        for role in roles:
            self._stop_motors(role)

    def _send_opponent_states(self, state: Mapping[str, Any], engage: bool, sequence: int,
                              roles: tuple[str, ...] = _ROLES) -> None:
        """App channel: each drone in ``roles`` gets its opponent's estimated position and velocity."""
        for role in roles:
            opponent = state["evader" if role == "pursuer" else "pursuer"]
            self.links[role].send_opponent_state(tuple(opponent.pos[0]), tuple(opponent.vel[0]), engage,
                                                 sequence)

    def _release_onboard(self, roles: tuple[str, ...]) -> None:
        """Clear the engage flag for three policy periods (packets can be lost; a silent app lands itself)."""
        for _ in range(3):
            self._send_opponent_states(self._estimated_states(), engage=False, sequence=0, roles=roles)
            self._control_period(airborne=True, landing=True)

    def _airborne(self, role: str) -> bool:
        """True while motion capture (the estimate) puts ``role`` above ``LANDED_HEIGHT``."""
        height = float(self._estimated_states()[role].pos[0, 2])
        return not np.isfinite(height) or height > LANDED_HEIGHT

    def _stop_motors(self, role: str) -> None:
        """Send the high-level stop until the link reports the motors idle (or locked)."""
        stop = getattr(self.links[role], "stop_motors", None)
        if stop is None:
            return
        for _ in range(LAND_ATTEMPTS):
            stop()
            self._sleep_ticks(2)
            if self.links[role].telemetry().phase in (FlightPhase.IDLE, FlightPhase.LOCKED):
                return

    def _safe_end(self, events: list[SafetyEvent]) -> None:
        """Apply emergency stops, then hover and land whatever still flies."""
        for event in events:
            if event.action is SafetyAction.EMERGENCY_STOP and event.drone in self.links:
                self._emergency_stop(event.drone)
            if event.kind == "link_lost":
                self._lost.add(event.drone)
        for _ in range(len(_ROLES) + 1):
            try:
                self._land("abort")
                return
            except _AbortError as again:  # worse while landing: stop those drones, keep landing the rest
                for event in again.events:
                    if event.drone in self.links:
                        self._emergency_stop(event.drone)
                    else:  # an event about both drones
                        for role in _ROLES:
                            self._emergency_stop(role)
        for role in _ROLES:  # still aborting after every drone had its turn: cut whatever still flies
            self._emergency_stop(role)

    def _emergency_stop(self, role: str) -> None:
        """Cut the motors of ``role``."""
        if role in self._stopped:
            return
        self.links[role].emergency_stop()
        self._stopped.add(role)
        self.log.event(self.clock.now(), SafetyEvent("emergency_stop", role, SafetyAction.EMERGENCY_STOP,
                                                     "motors cut"))

    # ----------------------------------------------------------------------------- ticking
    def _sleep_ticks(self, ticks: int) -> None:
        """Advance ``ticks`` motion-capture periods on the clock grid."""
        period = 1.0 / self.config.mocap_hz
        for _ in range(ticks):
            self._tick += 1
            self.clock.sleep_until(self.log.start + self._tick * period)

    def _control_period(self, airborne: bool, landing: bool = False) -> None:
        """Wait one policy period while fusing and forwarding frames, then run the safety checks."""
        for _ in range(self.config.mocap_hz // self.game.policy_hz):
            self._sleep_ticks(1)
            self._fuse()
        self._check_safety(airborne, landing)

    def _hold(self, phase: str, seconds: float, landing: bool = False) -> None:
        """Tick through a high-level phase for ``seconds``, logging and checking safety."""
        end = self.clock.now() + seconds
        while self.clock.now() < end - 1e-9:
            self._control_period(airborne=not landing, landing=landing)
            self._record(phase)

    def _fuse(self) -> None:
        """Read new frames, update the estimators, forward each pose to its drone's onboard estimator."""
        for sample in self.poses.read():
            role = self._role_of_body.get(sample.name)
            if role is None:
                continue
            self.estimators[role].update(sample)
            self._latest[role] = sample
            if role not in self._lost and role not in self._stopped:
                self.links[role].send_extpose(tuple(sample.position), tuple(sample.quaternion))

    def _check_safety(self, airborne: bool, landing: bool) -> None:
        """Raise ``_AbortError`` for events that need action (while landing: only emergency stops)."""
        now, events = self.clock.now(), []
        for role in _ROLES:
            if role in self._stopped or role in self._lost:
                continue
            telemetry = self.links[role].telemetry()
            estimator = self.estimators[role]
            events += self.safety.check_link(role, telemetry)
            events += self.safety.check_tracking(role, estimator.age(now))
            if estimator.initialized:
                estimate = estimator.estimate(now)
                events += self.safety.check_geofence(role, estimate["pos"], estimate["vel"], airborne)
            if not landing:
                events += self.safety.check_battery(role, telemetry, before_trial=False)
        if landing:
            events = [e for e in events if e.action is SafetyAction.EMERGENCY_STOP]
        events = [e for e in events if e.action >= SafetyAction.ABORT]
        if events:
            for event in events:
                self.log.event(now, event)
            raise _AbortError(events)

    # ----------------------------------------------------------------------------- state and logs
    def _estimated_states(self) -> dict[str, Any]:
        """Estimated ``QuadrotorState`` (1 row) per role at the current time."""
        now = self.clock.now()
        return {role: estimates_to_state([self.estimators[role].estimate(now)], self.params.hover_rotor_speed)
                for role in _ROLES}

    def _yaw(self, role: str) -> float:
        """Current estimated yaw of ``role`` (0 without tracking)."""
        estimator = self.estimators[role]
        return yaw_of(estimator.estimate(self.clock.now())["quat"]) if estimator.initialized else 0.0

    def _hold_point(self, role: str) -> tuple[float, float, float]:
        """Where ``role`` hovers before landing: a short braking distance ahead, inside the arena."""
        estimator = self.estimators[role]
        if not estimator.initialized:
            return (0.0, 0.0, 0.5)
        estimate = estimator.estimate(self.clock.now())
        speed = float(np.linalg.norm(estimate["vel"]))
        velocity = estimate["vel"] * min(1.0, self.config.max_hold_speed / max(speed, 1e-9))
        target = estimate["pos"] + 0.25 * velocity
        low = np.asarray(self.game.arena_low) + np.array([0.2, 0.2, 0.3])
        high = np.asarray(self.game.arena_high) - 0.2
        return tuple(float(v) for v in np.clip(target, low, high))

    def _record(self, phase: str, steps: int | None = None, outcome: Outcome | None = None,
                commands: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None) -> None:
        """Append one log row."""
        now = self.clock.now()
        estimates = {role: self.estimators[role].estimate(now) if self.estimators[role].initialized else None
                     for role in _ROLES}
        telemetry = {role: self.links[role].telemetry() for role in _ROLES}
        self.log.row(now, phase, steps, outcome, estimates, self._latest, commands or {}, telemetry)

    def _result(self, index: int, outcome: str, steps: int, events: list[SafetyEvent],
                start_states: dict[str, Any] | None) -> TrialResult:
        """Freeze the log of the trial."""
        frame = self.log.finish(outcome)
        return TrialResult(index, outcome, steps, events, frame, start_states)
