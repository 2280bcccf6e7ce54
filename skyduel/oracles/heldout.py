"""The held-out pool: handcrafted opponents that differ in kind from the training pool and never train.

The training pool is FRPN (pursuer) and the hover/circle/lemniscate trajectory evaders and APF (evaders).
The held-out pool scores what training did not see: a pursuer is scored against the held-out evaders
(``jink``, ``sidestep``, ``wall_runner``, ``skyduel.oracles.heldout_evaders``), an evader against the
held-out pursuers (``pure_pursuit_fast``, ``intercept``, below). ``skyduel scorecard POLICY --pool heldout``
plays them; the run config refuses them wherever a run trains (``pretrain.*_opponents``, ``frozen:`` and
``imitation:`` oracles) and ``skyduel train --against`` refuses them without ``--allow-heldout``
(``check_not_heldout``). A run's final evaluation may play them: that is evaluation only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.errors import ConfigError
from skyduel.oracles.base import HandcraftedPolicy, ObservationView
from skyduel.oracles.frpn import PurePursuit
from skyduel.oracles.heldout_evaders import JinkEvader, SidestepEvader, WallRunnerEvader, wall_limited
from skyduel.oracles.registry import register_policy
from skyduel.policy import Policy, Role

__all__ = ["HELDOUT_NAMES", "HELDOUT_POOL", "InterceptPursuer", "check_not_heldout", "intercept_time",
           "is_heldout"]

HELDOUT_POOL: dict[Role, tuple[str, ...]] = {
    Role.PURSUER: ("jink", "sidestep", "wall_runner"),  # the held-out evaders a pursuer is scored against
    Role.EVADER: ("pure_pursuit_fast", "intercept"),  # the held-out pursuers an evader is scored against
}
"""Held-out opponents of a scored policy, by the scored policy's role (like ``STANDARD_POOL``)."""
HELDOUT_NAMES: frozenset[str] = frozenset(name for names in HELDOUT_POOL.values() for name in names)
"""Every held-out policy name."""

# Pure pursuit at 2.2 m/s: the pursuer of the finding that learned evaders escaping FRPN lose to by
# flying out of the arena (a little faster than the 2 m/s evaders, well below FRPN's 3.5 m/s clip).
FAST_PURSUIT_SPEED = 2.2
# The intercept pursuer's speed [m/s]: faster than the training pool's 2 m/s evaders, below FRPN's 3.5 m/s
# clip (so it is another pursuer, not a faster FRPN).
INTERCEPT_SPEED = 3.0
INTERCEPT_HORIZON = 2.0  # [s] the longest prediction (an evader's heading rarely holds longer)
INTERCEPT_MARGIN = 0.3  # [m] the aim point stays this far inside the arena walls


def is_heldout(name: str) -> bool:
    """Whether ``name`` is a held-out policy (an oracle spec ``frozen:<name>`` counts by its argument)."""
    return str(name).split(":", 1)[-1] in HELDOUT_NAMES


def check_not_heldout(field: str, names: Any) -> None:
    """Raise ``ConfigError`` when the training list ``field`` (a name or names) names a held-out policy."""
    for name in [names] if isinstance(names, str) else list(names):
        if is_heldout(name):
            policy = str(name).split(":", 1)[-1]
            raise ConfigError(f"{field}: {policy!r} is in the held-out pool (skyduel.oracles.heldout); "
                              "held-out opponents never train")


