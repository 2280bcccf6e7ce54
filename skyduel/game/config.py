"""``GameConfig``: the pursuit-evasion game's settings, with the AMSPBH paper's values as defaults.

Sources: section "Pursuit-Evasion Game Formulation" (rewards, capture), section "Experimental Settings"
(spawns, reward coefficients) and Table I (arena, capture radius, horizon, rates) of the paper.

Arena coordinates (the paper gives only its size, 4 x 5 x 2 m): the world frame is centred on the floor,
z up, so the arena is x in [-2, 2], y in [-2.5, 2.5], z in [0, 2]. This is the frame in which the paper's
evaluation spawn (0, -1.5, 1) / (0, 1.5, 1) sits mid-height on the long (y) axis, 1 m from each end wall.
"""

from __future__ import annotations

import dataclasses
import math

from skyduel.config import Checked, bounded, non_negative, positive
from skyduel.errors import ConfigError

__all__ = ["EvaluationSpawn", "GameConfig", "TrainingSpawn"]


@dataclasses.dataclass(frozen=True)
class TrainingSpawn(Checked):
    """Randomized spawn used in training and in the PSRO win-rate evaluations ("Experimental Settings")."""

    roll_pitch_max_deg: float = bounded(5.0, 0, 90, high_open=True)
    """Roll and pitch are each uniform in [-x, x] degrees."""
    yaw_max_deg: float = bounded(180.0, 0, 180)
    """Yaw is uniform in [-x, x] degrees."""
    velocity_max: float = non_negative(0.1)
    """Each world-frame velocity component is uniform in [-x, x] m/s."""
    min_separation: float = non_negative(0.5)
    """Smallest distance between the two drones at spawn [m]."""
    wall_clearance: float = non_negative(0.5)
    """Smallest distance from each drone to every arena boundary (walls, floor, ceiling) at spawn [m]."""
    max_attempts: int = bounded(100, 1)
    """Rejection-sampling rounds before giving up (each round redraws only the rejected games)."""


@dataclasses.dataclass(frozen=True)
class EvaluationSpawn(Checked):
    """Fixed spawn of the final evaluation ("Experimental Settings"): level, at rest, jittered positions."""

    pursuer_position: tuple[float, float, float] = bounded((0.0, -1.5, 1.0))
    """Nominal pursuer position [m] (world frame, see the module docstring)."""
    evader_position: tuple[float, float, float] = bounded((0.0, 1.5, 1.0))
    """Nominal evader position [m]."""
    position_radius: float = non_negative(0.1)
    """Each drone is placed uniformly inside a ball of this radius around its nominal position [m]."""


@dataclasses.dataclass(frozen=True)
class GameConfig(Checked):
    """Settings of the 1v1 pursuit-evasion Markov game (defaults: the paper's Table I and section IV-A)."""

    arena_size: tuple[float, float, float] = positive((4.0, 5.0, 2.0))
    """Arena extent along x, y, z [m]; the arena is [-x/2, x/2] x [-y/2, y/2] x [0, z]."""
    capture_radius: float = positive(0.1)
    """Capture when the centre distance d_t <= r_c [m]."""
    horizon_s: float = positive(10.0)
    """Episode horizon T [s]; reaching it without capture or boundary violation is an evader escape."""
    policy_hz: int = bounded(50, 1)
    """Policy (game step) rate [Hz]."""
    physics_hz: int = bounded(500, 1)
    """Physics and rate-controller rate [Hz]."""
    kappa_br: float = non_negative(0.001)
    """Body-rate penalty weight kappa_br on ||omega_t||^2."""
    kappa_sm: float = non_negative(0.002)
    """Action-smoothness penalty weight kappa_sm on ||a^omega_t - a^omega_{t-1}||."""
    kappa_b: float = non_negative(10.0)
    """Out-of-bounds penalty kappa_b (each agent only for its own violation)."""
    kappa_c: float = non_negative(10.0)
    """Capture reward scale kappa_c."""
    kappa_app: float = non_negative(0.25)
    """Pursuer approach weight kappa_app on d_{t-1} - d_t."""
    kappa_s: float = non_negative(0.0025)
    """Evader per-step survival bonus kappa_s."""
    v_safe: float = non_negative(2.0)
    """Closing speed above which the capture bonus decays [m/s]."""
    alpha_close: float = positive(3.0)
    """Decay rate alpha_close of the capture bonus above v_safe [s/m]."""
    domain_randomization: bool = True
    """Randomize each drone's parameters (Table I ranges) at every reset under the training condition."""
    training_spawn: TrainingSpawn = dataclasses.field(default_factory=TrainingSpawn)
    """Spawn used under ``condition="training"``."""
    evaluation_spawn: EvaluationSpawn = dataclasses.field(default_factory=EvaluationSpawn)
    """Spawn used under ``condition="evaluation"``."""

    def __post_init__(self) -> None:
        """Check the declared ranges, then that the rates, horizon and both spawns fit together."""
        super().__post_init__()
        if len(self.arena_size) != 3:
            raise ConfigError.at("arena_size", f"expected 3 values, got {self.arena_size!r}")
        if self.physics_hz % self.policy_hz:
            raise ConfigError.at("physics_hz", f"{self.physics_hz} must be a multiple of policy_hz "
                                 f"({self.policy_hz})")
        if self.horizon_steps < 1:
            raise ConfigError.at("horizon_s", f"{self.horizon_s} is shorter than one policy step")
        spawn = self.training_spawn
        room = [size - 2.0 * spawn.wall_clearance for size in self.arena_size]
        if min(room) < 0:
            raise ConfigError(f"training_spawn.wall_clearance ({spawn.wall_clearance}) leaves no room in the "
                              f"arena {self.arena_size}")
        if math.hypot(*room) < spawn.min_separation:
            raise ConfigError(f"training_spawn.min_separation ({spawn.min_separation}) cannot be met inside "
                              f"the spawn box {tuple(room)}")
        low, high = self.arena_low, self.arena_high
        radius = self.evaluation_spawn.position_radius
        for name in ("pursuer_position", "evader_position"):
            position = getattr(self.evaluation_spawn, name)
            if not all(lo + radius < p < hi - radius for p, lo, hi in zip(position, low, high, strict=True)):
                raise ConfigError(f"evaluation_spawn.{name} {position} (radius {radius}) is not inside the "
                                  f"arena {low}..{high}")

    @property
    def arena_low(self) -> tuple[float, float, float]:
        """Lower arena corner [m]."""
        sx, sy, _ = self.arena_size
        return (-0.5 * sx, -0.5 * sy, 0.0)

    @property
    def arena_high(self) -> tuple[float, float, float]:
        """Upper arena corner [m]."""
        sx, sy, sz = self.arena_size
        return (0.5 * sx, 0.5 * sy, sz)

    @property
    def dt(self) -> float:
        """Policy step length [s]."""
        return 1.0 / self.policy_hz

    @property
    def horizon_steps(self) -> int:
        """Number of policy steps in the horizon (500 at the defaults)."""
        return round(self.horizon_s * self.policy_hz)
