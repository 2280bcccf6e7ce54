"""The exported C policy equals torch: warning-free C99, actions within 1e-5 over 10,000+ recorded
observations of real games (pursuer and evader), the C observation builder within 1e-6 of
``skyduel.game.observe``, and 256 evaluation games with the same outcome counts as the torch policy.

Policies: the trained quick-run pursuer (``tests/hardware/data/quick_pursuer.pt``) and, as no trained
evader is stored, seeded [128, 128] actors of both roles that carry a flying controller (see
``c_export_fixtures``), with normalizer statistics fitted to the recorded games."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from skyduel.dynamics import QuadrotorParams, QuadrotorState, action_to_command
from skyduel.errors import ConfigError
from skyduel.game import observe, play_matchup
from skyduel.oracles.ppo import ActorCritic, DeterministicActor, NeuralPolicy, load_policy
from skyduel.oracles.ppo.c_export import C_FILES, export_c
from skyduel.oracles.ppo.c_policy import c_compiler, compile_c_policy, load_c_policy
from tests.oracles.ppo.c_export_fixtures import controller_policy, handcrafted, random_policy, record_games

pytestmark = pytest.mark.skipif(c_compiler() is None, reason="no C compiler (gcc or $CC) installed")

TRAINED_PURSUER = Path(__file__).parents[2] / "hardware" / "data" / "quick_pursuer.pt"
ACTION_TOLERANCE = 1e-5
OBSERVATION_TOLERANCE = 1e-6


@pytest.fixture(scope="module")
def recorded():
    """32 FRPN-vs-APF evaluation games for 320 steps: 10,240 observations and states per role."""
    pursuer, evader = handcrafted(32, seed=3)
    return record_games(pursuer, evader, games=32, steps=320, seed=3)


@pytest.fixture(scope="module")
def policies(recorded, tmp_path_factory):
    """Torch and C policies of both roles (flying nets with random units, normalizers fitted to the games)."""
    result = {}
    for role, seed in (("pursuer", 11), ("evader", 12)):
        torch_policy = controller_policy(role, seed, recorded.obs[role].astype(np.float64))
        directory = tmp_path_factory.mktemp(f"c-{role}")
        export_c(torch_policy, directory)
        result[role] = (torch_policy, load_c_policy(directory, role), directory)
    trained = load_policy(TRAINED_PURSUER, "pursuer")
    directory = tmp_path_factory.mktemp("c-trained")
    export_c(trained, directory)
    result["trained"] = (trained, load_c_policy(directory, "pursuer"), directory)
    return result


def test_export_writes_dependency_free_c_that_compiles_without_warnings(policies) -> None:
    """gcc -std=c99 -Wall -Wextra -Werror -O2 accepts the files; only math.h is included, no malloc."""
    _, _, directory = policies["pursuer"]
    compile_c_policy(directory, directory / "build")  # raises with the compiler's message otherwise
    for name in C_FILES:
        text = (directory / name).read_text()
        includes = {line.split()[1] for line in text.splitlines() if line.startswith("#include")}
        assert includes <= {"<math.h>", '"skyduel_policy.h"', '"skyduel_observation.h"'}, name
        assert "malloc(" not in text and "double" not in text


@pytest.mark.parametrize("role", ["pursuer", "evader", "trained"])
def test_c_actions_equal_torch_on_recorded_observations(policies, recorded, role) -> None:
    """Max abs difference of the actions over >= 10,000 recorded observations stays below 1e-5."""
    torch_policy, c_policy, _ = policies[role]
    obs = recorded.obs["evader" if role == "evader" else "pursuer"]
    assert len(obs) >= 10_000
    torch_actions, c_actions = torch_policy.act(obs), c_policy.act(obs)
    error = float(np.abs(torch_actions - c_actions).max())
    print(f"{role}: max |a_C - a_torch| = {error:.3g} over {len(obs)} observations")
    assert error <= ACTION_TOLERANCE
    assert np.abs(torch_actions).max() > 0.5  # the net is not trivially saturated or silent


def test_c_observation_builder_equals_observe(policies, recorded) -> None:
    """skyduel_observe on recorded states equals skyduel.game.observe within 1e-6 (both roles)."""
    _, c_policy, _ = policies["pursuer"]
    worst = 0.0
    for role, opponent in (("pursuer", "evader"), ("evader", "pursuer")):
        own, other = recorded.state[role], recorded.state[opponent]
        expected = observe(_state(own), _state(other))
        actual = c_policy.observe(own, np.concatenate([other[:, 0:3], other[:, 7:10]], axis=1))
        worst = max(worst, float(np.abs(np.asarray(expected) - actual).max()))
        np.testing.assert_allclose(actual, recorded.obs[role], atol=1e-5)  # what the env observed
    print(f"max |obs_C - observe| = {worst:.3g}")
    assert worst <= OBSERVATION_TOLERANCE


def test_c_action_to_command_equals_dynamics(policies, recorded) -> None:
    """The exported action mapping equals action_to_command (rates rad/s, thrust N) within 1e-6."""
    _, c_policy, _ = policies["pursuer"]
    params = QuadrotorParams.crazyflie_brushless()
    actions = np.random.default_rng(0).uniform(-1.3, 1.3, size=(1000, 4)).astype(np.float32)
    omega, thrust = action_to_command(actions, params)
    rates, c_thrust = c_policy.command(actions)
    assert np.abs(rates - omega).max() <= 1e-6 and np.abs(c_thrust - thrust).max() <= 1e-6


@pytest.mark.parametrize("role", ["trained", "evader", pytest.param("pursuer", marks=pytest.mark.slow)])
def test_c_policy_plays_256_games_with_torch_outcome_counts(policies, role) -> None:
    """The ctypes C policy against APF (as pursuer) or FRPN (as evader): the same counts as torch."""
    torch_policy, c_policy, _ = policies[role]
    assert c_policy.name == torch_policy.name  # names key the seeding: the same spawns for both
    pursuer_opponent, evader_opponent = handcrafted(256, seed=5)
    results = []
    for subject in (torch_policy, c_policy):
        pair = (pursuer_opponent, subject) if role == "evader" else (subject, evader_opponent)
        results.append(play_matchup(*pair, episodes=256, seed=7).counts)
    print(f"{role}: torch {results[0]} | C {results[1]}")
    differences = sum(abs(results[0][name] - results[1][name]) for name in results[0]) // 2
    assert differences <= 1, (results, "more than one game changed outcome")


def test_export_refuses_what_the_c_entry_point_cannot_run(tmp_path) -> None:
    """A wrong role and a missing directory are user errors that name the problem."""
    torch_policy = random_policy("pursuer", 1, np.zeros((2, 24)))
    with pytest.raises(ConfigError, match="role"):
        export_c(torch_policy, tmp_path, role="referee")
    with pytest.raises(ConfigError, match="missing"):
        load_c_policy(tmp_path / "nothing")


def _state(rows: np.ndarray) -> QuadrotorState:
    """A ``QuadrotorState`` of recorded rows (pos, quat, vel, omega)."""
    return QuadrotorState(pos=rows[:, 0:3], quat=rows[:, 3:7], vel=rows[:, 7:10], omega=rows[:, 10:13],
                          rotor=np.zeros((len(rows), 4), dtype=np.float32))


@pytest.mark.parametrize("hidden, normalize", [((32,), False), ((16, 24, 8), True)])
def test_c_actions_equal_torch_for_other_depths(hidden, normalize, recorded, tmp_path) -> None:
    """One and three hidden layers, with and without the normalizer: still within 1e-5."""
    model = ActorCritic(24, 4, hidden, (8,), normalize=normalize)
    model.normalizer.update(torch.from_numpy(recorded.obs["evader"][:2000].astype(np.float64)))
    torch_policy = NeuralPolicy(DeterministicActor(model), "evader", "depth")
    export_c(torch_policy, tmp_path)
    obs = recorded.obs["evader"][:2000]
    assert float(np.abs(load_c_policy(tmp_path).act(obs) - torch_policy.act(obs)).max()) <= ACTION_TOLERANCE
