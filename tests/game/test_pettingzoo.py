"""The PettingZoo adapter passes parallel_api_test; the core imports without pettingzoo."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from skyduel.game import Outcome
from tests.game.helpers import hover_actions

pytest.importorskip("pettingzoo")


def test_parallel_api_test_passes() -> None:
    from pettingzoo.test import parallel_api_test

    from skyduel.game import PursuitEvasionParallelEnv

    parallel_api_test(PursuitEvasionParallelEnv(seed=0), num_cycles=600)


def test_a_game_ends_with_its_outcome_and_statistics() -> None:
    from skyduel.game import PursuitEvasionParallelEnv

    env = PursuitEvasionParallelEnv(seed=1, condition="evaluation")
    obs, _ = env.reset(seed=1)
    assert env.observation_space("pursuer").contains(obs["pursuer"])
    # The pursuer cuts its motors and falls through the floor while the evader hovers.
    actions = {"pursuer": np.array([0.0, 0.0, 0.0, -1.0], np.float32), "evader": hover_actions(1)[0]}
    for _ in range(200):
        obs, rewards, terminations, truncations, infos = env.step(actions)
        if not env.agents:
            break
    assert not env.agents and truncations["pursuer"] and truncations["evader"] and not terminations["evader"]
    assert infos["pursuer"]["outcome"] is Outcome.PURSUER_OOB is infos["evader"]["outcome"]
    assert obs["pursuer"][17] < 0.0  # the final observation: below the floor
    assert rewards["pursuer"] < -9.0 and rewards["evader"] > 0.0
    assert infos["evader"]["episode"]["length"] > 5
    with pytest.raises(RuntimeError, match="reset"):
        env.step(actions)


def test_core_does_not_import_pettingzoo() -> None:
    code = ("import sys; import skyduel.game; "
            "assert 'pettingzoo' not in sys.modules and 'gymnasium' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
