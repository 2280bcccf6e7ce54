"""What a hardware trial is, apart from flying it: its timing settings, its result and the game's outcome rule
applied to motion-capture estimates (``skyduel.hardware.runner.TrialRunner`` flies it)."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from skyduel.config import Checked, positive
from skyduel.game import GameConfig, Outcome
from skyduel.hardware.safety import SafetyEvent

__all__ = ["ABORTED", "REFUSED", "TrialConfig", "TrialResult", "classify_outcome"]

ABORTED = "ABORTED"  # a safety action ended the trial before the game did
REFUSED = "REFUSED"  # a pre-flight check failed: nothing flew


@dataclasses.dataclass(frozen=True)
class TrialConfig(Checked):
    """Timing of a trial around the engagement (the engagement itself follows ``GameConfig``)."""

    config_label: ClassVar[str] = "TrialConfig."

    takeoff_duration: float = positive(2.5)
    """High-level takeoff to the spawn height [s]."""
    goto_duration: float = positive(2.5)
    """High-level move to the spawn position [s]."""
    settle_duration: float = positive(1.5)
    """Hover at the spawn before engaging [s]."""
    hold_duration: float = positive(1.0)
    """Hover in place after the engagement or an abort, before landing [s]."""
    land_duration: float = positive(2.5)
    """High-level landing [s]."""
    mocap_hz: int = positive(100)
    """Motion-capture rate: frames are read and forwarded to the onboard estimator this often [Hz]."""
    preflight_timeout: float = positive(1.0)
    """Longest wait for the first motion-capture frame of each drone [s]."""
    max_hold_speed: float = positive(3.0)
    """Cap on |velocity| used to place the post-engagement hover point [m/s]."""



@dataclasses.dataclass
class TrialResult:
    """What one trial produced."""

    index: int
    outcome: str  # an Outcome name, ABORTED or REFUSED
    steps: int  # policy steps of the engagement
    events: list[SafetyEvent]
    log: pd.DataFrame
    start_states: dict[str, Any] | None  # estimated QuadrotorState per role when the engagement began
    policy_seed: int | None = None  # seed of the generator given to both policies' reset (pursuer first)

    @property
    def engagement_time(self) -> float:
        """Length of the engagement [s] (from the log)."""
        engaged = self.log[self.log["phase"] == "engage"]
        return float(engaged["time"].iloc[-1] - engaged["time"].iloc[0]) if len(engaged) else 0.0


def classify_outcome(pursuer_position: np.ndarray, evader_position: np.ndarray, steps: int,
                     config: GameConfig) -> Outcome:
    """The game's rule (``PursuitEvasionEnv``): capture > pursuer OOB > evader OOB > escape at the horizon."""
    low, high = np.asarray(config.arena_low), np.asarray(config.arena_high)
    distance = float(np.linalg.norm(np.asarray(evader_position) - np.asarray(pursuer_position)))
    if distance <= config.capture_radius:
        return Outcome.CAPTURE
    for position, outcome in ((pursuer_position, Outcome.PURSUER_OOB), (evader_position, Outcome.EVADER_OOB)):
        if not bool(np.all((position >= low) & (position <= high))):
            return outcome
    return Outcome.ESCAPE if steps >= config.horizon_steps else Outcome.RUNNING
