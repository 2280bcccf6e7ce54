"""sample_spawn: training and evaluation spawns honour the paper's ranges."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from skyduel.config import replace
from skyduel.game import GameConfig, sample_spawn


def test_training_spawn_ranges() -> None:
    config = GameConfig()
    spawn = sample_spawn(5000, config, np.random.default_rng(0), "training", rotor_speed=1234.0)
    pursuer, evader = spawn["pursuer"], spawn["evader"]
    separation = np.linalg.norm(evader.pos - pursuer.pos, axis=1)
    assert separation.min() >= 0.5
    low, high = np.array(config.arena_low) + 0.5, np.array(config.arena_high) - 0.5
    for state in (pursuer, evader):
        assert state.pos.dtype == np.float32
        assert (state.pos >= low - 1e-6).all() and (state.pos <= high + 1e-6).all()
        assert np.abs(state.vel).max() <= 0.1 + 1e-7 and np.abs(state.vel).max() > 0.09
        assert (state.omega == 0).all() and (state.rotor == 1234.0).all()
        np.testing.assert_allclose(np.linalg.norm(state.quat, axis=1), 1.0, atol=1e-6)
        rotation = Rotation.from_quat(state.quat[:, [1, 2, 3, 0]].astype(np.float64))
        euler = rotation.as_euler("ZYX", degrees=True)
        yaw, pitch, roll = euler.T
        assert np.abs(roll).max() <= 5.0 + 1e-3 and np.abs(pitch).max() <= 5.0 + 1e-3
        assert np.abs(roll).max() > 4.9 and yaw.min() < -170 and yaw.max() > 170


def test_training_spawn_is_reproducible_and_honours_a_large_separation() -> None:
    config = replace(GameConfig(), training_spawn={"min_separation": 3.0})
    first = sample_spawn(300, config, np.random.default_rng(7))
    second = sample_spawn(300, config, np.random.default_rng(7))
    np.testing.assert_array_equal(first["evader"].pos, second["evader"].pos)
    assert np.linalg.norm(first["evader"].pos - first["pursuer"].pos, axis=1).min() >= 3.0


def test_evaluation_spawn() -> None:
    spawn = sample_spawn(4000, GameConfig(), np.random.default_rng(1), "evaluation")
    for role, nominal in (("pursuer", (0.0, -1.5, 1.0)), ("evader", (0.0, 1.5, 1.0))):
        offset = np.linalg.norm(spawn[role].pos - np.array(nominal), axis=1)
        assert offset.max() <= 0.1 + 1e-6
        assert np.median(offset) == pytest.approx(0.1 * 0.5 ** (1 / 3), abs=0.005)  # uniform in the ball
        np.testing.assert_array_equal(spawn[role].quat, np.tile([1.0, 0, 0, 0], (4000, 1)))
        assert (spawn[role].vel == 0).all()


def test_bad_condition_is_named() -> None:
    with pytest.raises(ValueError, match="training' or 'evaluation"):
        sample_spawn(3, GameConfig(), np.random.default_rng(0), "eval")