def intercept_time(rel_position: np.ndarray, target_velocity: np.ndarray, speed: float,
                   horizon: float = INTERCEPT_HORIZON) -> np.ndarray:
    """Smallest t >= 0 (M,) with ``|dp + v t| = speed t`` (``dp``: target minus pursuer), at most ``horizon``.

    The quadratic ``(v.v - s^2) t^2 + 2 (dp.v) t + dp.dp = 0``; no root (a faster target running away)
    gives the horizon.
    """
    a = np.einsum("ni,ni->n", target_velocity, target_velocity) - speed**2
    b = 2.0 * np.einsum("ni,ni->n", rel_position, target_velocity)
    c = np.einsum("ni,ni->n", rel_position, rel_position)
    discriminant = b * b - 4.0 * a * c
    root = np.sqrt(np.maximum(discriminant, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        candidates = np.stack([(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)], axis=1)
    candidates = np.where((candidates >= 0.0) & np.isfinite(candidates), candidates, np.inf)
    linear = np.where(b < 0.0, -c / np.where(b < 0.0, b, -1.0), np.inf)  # a == 0: 2 (dp.v) t + dp.dp = 0
    time = np.where(np.abs(a) < 1e-9, linear, candidates.min(axis=1))
    time = np.where(discriminant < 0.0, np.inf, time)
    return np.minimum(time, horizon).astype(np.float32)


class InterceptPursuer(HandcraftedPolicy):
    """Collision-course pursuer: flies at full speed at the predicted intercept point, kept inside the arena.

    Differs in kind from FRPN: FRPN is proportional navigation blended with pure pursuit, its
    time-to-go the distance over the relative speed, and its command is clipped, not aimed; this
    pursuer solves ``|dp + v_E t| = s t`` with the evader's own velocity ``v_E`` for the time to
    intercept, flies at constant speed ``s`` straight at ``p_E + v_E t`` (constant-bearing, "parallel
    navigation" guidance: N. A. Shneydor, "Missile Guidance and Pursuit", 1998, ch. 4), clips that point
    ``INTERCEPT_MARGIN`` inside the arena and brakes before the walls as the held-out evaders do
    (``wall_limited``): without the brake it flew out of the arena in 35-49 of 64 games against the
    sidestep and the wall runner.
    """

    name = "intercept"
    role = Role.PURSUER

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None, *,
                 speed: float = INTERCEPT_SPEED, horizon: float = INTERCEPT_HORIZON, **kwargs: Any) -> None:
        """Intercept pursuer at ``speed`` [m/s] predicting at most ``horizon`` [s]."""
        super().__init__(num_envs, config, seed, **kwargs)
        self.speed, self.horizon = float(speed), float(horizon)

    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Velocity reference at ``speed`` towards the arena-clipped intercept point."""
        time = intercept_time(view.rel_position, view.opponent_velocity, self.speed, self.horizon)
        aim = view.opponent_position + view.opponent_velocity * time[:, None]
        aim = np.clip(aim, self.arena.low_array + INTERCEPT_MARGIN, self.arena.high_array - INTERCEPT_MARGIN)
        heading = aim - view.position
        distance = np.linalg.norm(heading, axis=1, keepdims=True)
        velocity_ref = wall_limited(self.speed * heading / np.maximum(distance, 1e-6), view.position,
                                    self.arena.low_array, self.arena.high_array)
        return self.controller.velocity_action(view.rotation, view.velocity, velocity_ref, index=index)


@register_policy("pure_pursuit_fast", Role.PURSUER, "held out: pure pursuit at 2.2 m/s")
def _pure_pursuit_fast(num_envs: int | None, config: Any | None, seed: int | None, **kwargs: Any) -> Policy:
    """Pure pursuit at 2.2 m/s: straight at the evader, no lead (differs from FRPN's PN term)."""
    policy = PurePursuit(num_envs, config, seed, max_speed=kwargs.pop("max_speed", FAST_PURSUIT_SPEED),
                         **kwargs)
    policy.name = "pure_pursuit_fast"
    return policy


register_policy("intercept", Role.PURSUER, "held out: collision-course pursuer at 3 m/s")(InterceptPursuer)
register_policy("jink", Role.EVADER, "held out: random velocity redrawn every 0.5-1 s")(JinkEvader)
register_policy("sidestep", Role.EVADER, "held out: late break perpendicular to the line of sight")(
    SidestepEvader)
register_policy("wall_runner", Role.EVADER, "held out: laps the arena perimeter, turns back")(
    WallRunnerEvader)
