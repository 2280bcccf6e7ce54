"""A do-nothing evader for PPO plumbing tests: zero actions, no state (the toy env ignores its opponent)."""

from __future__ import annotations

import numpy as np

from skyduel.policy import Role


class IdleEvader:
    """An evader that sends zero actions; ``name`` may be set per instance."""

    name, role = "idle", Role.EVADER

    def act(self, obs: np.ndarray, index: np.ndarray | None = None) -> np.ndarray:
        """Zero actions for every game."""
        return np.zeros((len(obs), 4), dtype=np.float32)

    def reset(self, mask: np.ndarray | None = None, rng: np.random.Generator | None = None) -> None:
        """Nothing to reset."""
