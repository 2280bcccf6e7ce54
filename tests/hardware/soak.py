"""A soak of the simulated hardware path: many trials, each with random radio and sensing faults.

Every trial draws a radio latency (0-100 ms), a packet-loss probability (0-30%) and motion-capture
latency, then one discrete fault (or none): a tracking drop-out (short, bridged, or long), battery sag in
flight, a geofence breach (a policy flying at the wall), a lost link, or Ctrl-C at a random time. After the
trial (and 3 s for a stopped drone to fall) it checks the documented safe state: both drones on the floor
with the motors idle (landed) or locked (emergency stop, watchdog), a trial log that ends in the trial's
outcome, and for an abort or refusal the safety event that caused it in the log.

The link is cut only while setpoints stream (the engagement): the firmware's watchdog guards streamed
setpoints only, so a drone whose link is lost under the high-level commander (take-off, hover, landing)
keeps hovering, on the simulated firmware as on a real Crazyflie; the runner cannot reach it. When a game
ends within the cut's delay (0-100 ms after streaming began) that happens in the soak too: such a trial is
counted as ``hover_after_link_loss`` (the documented limitation), not as a safe end.
"""

from __future__ import annotations

import collections
import dataclasses

import numpy as np

from skyduel.game import GameConfig, Outcome
from skyduel.hardware.link import FlightPhase
from skyduel.hardware.runner import ABORTED, REFUSED, TrialConfig
from skyduel.hardware.session import MocapNoise, simulated_session
from skyduel.hardware.sim_link import FirmwareConfig
from tests.hardware.conftest import VelocityPolicy

FAULTS = ("none", "tracking_short", "tracking_long", "battery_sag", "geofence", "link_lost", "ctrl_c")
OUTCOMES = {outcome.name for outcome in Outcome if outcome is not Outcome.RUNNING} | {ABORTED, REFUSED}
# Short phases and a 4 s game keep a trial near one simulated second of take-off and a few of play.
SOAK_TRIAL = TrialConfig(takeoff_duration=1.0, goto_duration=0.8, settle_duration=0.4, hold_duration=0.3,
                         land_duration=1.2)
SOAK_GAME = GameConfig(horizon_s=4.0)


@dataclasses.dataclass
class SoakTrial:
    """What one soak trial drew and how it ended."""

    index: int
    fault: str
    latency: float
    packet_loss: float
    outcome: str
    safe: bool
    problem: str = ""
    limitation: bool = False  # the lost-link drone hovers under the high-level commander (see above)


def _fault_hook(session, fault: str, rng: np.random.Generator, engage_at: float):
    """Arm ``fault`` on ``session``; return the evader policy (a geofence breach flies it at the wall)."""
    when = engage_at + rng.uniform(0.0, SOAK_GAME.horizon_s)
    drone = str(rng.choice(["cf1", "cf2"]))
    if fault == "tracking_short":
        session.poses.blackout(drone, when, when + rng.uniform(0.02, 0.1))
    elif fault == "tracking_long":
        session.poses.blackout(drone, when, when + 100.0)
    elif fault == "battery_sag":
        voltage = rng.uniform(2.9, 3.3)
        session.clock.on_advance(
            lambda now: session.fleet.set_battery(drone, voltage) if now >= when else None)
    elif fault == "link_lost":  # while streaming: the firmware's setpoint watchdog is what stops the drone
        index = session.fleet.names.index(drone)
        delay = rng.uniform(0.0, 0.1)
        cut: list[float] = []

        def cut_while_streaming(now: float) -> None:
            if not cut and session.fleet.firmware[index].phase is FlightPhase.LOW_LEVEL:
                cut.append(now + delay)
                session.fleet.cut_link(drone, now + delay)

        session.clock.on_advance(cut_while_streaming)
    elif fault == "ctrl_c":
        fired: list[float] = []
        moment = rng.uniform(0.0, engage_at + SOAK_GAME.horizon_s)  # any phase, take-off included

        def interrupt(now: float) -> None:
            if now >= moment and not fired:
                fired.append(now)
                raise KeyboardInterrupt

        session.clock.on_advance(interrupt)
    speed = (float(rng.choice([-1.0, 1.0])) * rng.uniform(2.0, 3.5), 0.0, 0.0)
    return VelocityPolicy("evader", speed if fault == "geofence" else (0.0, 0.0, 0.0))


