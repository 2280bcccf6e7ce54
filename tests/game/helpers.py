"""Helpers for the game tests: placed states, hover actions, simple fake policies."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from skyduel.dynamics import QuadrotorParams, QuadrotorState
from skyduel.game import OBS_SLICES

PARAMS = QuadrotorParams.crazyflie_brushless()
HOVER_THRUST = 2.0 * PARAMS.mass * 9.81 / PARAMS.thrust_max - 1.0
"""Normalized collective thrust that carries the nominal weight."""


def build_states(positions: Sequence[Sequence[float]], velocities: Sequence[Sequence[float]] | None = None,
                 ) -> QuadrotorState:
    """Level drones at ``positions`` with ``velocities``, rotors at the nominal hover speed."""
    state = QuadrotorState.at_rest(np.asarray(positions, dtype=np.float64),
                                   rotor_speed=PARAMS.hover_rotor_speed)
    if velocities is not None:
        state.vel[:] = np.asarray(velocities, dtype=np.float32)
    return state


def hover_actions(num: int, rates: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Actions ``(num, 4)``: the given normalized body rates and the nominal hover thrust."""
    actions = np.zeros((num, 4), np.float32)
    actions[:, :3] = rates
    actions[:, 3] = HOVER_THRUST
    return actions


def unpack(obs: np.ndarray) -> dict[str, np.ndarray]:
    """Rotation-invariant quantities of observations ``(M, 24)`` in float64."""
    obs = np.asarray(obs, dtype=np.float64)
    dp = obs[:, OBS_SLICES["relative_position_body"]]
    dv = obs[:, OBS_SLICES["relative_velocity_body"]]
    distance = np.linalg.norm(dp, axis=1)
    return {"distance": distance, "closing_speed": -(dp * dv).sum(1) / distance,
            "speed": np.linalg.norm(obs[:, OBS_SLICES["velocity_body"]], axis=1),
            "omega": obs[:, OBS_SLICES["omega"]], "position": obs[:, OBS_SLICES["position"]]}


class ConstantPolicy:
    """A fake stateless policy that returns the same action for every row and counts its calls."""

    def __init__(self, name: str, role: str, action: Sequence[float]) -> None:
        """Remember the action; no calls yet."""
        self.name = name
        self.role = role
        self.action = np.asarray(action, dtype=np.float32)
        self.act_calls: list[np.ndarray | None] = []
        self.reset_calls: list[np.ndarray | None] = []

    def act(self, obs: np.ndarray, index: np.ndarray | None = None) -> np.ndarray:
        """Return the constant action for each row, recording which slots asked."""
        self.act_calls.append(None if index is None else np.asarray(index).copy())
        return np.tile(self.action, (obs.shape[0], 1))

    def reset(self, mask: np.ndarray | None = None, rng: np.random.Generator | None = None) -> None:
        """Record the reset mask."""
        self.reset_calls.append(None if mask is None else np.asarray(mask).copy())
