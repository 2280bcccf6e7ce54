"""Running per-episode statistics of N parallel games, accumulated with whole-batch array operations.

Per game: the episode length, the smallest pursuer-evader distance (spawn included), the closing speed at
capture, each drone's return and the mean and largest linear speed ``|v|`` and body rate ``|omega|`` over
the states after each policy step (the spawn state is not counted in the means or maxima).
"""

from __future__ import annotations

from typing import Any

from skyduel.game import _arrays

__all__ = ["EPISODE_KEYS", "EpisodeStatistics"]

_DRONE_KEYS = ("return", "mean_speed", "max_speed", "mean_body_rate", "max_body_rate")

EPISODE_KEYS: tuple[str, ...] = (
    "index", "outcome", "length", "duration", "min_distance", "capture_closing_speed",
    *(f"{role}_{key}" for role in ("pursuer", "evader") for key in _DRONE_KEYS),
)
"""Keys of ``info["episode"]``: one row per game that ended in the step."""


class EpisodeStatistics:
    """Accumulators for ``num_games`` games whose drones are stacked pursuers first, then evaders."""

    def __init__(self, num_games: int, like: Any, dt: float) -> None:
        """Allocate buffers on ``like``'s backend, dtype and device; ``dt`` is the policy step [s]."""
        self.num_games = num_games
        self.dt = dt
        xp = _arrays.namespace(like)
        self.length = _arrays.zeros_int(like, num_games)
        self.min_distance = _arrays.empty(like, (num_games,))
        self.returns = _arrays.empty(like, (2 * num_games,))
        self.speed_sum = _arrays.empty(like, (2 * num_games,))
        self.speed_max = _arrays.empty(like, (2 * num_games,))
        self.rate_sum = _arrays.empty(like, (2 * num_games,))
        self.rate_max = _arrays.empty(like, (2 * num_games,))
        self._xp = xp

    def start(self, games: Any, initial_distance: Any) -> None:
        """Clear the games ``games`` (index array (K,)) that start now at ``initial_distance`` (K,)."""
        drones = _arrays.concatenate([games, games + self.num_games])
        self.length[games] = 0
        self.min_distance[games] = initial_distance
        for buffer in (self.returns, self.speed_sum, self.speed_max, self.rate_sum, self.rate_max):
            buffer[drones] = 0.0

    def update(self, distance: Any, speed: Any, body_rate: Any, rewards: Any) -> None:
        """Add one step: ``distance`` (N,), ``speed``, ``body_rate`` and ``rewards`` (2N,) stacked."""
        xp = self._xp
        self.length += 1
        self.min_distance = xp.fmin(self.min_distance, distance)
        self.returns += rewards
        self.speed_sum += speed
        self.speed_max = xp.fmax(self.speed_max, speed)
        self.rate_sum += body_rate
        self.rate_max = xp.fmax(self.rate_max, body_rate)

    def collect(self, games: Any, outcome: Any, capture_closing_speed: Any) -> dict[str, Any]:
        """Return the statistics of the games ``games`` (K,) that just ended (call before ``start``)."""
        num = self.num_games
        length = self.length[games]
        steps = _arrays.as_float(length, self.returns).clip(min=1.0)
        episode = {"index": games, "outcome": outcome[games], "length": length, "duration": steps * self.dt,
                   "min_distance": self.min_distance[games],
                   "capture_closing_speed": capture_closing_speed[games]}
        for offset, role in ((0, "pursuer"), (num, "evader")):
            drones = games + offset
            episode[f"{role}_return"] = self.returns[drones]
            episode[f"{role}_mean_speed"] = self.speed_sum[drones] / steps
            episode[f"{role}_max_speed"] = self.speed_max[drones]
            episode[f"{role}_mean_body_rate"] = self.rate_sum[drones] / steps
            episode[f"{role}_max_body_rate"] = self.rate_max[drones]
        return episode
