"""The PPO oracle: rsl_rl-style PPO in torch that trains best responses against frozen opponent mixtures.

Public API: ``PPOConfig`` (presets ``paper`` and ``cpu``), ``PPOOracle.best_response``, ``NeuralPolicy``,
``load_policy``, checkpoint save/load and ONNX / TorchScript export with ``OnnxPolicy`` for deployment, and
the dependency-free C export for the Crazyflie (``export_c``; ``CPolicy`` runs it on the host).

Conventions (rsl_rl 5.x maths), and where this implementation differs on purpose:
- KL-adaptive lr per mini-batch (KL > 2 x target: lr / 1.5; 0 < KL < target / 2: lr x 1.5; clamped to
  [1e-5, 1e-2]); clipped surrogate; value clipping with the policy clip; entropy bonus; grad-norm clip 1.0;
  advantages normalized over the whole rollout; one shuffle reused across epochs; state-independent std.
- Truncations (out of bounds, timeout) bootstrap with V(o_{t+1}) of ``info["final_obs"]``; capture is
  terminal (rsl_rl bootstraps timeouts with V(o_t)).
- The observation normalizer lives in the model but its statistics are frozen during a rollout and its
  update, then absorb the rollout's observations (rsl_rl updates them every step): the stored old
  log-probabilities and values then match the model exactly, so the first mini-batch's KL is 0.
- Sampled actions are clamped to [-1, 1] before they reach the game; log-probabilities use the raw sample.
"""

from __future__ import annotations

from pathlib import Path

import torch

from skyduel.errors import ConfigError
from skyduel.oracles.ppo.algorithm import PPO
from skyduel.oracles.ppo.c_export import export_c
from skyduel.oracles.ppo.c_policy import CPolicy, compile_c_policy, load_c_policy
from skyduel.oracles.ppo.checkpoint import (
    OnnxPolicy,
    agent_from_checkpoint,
    export_onnx,
    export_torchscript,
    load_checkpoint,
    policy_from_checkpoint,
    save_agent,
)
from skyduel.oracles.ppo.config import PPOConfig, preset
from skyduel.oracles.ppo.networks import ActorCritic, DeterministicActor, EmpiricalNormalizer
from skyduel.oracles.ppo.oracle import PPOOracle
from skyduel.oracles.ppo.policy import NeuralPolicy
from skyduel.oracles.ppo.storage import RolloutStorage, compute_gae
from skyduel.oracles.ppo.trainer import Trainer
from skyduel.policy import Role

__all__ = [
    "PPO", "ActorCritic", "CPolicy", "DeterministicActor", "EmpiricalNormalizer", "NeuralPolicy",
    "OnnxPolicy", "PPOConfig", "PPOOracle", "RolloutStorage", "Trainer", "agent_from_checkpoint",
    "compile_c_policy", "compute_gae", "export_c", "export_onnx", "export_torchscript", "load_c_policy",
    "load_checkpoint", "load_policy", "policy_from_checkpoint", "preset", "save_agent",
]


def load_policy(path: str | Path, role: Role | str | None = None, device: torch.device | str = "cpu",
                name: str | None = None) -> NeuralPolicy:
    """Load the deterministic policy of a ``policy.pt`` (or a folder holding one); check ``role`` if given."""
    payload = load_checkpoint(path)
    if role is not None and Role(role).value != payload["role"]:
        raise ConfigError(f"{path}: holds a {payload['role']} policy, a {Role(role).value} was asked for")
    folder = Path(path) if Path(path).is_dir() else Path(path).parent
    return policy_from_checkpoint(payload, device, name=name or payload.get("name") or folder.name)
