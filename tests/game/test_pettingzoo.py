"""The PettingZoo adapter passes PettingZoo's own tests that apply to a parallel env; the core imports without
pettingzoo.

Of ``pettingzoo.test``: ``parallel_api_test`` and ``parallel_seed_test`` directly, and ``api_test`` and
``seed_test`` through PettingZoo's ``parallel_to_aec`` conversion. Not applicable: ``render_test`` (no
render modes), ``max_cycles_test`` (no ``max_cycles`` argument: the game has a fixed horizon), ``state_test``
(no global ``state()``), and the AEC-only ``performance_benchmark``/``save_obs`` (no image observations).
"""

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


def test_parallel_seed_test_passes() -> None:
    from pettingzoo.test import parallel_seed_test

    from skyduel.game import PursuitEvasionParallelEnv

    parallel_seed_test(lambda: PursuitEvasionParallelEnv(seed=0), num_cycles=600)


def test_the_aec_conversion_passes_api_and_seed_tests() -> None:
    from pettingzoo.test import api_test, seed_test
    from pettingzoo.utils.conversions import parallel_to_aec

    from skyduel.game import PursuitEvasionParallelEnv

    api_test(parallel_to_aec(PursuitEvasionParallelEnv(seed=0)), num_cycles=600)
    seed_test(lambda: parallel_to_aec(PursuitEvasionParallelEnv(seed=0)), num_cycles=600)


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
    assert infos["evader"]["episode"]["capture_closing_speed"] is None  # no capture: undefined, not NaN
    with pytest.raises(RuntimeError, match="reset"):
        env.step(actions)


def test_core_does_not_import_pettingzoo() -> None:
    code = ("import sys; import skyduel.game; "
            "assert 'pettingzoo' not in sys.modules and 'gymnasium' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
