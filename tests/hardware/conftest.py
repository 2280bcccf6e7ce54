"""Shared builders for the simulated trials (short high-level phases keep the default tests fast)."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.dynamics.cascade import CascadeController
from skyduel.game import GameConfig
from skyduel.hardware.runner import TrialConfig
from skyduel.hardware.session import simulated_session
from skyduel.oracles.base import decode_observation
from skyduel.policy import Role

FAST_TRIAL = TrialConfig(takeoff_duration=1.5, goto_duration=1.2, settle_duration=0.6, hold_duration=0.5,
                         land_duration=1.5)


class VelocityPolicy:
    """Test policy: fly a constant world velocity (``(0, 0, 0)``: hold still) with the shared cascade."""

    def __init__(self, role: str, velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        self.name, self.role = f"velocity{velocity}", Role(role)
        self.velocity = np.asarray(velocity, dtype=np.float32)
        self.controller = CascadeController(dt=0.02, num_slots=1)

    def act(self, obs, index=None):
        view = decode_observation(np.asarray(obs))
        reference = np.repeat(self.velocity[None], len(view.velocity), axis=0)
        return self.controller.velocity_action(view.rotation, view.velocity, reference)

    def reset(self, mask=None, rng=None):
        self.controller.reset(mask)


@pytest.fixture
def game() -> GameConfig:
    return GameConfig()


@pytest.fixture
def session_factory(game):
    def build(**kwargs):
        kwargs.setdefault("trial", FAST_TRIAL)
        return simulated_session(game, **kwargs)
    return build


__all__ = ["FAST_TRIAL", "VelocityPolicy"]
