"""``MixtureVectorEnv``: the training game against a mixture with the Gymnasium vector-env interface."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from skyduel.game.vector_env import mixture_vector_env
from skyduel.oracles import StoredMember, make_policy
from skyduel.policy import Role


def _env(seed: int = 0, games: int = 8):
    opponents = [StoredMember("circle", Role.EVADER, "handcrafted"), make_policy("hover")]
    return mixture_vector_env("pursuer", opponents, [0.5, 0.5], games, seed=seed)


def test_spaces_shapes_and_dtypes_follow_gymnasium() -> None:
    env = _env()
    assert env.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert env.single_observation_space.shape == (24,) and env.single_action_space.shape == (4,)
    obs, info = env.reset(seed=1)
    assert obs.shape == (8, 24) and obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert set(info["opponent"]) <= {0, 1}
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.shape == (8, 24) and reward.shape == (8,) and reward.dtype == np.float32
    assert terminated.dtype == bool and truncated.dtype == bool and info["outcome"].shape == (8,)
    with pytest.raises(ValueError, match=r"actions must have shape \(8, 4\)"):
        env.step(np.zeros((7, 4)))
    env.close()


def test_episodes_end_and_reset_in_the_same_step_with_the_final_observation() -> None:
    env = _env(games=16)
    obs, _ = env.reset(seed=2)
    pursue = np.zeros((16, 4), dtype=np.float32)  # rates 0, mid thrust: games end by the clock at the latest
    for _ in range(2000):
        obs, _, terminated, truncated, info = env.step(pursue)
        ended = terminated | truncated
        if ended.any():
            assert (info["outcome"][ended] != 0).all()
            assert info["final_obs"].shape == (16, 24)
            assert not np.array_equal(info["final_obs"][ended], obs[ended])  # obs is the next episode's first
            break
    else:
        pytest.fail("no game ended within 2000 steps")


def test_same_seed_same_games() -> None:
    actions = np.full((8, 4), 0.1, dtype=np.float32)
    runs = []
    for _ in range(2):
        env = _env(seed=5)
        env.reset(seed=5)
        runs.append(np.stack([env.step(actions)[0] for _ in range(20)]))
    np.testing.assert_array_equal(runs[0], runs[1])
