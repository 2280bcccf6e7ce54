"""PPOConfig presets, validation and TOML round trip."""

from __future__ import annotations

import pytest

from skyduel.config import from_dict, load_toml, save_toml, to_dict
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.oracles.ppo import PPOConfig, preset


def test_paper_preset_has_the_paper_values():
    config = preset("paper")
    assert config.actor_hidden == config.critic_hidden == (512, 256, 256, 128)
    assert (config.learning_rate, config.desired_kl, config.num_epochs, config.num_mini_batches) == \
        (2e-4, 0.016, 5, 8)
    assert (config.lam, config.clip, config.entropy_coef, config.value_coef) == (0.95, 0.2, 0.001, 1.0)
    assert (config.num_envs, config.frames, config.warm_start_mode) == (6144, 50_000_000, "full")


def test_cpu_preset_is_smaller_and_keeps_the_ppo_rules():
    cpu, paper = preset("cpu"), preset("paper")
    assert cpu.actor_hidden == (128, 128) and cpu.num_envs < paper.num_envs
    assert (cpu.desired_kl, cpu.clip, cpu.lam, cpu.gamma) == (paper.desired_kl, paper.clip, paper.lam,
                                                              paper.gamma)


def test_toml_round_trip(tmp_path):
    save_toml(PPOConfig.cpu(), tmp_path / "ppo.toml")
    assert load_toml(PPOConfig, tmp_path / "ppo.toml") == PPOConfig.cpu()


@pytest.mark.parametrize(("key", "value"), [("learning_rate", 0.0), ("gamma", 1.5), ("num_envs", 0),
                                            ("actor_hidden", []), ("warm_start_mode", "partial"),
                                            ("schedule", "cosine"), ("min_learning_rate", 1.0)])
def test_bad_values_name_the_field(key, value):
    data = to_dict(PPOConfig.cpu())
    data[key] = value
    with pytest.raises(ConfigError, match=key):
        from_dict(PPOConfig, data)


def test_unknown_preset():
    with pytest.raises(UnknownNameError, match="paper"):
        preset("gpu")
