"""``PPOConfig`` and its presets (defined torch-free in ``skyduel.oracles.ppo_config``)."""

from skyduel.oracles.ppo_config import PRESETS, PPOConfig, WarmStartMode, preset

__all__ = ["PRESETS", "PPOConfig", "WarmStartMode", "preset"]
