"""Full-agent checkpoints (exact resume), ONNX / TorchScript export equality, load_policy."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from skyduel.errors import ConfigError
from skyduel.oracles.ppo import (
    PPO,
    DeterministicActor,
    NeuralPolicy,
    OnnxPolicy,
    PPOConfig,
    RolloutStorage,
    agent_from_checkpoint,
    export_onnx,
    export_torchscript,
    load_checkpoint,
    load_policy,
    save_agent,
)
from skyduel.policy import Policy, Role


def _config() -> PPOConfig:
    return PPOConfig(actor_hidden=(32, 16), critic_hidden=(32,), num_envs=16, rollout_steps=4,
                     num_mini_batches=4, num_epochs=2, learning_rate=3e-3)


def _rollout(agent: PPO, seed: int) -> RolloutStorage:
    generator = torch.Generator().manual_seed(seed)
    storage = RolloutStorage(4, 16, 24, 4)
    for _ in range(4):
        obs = torch.randn(16, 24, generator=generator) * 2 + 1
        step = agent.act(obs)
        storage.add(obs, step["actions"], step["log_probs"], step["values"], step["action_means"],
                    step["action_stds"], torch.randn(16, generator=generator),
                    torch.rand(16, generator=generator) < 0.2, torch.rand(16, generator=generator) < 0.2,
                    torch.randn(16, generator=generator))
    storage.compute_returns(torch.zeros(16), 0.99, 0.95)
    agent.model.update_normalizer(storage.obs)
    return storage


def _trained_agent() -> PPO:
    agent = PPO(24, 4, _config(), seed=3)
    agent.update(_rollout(agent, seed=0))  # Adam moments, a moved lr and a used generator
    return agent


def test_resume_gives_identical_next_update(tmp_path):
    agent = _trained_agent()
    save_agent(tmp_path / "policy.pt", agent, Role.PURSUER, frames=64)
    resumed = agent_from_checkpoint(load_checkpoint(tmp_path / "policy.pt"))
    assert resumed.learning_rate == agent.learning_rate
    for _ in range(2):  # the next rollouts sample the same actions and give the same updates
        stats = agent.update(_rollout(agent, seed=1))
        resumed_stats = resumed.update(_rollout(resumed, seed=1))
        assert stats == resumed_stats
    for original, loaded in zip(agent.model.state_dict().values(), resumed.model.state_dict().values(),
                                strict=True):
        assert torch.equal(original, loaded)


def test_policy_only_warm_start_resets_optimizer(tmp_path):
    agent = _trained_agent()
    save_agent(tmp_path / "policy.pt", agent, Role.EVADER)
    loaded = agent_from_checkpoint(load_checkpoint(tmp_path), optimizer=False)
    assert loaded.learning_rate == _config().learning_rate
    assert not loaded.optimizer.state_dict()["state"]
    assert torch.equal(loaded.model.actor[0].weight, agent.model.actor[0].weight)
    assert torch.equal(loaded.model.normalizer.mean, agent.model.normalizer.mean)


@pytest.mark.filterwarnings("ignore:`torch.jit.load` is deprecated:DeprecationWarning")
def test_exports_match_torch(tmp_path):
    agent = _trained_agent()
    actor = DeterministicActor(agent.model)
    obs = torch.randn(33, 24) * 3
    with torch.no_grad():
        expected = actor(obs).numpy()
    assert np.abs(expected).max() <= 1.0
    export_onnx(actor, tmp_path / "policy.onnx")
    export_torchscript(actor, tmp_path / "policy.ts")
    assert not list(tmp_path.glob("*.data"))  # one self-contained ONNX file
    onnx_policy = OnnxPolicy(tmp_path / "policy.onnx", Role.PURSUER)
    np.testing.assert_allclose(onnx_policy.act(obs.numpy()), expected, rtol=0, atol=1e-5)
    np.testing.assert_allclose(onnx_policy.act(obs.numpy()[:1]), expected[:1], rtol=0, atol=1e-5)
    scripted = torch.jit.load(str(tmp_path / "policy.ts"))
    np.testing.assert_allclose(scripted(obs).detach().numpy(), expected, rtol=0, atol=1e-5)
    np.testing.assert_allclose(scripted(obs[:5]).detach().numpy(), expected[:5], rtol=0, atol=1e-5)
    assert isinstance(onnx_policy, Policy)


def test_load_policy_file_or_folder_and_role_check(tmp_path):
    agent = _trained_agent()
    save_agent(tmp_path / "run" / "policy.pt", agent, Role.PURSUER, name="p0")
    from_file = load_policy(tmp_path / "run" / "policy.pt")
    from_folder = load_policy(tmp_path / "run", role="pursuer")
    assert isinstance(from_file, NeuralPolicy) and isinstance(from_file, Policy)
    assert from_file.role is Role.PURSUER and from_file.name == "p0"
    obs = np.random.default_rng(0).normal(size=(10, 24)).astype(np.float32)
    actions = from_file.act(obs)
    assert isinstance(actions, np.ndarray) and actions.shape == (10, 4) and actions.dtype == np.float32
    np.testing.assert_array_equal(actions, from_folder.act(obs))
    torch_actions = from_file.act(torch.from_numpy(obs))
    assert isinstance(torch_actions, torch.Tensor)
    np.testing.assert_allclose(torch_actions.numpy(), actions, atol=1e-6)
    with pytest.raises(ConfigError, match="pursuer policy"):
        load_policy(tmp_path / "run", role="evader")
    with pytest.raises(ConfigError, match="does not exist"):
        load_policy(tmp_path / "missing")
    with pytest.raises(ValueError, match="expected observations"):
        from_file.act(obs[:, :10])


def test_foreign_file_is_rejected(tmp_path):
    torch.save({"weights": torch.zeros(3)}, tmp_path / "policy.pt")
    with pytest.raises(ConfigError, match="not a skyduel PPO checkpoint"):
        load_checkpoint(tmp_path / "policy.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    with pytest.raises(ConfigError, match="not a readable"):
        load_checkpoint(tmp_path / "junk.pt")


@pytest.mark.cuda
@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")
def test_neural_policy_on_cuda_matches_cpu(tmp_path):
    agent = _trained_agent()
    save_agent(tmp_path / "policy.pt", agent, Role.PURSUER)
    cpu, cuda = load_policy(tmp_path), load_policy(tmp_path, device="cuda")
    obs = torch.randn(64, 24)
    np.testing.assert_allclose(cuda.act(obs.cuda()).cpu().numpy(), cpu.act(obs).numpy(), atol=1e-5)
    np.testing.assert_allclose(cuda.act(obs.numpy()), cpu.act(obs.numpy()), atol=1e-5)