def _check_safe(session, events: list[str], outcome: str, log) -> str:
    """Return "" when the trial ended in its documented safe state, else what is wrong."""
    if outcome not in OUTCOMES:
        return f"unknown outcome {outcome!r}"
    if log is None or len(log) == 0 or log["trial_outcome"].iloc[-1] != outcome:
        return "no trial log ending in the outcome"
    session.clock.sleep(3.0)  # a stopped drone falls to the floor
    state = session.fleet.true_state()
    for index, firmware in enumerate(session.fleet.firmware):
        if firmware.phase not in (FlightPhase.IDLE, FlightPhase.LOCKED):
            return f"drone {index} still {firmware.phase.value}"
        if float(state.pos[index, 2]) > 0.05:
            return f"drone {index} at z = {float(state.pos[index, 2]):.2f} m"
    if outcome in (ABORTED, REFUSED) and not events:
        return "aborted or refused without a safety event in the log"
    return ""


def soak_trial(index: int, seed: int) -> SoakTrial:
    """Fly soak trial ``index`` (its faults drawn from ``seed`` and ``index``) and check its end state."""
    rng = np.random.default_rng([seed, index])
    fault = FAULTS[index % len(FAULTS)]  # every fault equally often, in a fixed rotation
    latency, loss = float(rng.uniform(0.0, 0.1)), float(rng.uniform(0.0, 0.3))
    mocap = MocapNoise(latency=float(rng.uniform(0.0, 0.02)), drop_probability=float(rng.uniform(0.0, 0.1)))
    session = simulated_session(SOAK_GAME, seed=int(rng.integers(2**31)), trial=SOAK_TRIAL, mocap=mocap,
                                firmware=FirmwareConfig(latency=latency, packet_loss=loss))
    # TrialRunner._launch: two arming ticks, take-off (+0.3 s), go-to and settle, then the engagement
    engage_at = (0.02 + SOAK_TRIAL.takeoff_duration + 0.3 + SOAK_TRIAL.goto_duration
                 + SOAK_TRIAL.settle_duration)
    evader = _fault_hook(session, fault, rng, engage_at)
    pursuer = VelocityPolicy("pursuer")
    try:
        result = session.runner.run_trial(pursuer, evader, index, rng)
        outcome, log = result.outcome, result.log
    except KeyboardInterrupt:
        if fault != "ctrl_c":
            raise
        log = session.runner.log.finish(ABORTED)
        outcome = ABORTED
    except Exception as error:  # the runner must never fail a trial: count it as unsafe, with the reason
        return SoakTrial(index, fault, latency, loss, "EXCEPTION", False, f"{type(error).__name__}: {error}")
    events = [text for text in log["event"] if text] if log is not None and "event" in log else []
    problem = _check_safe(session, events, outcome, log)
    limitation = (fault == "link_lost" and problem.endswith("still high_level")
                  and session.fleet.clock.now() >= min(f.link_cut_at for f in session.fleet.firmware))
    return SoakTrial(index, fault, latency, loss, outcome, not problem, problem, limitation)


def soak(trials: int, seed: int = 0) -> list[SoakTrial]:
    """Run ``trials`` soak trials."""
    return [soak_trial(index, seed) for index in range(trials)]


def counts_by_fault(results: list[SoakTrial]) -> dict[str, collections.Counter]:
    """Outcome counts per fault kind (plus ``unsafe``)."""
    table: dict[str, collections.Counter] = {fault: collections.Counter() for fault in FAULTS}
    for trial in results:
        table[trial.fault][trial.outcome] += 1
        if trial.limitation:
            table[trial.fault]["hover_after_link_loss"] += 1
        elif not trial.safe:
            table[trial.fault]["unsafe"] += 1
    return table
