"""The DAgger warm start: it clones FRPN well enough to capture, writes a PPO checkpoint PPO continues from,
and refuses a teacher of the wrong role."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from skyduel.errors import ConfigError
from skyduel.oracles import make_policy, play_matchup
from skyduel.oracles.imitation import ImitationOracle
from skyduel.oracles.imitation_config import ImitationConfig
from skyduel.oracles.ppo import PPOConfig, PPOOracle, load_checkpoint

SMALL = ImitationConfig(num_envs=128, rounds=3, steps_per_round=150, epochs=4, batch_size=512, value_tail=50)
NETS = PPOConfig.cpu()


@pytest.fixture(scope="module")
def cloned(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    """One small DAgger run of FRPN against hovering evaders (shared by the tests of this module)."""
    folder = tmp_path_factory.mktemp("imitation")
    oracle = ImitationOracle("frpn", SMALL, NETS)
    policy, payload = oracle.train("pursuer", [make_policy("hover", 128, None, 1)], [1.0], seed=0,
                                           log_dir=folder)
    return oracle, policy, payload, folder


def test_the_clone_captures_hovering_evaders(cloned: tuple) -> None:
    """FRPN captures every hovering evader; its clone (57k labelled states) must capture >= 90% of 128
    evaluation games, deterministic (measured here: 128/128 for seeds 0 and 1)."""
    _, policy, _, _ = cloned
    result = play_matchup(policy, make_policy("hover", 128, None, 2), 128, seed=5)
    assert result.pursuer_win_rate >= 0.9, result.counts


def test_rounds_hand_over_from_teacher_to_learner(cloned: tuple) -> None:
    """beta halves per round, the aggregated data set grows by one round each time, the loss is finite."""
    oracle, _, _, _ = cloned
    history = oracle.history
    assert [row["beta"] for row in history] == [1.0, 0.5, 0.25]
    assert [row["samples"] for row in history] == [128 * 150 * k for k in (1, 2, 3)]
    assert all(np.isfinite(row["loss/imitation"]) for row in history)
    assert np.isfinite(history[-1]["loss/value"])


def test_checkpoint_is_a_ppo_agent_ppo_continues_from(cloned: tuple) -> None:
    """policy.pt is a regular PPO checkpoint with the configured std; PPO fine-tunes from it."""
    _, _, payload, folder = cloned
    saved = load_checkpoint(folder / "policy.pt")
    assert saved["role"] == "pursuer" and saved["metadata"]["teacher"] == "frpn"
    std = saved["agent"]["model"]["log_std"].exp()
    torch.testing.assert_close(std, torch.full((4,), SMALL.init_std))
    assert (folder / "policy.onnx").is_file() and (folder / "imitation_log.csv").is_file()
    config = PPOConfig.cpu().__class__(**{**PPOConfig.cpu().__dict__, "num_envs": 16, "rollout_steps": 8})
    learner = PPOOracle(config, progress=False, tensorboard=False)
    tuned = learner.train("pursuer", [make_policy("hover", 16, None, 3)], [1.0], frames=128,
                                  warm_start=payload, warm_start_mode="policy", seed=1)
    observation = np.zeros((1, 24), dtype=np.float32)
    assert tuned.act(observation).shape == (1, 4)
    assert learner.last_trainer.frames == 128


def test_a_teacher_of_the_other_role_is_refused() -> None:
    """Cloning an evader policy into a pursuer names the teacher and both roles."""
    oracle = ImitationOracle("hover", SMALL, NETS)
    with pytest.raises(ConfigError, match="'hover' is a evader policy"):
        oracle.train("pursuer", [make_policy("hover", 4, None, 1)], [1.0])


@pytest.mark.parametrize(("field", "value"), [("rounds", 0), ("teacher_decay", 1.5), ("init_std", 0.0),
                                              ("value_tail", 150)])
def test_bad_settings_name_the_field(field: str, value: float) -> None:
    """Out-of-range settings raise a ConfigError naming ``imitation.<field>``."""
    with pytest.raises(ConfigError, match=f"imitation.{field}"):
        ImitationConfig(**{"steps_per_round": 150, field: value})
