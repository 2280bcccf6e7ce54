"""Agent checkpoints (everything needed to resume exactly) and actor export to ONNX / TorchScript.

A checkpoint ``policy.pt`` is a ``torch.save`` dict: ``format``, ``role``, ``config`` (PPOConfig as a
dict), ``obs_size``, ``action_size``, ``agent`` (networks incl. normalizer, Adam state, learning rate,
generator state), ``frames``, ``iteration``, ``name``, ``metadata``.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch

from skyduel.config import from_dict, to_dict
from skyduel.errors import ConfigError
from skyduel.io import atomic_write_with
from skyduel.oracles.ppo.algorithm import PPO
from skyduel.oracles.ppo.config import PPOConfig
from skyduel.oracles.ppo.networks import DeterministicActor
from skyduel.oracles.ppo.policy import NeuralPolicy
from skyduel.policy import Role

__all__ = ["CHECKPOINT_FORMAT", "OnnxPolicy", "agent_from_checkpoint", "checkpoint_payload",
           "export_onnx", "export_torchscript", "load_checkpoint", "policy_from_checkpoint", "save_agent"]

CHECKPOINT_FORMAT = "skyduel.ppo.agent/1"


def checkpoint_payload(agent: PPO, role: Role | str, *, name: str = "ppo", frames: int = 0,
                       iteration: int = 0, metadata: dict[str, Any] | None = None) -> dict[str, Any]:
    """Return the checkpoint dict of ``agent`` (tensors moved to CPU)."""
    state = agent.state_dict()
    state = {"model": {key: value.detach().cpu().clone() for key, value in state["model"].items()},
             "optimizer": _to_cpu(state["optimizer"]), "learning_rate": state["learning_rate"],
             "generator": state["generator"].cpu()}
    return {"format": CHECKPOINT_FORMAT, "role": Role(role).value, "config": to_dict(agent.config),
            "obs_size": agent.model.obs_size, "action_size": agent.model.action_size, "agent": state,
            "frames": int(frames), "iteration": int(iteration), "name": name,
            "metadata": dict(metadata or {})}


def _to_cpu(value: Any) -> Any:
    """Deep-copy nested containers, moving tensors to CPU."""
    if isinstance(value, torch.Tensor):
        return value.detach().cpu().clone()
    if isinstance(value, dict):
        return {key: _to_cpu(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(_to_cpu(item) for item in value)
    return value


def save_agent(path: str | Path, agent: PPO, role: Role | str, **fields: Any) -> None:
    """Write the full agent to ``path`` atomically (see ``checkpoint_payload`` for ``fields``)."""
    payload = checkpoint_payload(agent, role, **fields)
    atomic_write_with(path, lambda temporary: torch.save(payload, temporary))


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Read a checkpoint file (or a folder holding ``policy.pt``); bad files raise ``ConfigError``."""
    path = Path(path)
    if path.is_dir():
        path = path / "policy.pt"
    if not path.is_file():
        raise ConfigError(f"policy checkpoint {path} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises several types for corrupt or foreign files
        raise ConfigError(f"{path} is not a readable skyduel PPO checkpoint: {error}") from error
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise ConfigError(f"{path} is not a skyduel PPO checkpoint (format {found!r}, "
                          f"expected {CHECKPOINT_FORMAT!r})")
    return payload


def agent_from_checkpoint(payload: dict[str, Any], *, config: PPOConfig | None = None,
                          device: torch.device | str | None = None, optimizer: bool = True,
                          seed: int = 0) -> PPO:
    """Rebuild the agent of a checkpoint; ``optimizer=False`` loads the networks only (fresh Adam, config lr).

    ``config`` overrides training settings (the network shapes must match the checkpoint's).
    """
    saved = from_dict(PPOConfig, payload["config"])
    config = config or saved
    if (config.actor_hidden, config.critic_hidden) != (saved.actor_hidden, saved.critic_hidden):
        raise ConfigError(f"warm start: checkpoint networks {saved.actor_hidden}/{saved.critic_hidden} do "
                          f"not match config actor_hidden/critic_hidden "
                          f"{config.actor_hidden}/{config.critic_hidden}")
    agent = PPO(payload["obs_size"], payload["action_size"], config, seed=seed, device=device)
    agent.load_state_dict(payload["agent"], optimizer=optimizer)
    return agent


def policy_from_checkpoint(payload: dict[str, Any], device: torch.device | str = "cpu",
                           name: str | None = None) -> NeuralPolicy:
    """Return the deterministic ``NeuralPolicy`` of a checkpoint (carrying the agent for warm starts)."""
    agent = agent_from_checkpoint(payload, device="cpu", optimizer=False)
    return NeuralPolicy(DeterministicActor(agent.model), payload["role"], name or payload.get("name", "ppo"),
                        device, agent_state=payload)


def _actor_module(policy: NeuralPolicy | DeterministicActor) -> DeterministicActor:
    """The CPU float32 actor module of a policy, in eval mode."""
    module = policy.actor if isinstance(policy, NeuralPolicy) else policy
    return module.to("cpu").eval()


def export_onnx(policy: NeuralPolicy | DeterministicActor, path: str | Path, opset: int = 17) -> None:
    """Export the actor (normalizer included) to one ONNX file: input ``obs`` (batch, 24) -> ``actions``."""
    module = _actor_module(policy)
    example = torch.zeros(1, module.obs_size)

    def write(temporary: Path) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            # dynamo=False: the torch.export-based exporter needs onnxscript, which is not a dependency.
            torch.onnx.export(module, (example,), str(temporary), dynamo=False, external_data=False,
                              input_names=["obs"], output_names=["actions"], opset_version=opset,
                              dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}})

    atomic_write_with(Path(path), write)


def export_torchscript(policy: NeuralPolicy | DeterministicActor, path: str | Path) -> None:
    """Export the actor (normalizer included) as a TorchScript file loadable with ``torch.jit.load``."""
    module = _actor_module(policy)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        scripted = torch.jit.trace(module, torch.zeros(1, module.obs_size))
    atomic_write_with(Path(path), lambda temporary: scripted.save(str(temporary)))


class OnnxPolicy:
    """An exported actor run by onnxruntime, as a stateless numpy ``Policy`` (for deployment)."""

    def __init__(self, path: str | Path, role: Role | str, name: str | None = None, threads: int = 1) -> None:
        """Open ``path`` with onnxruntime's CPU provider and ``threads`` intra-op threads."""
        import onnxruntime

        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = int(threads)
        options.inter_op_num_threads = 1
        self.session = onnxruntime.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        self.role = Role(role)
        self.name = name or Path(path).stem
        self._input = self.session.get_inputs()[0].name

    def act(self, obs: Any, index: Any | None = None) -> np.ndarray:
        """Return actions (M, 4) in [-1, 1] for numpy observations (M, 24)."""
        array = np.ascontiguousarray(obs, dtype=np.float32)
        return self.session.run(None, {self._input: array})[0]

    def reset(self, mask: Any | None = None, rng: Any | None = None) -> None:
        """Nothing to reset: the policy keeps no per-game state."""
