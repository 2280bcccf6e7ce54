"""PPO maths: the KL rule, the exact Gaussian KL, the clipped surrogate and value losses, one update."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from skyduel.oracles.ppo import PPO, PPOConfig, RolloutStorage
from skyduel.oracles.ppo.algorithm import (
    adapt_learning_rate,
    clipped_surrogate_loss,
    gaussian_kl,
    value_loss,
)


def test_kl_rule_steps_and_clamps():
    assert adapt_learning_rate(1e-3, kl=0.05, desired_kl=0.016) == pytest.approx(1e-3 / 1.5)
    assert adapt_learning_rate(1e-3, kl=0.001, desired_kl=0.016) == pytest.approx(1.5e-3)
    assert adapt_learning_rate(1e-3, kl=0.016, desired_kl=0.016) == 1e-3  # inside the band
    assert adapt_learning_rate(1e-3, kl=0.0, desired_kl=0.016) == 1e-3  # zero KL leaves it (rsl_rl)
    assert adapt_learning_rate(1.2e-5, kl=1.0, desired_kl=0.016) == 1e-5
    assert adapt_learning_rate(8e-3, kl=1e-6, desired_kl=0.016) == 1e-2


def test_gaussian_kl_matches_torch():
    generator = torch.Generator().manual_seed(0)
    mean_old, mean_new = torch.randn(6, 4, generator=generator), torch.randn(6, 4, generator=generator)
    std_old = torch.rand(6, 4, generator=generator) + 0.2
    std_new = torch.rand(6, 4, generator=generator) + 0.2
    expected = torch.distributions.kl_divergence(torch.distributions.Normal(mean_old, std_old),
                                                 torch.distributions.Normal(mean_new, std_new)).sum(-1)
    torch.testing.assert_close(gaussian_kl(mean_old, std_old, mean_new, std_new), expected)
    assert gaussian_kl(mean_old, std_old, mean_old, std_old).abs().max() < 1e-6


@pytest.mark.parametrize(("ratio", "advantage", "expected"), [
    (1.5, 1.0, -1.2),   # positive advantage: gain capped at 1 + clip
    (0.5, 1.0, -0.5),   # positive advantage, ratio down: unclipped (pessimistic) term
    (1.5, -1.0, 1.5),   # negative advantage, ratio up: unclipped
    (0.5, -1.0, 0.8),   # negative advantage, ratio down: capped at 1 - clip
    (1.1, 2.0, -2.2),   # inside the clip range: plain ratio x advantage
])
def test_clipped_surrogate(ratio, advantage, expected):
    log_probs = torch.log(torch.tensor([ratio]))
    loss = clipped_surrogate_loss(log_probs, torch.zeros(1), torch.tensor([advantage]), clip=0.2)
    assert loss.item() == pytest.approx(expected, rel=1e-6)


def test_value_loss_clipping():
    returns = torch.tensor([1.0])
    # moved from 0 to 1: the clipped value stops at 0.2, the pessimistic max keeps (0.2 - 1)^2
    assert value_loss(torch.tensor([1.0]), torch.zeros(1), returns, clip=0.2).item() == pytest.approx(0.64)
    # moved away from the return: the unclipped error dominates
    assert value_loss(torch.tensor([-1.0]), torch.zeros(1), returns, clip=0.2).item() == pytest.approx(4.0)
    assert value_loss(torch.tensor([1.0]), torch.zeros(1), returns, clip=None).item() == pytest.approx(0.0)


def _filled_storage(agent: PPO, steps: int = 4, games: int = 16, seed: int = 0) -> RolloutStorage:
    generator = torch.Generator().manual_seed(seed)
    storage = RolloutStorage(steps, games, agent.model.obs_size, agent.model.action_size)
    for _ in range(steps):
        obs = torch.randn(games, agent.model.obs_size, generator=generator)
        step = agent.act(obs)
        storage.add(obs, step["actions"], step["log_probs"], step["values"], step["action_means"],
                    step["action_stds"], torch.randn(games, generator=generator),
                    torch.rand(games, generator=generator) < 0.1, torch.zeros(games, dtype=torch.bool),
                    torch.zeros(games))
    storage.compute_returns(torch.zeros(games), 0.99, 0.95)
    return storage


@pytest.mark.parametrize(("desired_kl", "factor"), [(10.0, 1.5), (1e-12, 1 / 1.5)])
def test_learning_rate_adapts_once_per_mini_batch(desired_kl, factor):
    config = PPOConfig(actor_hidden=(16,), critic_hidden=(16,), learning_rate=1e-4, desired_kl=desired_kl,
                       num_epochs=1, num_mini_batches=4, num_envs=16, rollout_steps=4)
    agent = PPO(24, 4, config, seed=1)
    stats = agent.update(_filled_storage(agent))
    # the first mini-batch sees the rollout policy itself (KL = 0, no change); each later one moves lr once
    assert agent.learning_rate == pytest.approx(1e-4 * factor ** 3)
    assert stats["policy/learning_rate"] == agent.learning_rate
    assert agent.optimizer.param_groups[0]["lr"] == agent.learning_rate


def test_update_changes_parameters_and_reports_finite_stats():
    config = PPOConfig(actor_hidden=(16,), critic_hidden=(16,), num_envs=16, rollout_steps=4,
                       num_mini_batches=2, num_epochs=2)
    agent = PPO(24, 4, config, seed=2)
    before = [parameter.detach().clone() for parameter in agent.model.parameters()]
    stats = agent.update(_filled_storage(agent))
    assert all(torch.isfinite(torch.tensor(value)) for value in stats.values())
    changed = [not torch.equal(old, new) for old, new in zip(before, agent.model.parameters(), strict=True)]
    assert all(changed)


def test_same_seed_same_agent_and_samples():
    config = dataclasses.replace(PPOConfig.cpu(), num_envs=8)
    first, second = PPO(24, 4, config, seed=5), PPO(24, 4, config, seed=5)
    other = PPO(24, 4, config, seed=6)
    obs = torch.ones(8, 24)
    torch.testing.assert_close(first.act(obs)["actions"], second.act(obs)["actions"], rtol=0, atol=0)
    assert not torch.equal(first.model.actor[0].weight, other.model.actor[0].weight)


def _with(config: PPOConfig, **options) -> PPOConfig:
    """``config`` with update options set whether or not PPOConfig declares them yet (PPO uses getattr)."""
    declared = {field.name for field in dataclasses.fields(config)}
    config = dataclasses.replace(config, **{key: value for key, value in options.items() if key in declared})
    for key, value in options.items():
        if key not in declared:
            object.__setattr__(config, key, value)
    return config


def _textbook_update(agent: PPO, optimizer: torch.optim.Optimizer, storage: RolloutStorage) -> dict:
    """The update written plainly (torch.distributions.Normal, the model's own normalizing forward per
    mini-batch, per-parameter Adam, one .item() per statistic): the reference the fast update must equal."""
    config = agent.config
    data = storage.flat()
    advantages = (data["advantages"] - data["advantages"].mean()) / (data["advantages"].std() + 1e-8)
    batch_size = advantages.shape[0] // config.num_mini_batches
    order = torch.randperm(config.num_mini_batches * batch_size, generator=agent.generator)
    names = ("loss/surrogate", "loss/value", "loss/entropy", "policy/kl", "policy/clip_fraction")
    sums = dict.fromkeys(names, 0.0)
    count = 0
    for _ in range(config.num_epochs):
        for start in range(0, config.num_mini_batches * batch_size, batch_size):
            index = order[start:start + batch_size]
            batch = {key: value[index] for key, value in data.items()}
            distribution = agent.model.distribution(batch["obs"])
            log_probs = distribution.log_prob(batch["actions"]).sum(dim=-1)
            entropy = distribution.entropy().sum(dim=-1).mean()
            values = agent.model.value(batch["obs"])
            with torch.no_grad():
                kl = float(gaussian_kl(batch["action_means"], batch["action_stds"], distribution.mean,
                                       distribution.stddev).mean())
                clip_fraction = float(((torch.exp(log_probs - batch["log_probs"]) - 1.0).abs() > config.clip)
                                      .float().mean())
            agent.learning_rate = adapt_learning_rate(agent.learning_rate, kl, config.desired_kl)
            for group in optimizer.param_groups:
                group["lr"] = agent.learning_rate
            surrogate = clipped_surrogate_loss(log_probs, batch["log_probs"], advantages[index], config.clip)
            critic = value_loss(values, batch["values"], batch["returns"], config.clip)
            loss = surrogate + config.value_coef * critic - config.entropy_coef * entropy
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(agent.model.parameters(), config.max_grad_norm)
            optimizer.step()
            for key, value in zip(sums, (surrogate.item(), critic.item(), entropy.item(), kl, clip_fraction),
                                  strict=True):
                sums[key] += value
            count += 1
    return {key: value / count for key, value in sums.items()}


def _update_config(**options) -> PPOConfig:
    config = PPOConfig(actor_hidden=(16, 16), critic_hidden=(16, 16), learning_rate=1e-3, num_envs=32,
                       rollout_steps=4, num_mini_batches=4, num_epochs=3)
    return _with(config, **options)


def _run_updates(agent: PPO, update, rollouts: int = 2) -> list[dict]:
    """``update`` on ``rollouts`` seeded rollouts, folding each into the normalizer as the trainer does."""
    stats = []
    for seed in range(rollouts):
        storage = _filled_storage(agent, steps=4, games=32, seed=seed)
        storage.obs.mul_(3.0).add_(1.0)  # give the normalizer something to do
        stats.append(update(storage))
        agent.model.update_normalizer(storage.obs)
    return stats


def test_update_equals_the_textbook_update_bit_for_bit():
    fast = PPO(24, 4, _update_config(fused_optimizer=False, compile_update=False), seed=3)
    reference = PPO(24, 4, _update_config(), seed=3)
    # torch's default Adam on CPU: the per-parameter loop
    optimizer = torch.optim.Adam(reference.model.parameters(), lr=reference.learning_rate)
    fast_stats = _run_updates(fast, fast.update)
    reference_stats = _run_updates(reference, lambda storage: _textbook_update(reference, optimizer, storage))
    for mine, theirs in zip(fast_stats, reference_stats, strict=True):
        assert {key: mine[key] for key in theirs} == theirs
    for (name, mine), theirs in zip(fast.model.state_dict().items(), reference.model.state_dict().values(),
                                    strict=True):
        assert torch.equal(mine, theirs), name
    assert fast.learning_rate == reference.learning_rate


def _assert_agree(first: PPO, second: PPO, first_stats: list[dict], second_stats: list[dict]) -> None:
    """Float rounding only: the same learning-rate path, stats and weights equal to a tight tolerance."""
    assert first.learning_rate == second.learning_rate
    for mine, theirs in zip(first_stats, second_stats, strict=True):
        assert mine.keys() == theirs.keys()
        for key in mine:
            assert mine[key] == pytest.approx(theirs[key], rel=1e-4, abs=1e-6), key
    for (name, mine), theirs in zip(first.model.state_dict().items(), second.model.state_dict().values(),
                                    strict=True):
        torch.testing.assert_close(mine, theirs, rtol=1e-4, atol=1e-5, msg=name)


def test_fused_adam_agrees_with_the_default_update():
    plain = PPO(24, 4, _update_config(fused_optimizer=False), seed=4)
    fused = PPO(24, 4, _update_config(fused_optimizer=True), seed=4)
    assert fused.optimizer.param_groups[0]["fused"]
    _assert_agree(plain, fused, _run_updates(plain, plain.update), _run_updates(fused, fused.update))


def test_loaded_optimizer_state_keeps_this_agents_adam_kernel():
    plain = PPO(24, 4, _update_config(fused_optimizer=False), seed=4)
    _run_updates(plain, plain.update, rollouts=1)
    fused = PPO(24, 4, _update_config(fused_optimizer=True), seed=4)
    fused.load_state_dict(plain.state_dict())
    group = fused.optimizer.param_groups[0]
    assert group["fused"] and not group["foreach"]
    _run_updates(fused, fused.update, rollouts=1)  # the fused kernel accepts the loop's state


def test_compile_failure_falls_back_to_eager(monkeypatch):
    from skyduel.oracles.ppo import algorithm

    def broken_compile(*args, **kwargs):
        raise RuntimeError("no C++ compiler")

    monkeypatch.setattr(algorithm, "_COMPILED_LOSSES", None)
    monkeypatch.setattr(torch, "compile", broken_compile)
    eager = PPO(24, 4, _update_config(compile_update=False), seed=5)
    fallback = PPO(24, 4, _update_config(compile_update=True), seed=5)
    eager_stats = _run_updates(eager, eager.update, rollouts=1)
    with pytest.warns(RuntimeWarning, match="torch.compile of the PPO loss failed"):
        fallback_stats = _run_updates(fallback, fallback.update, rollouts=1)
    assert fallback_stats == eager_stats
    assert all(torch.equal(mine, theirs) for mine, theirs in
               zip(eager.model.state_dict().values(), fallback.model.state_dict().values(), strict=True))


@pytest.mark.slow
def test_compiled_update_agrees_with_eager():
    eager = PPO(24, 4, _update_config(compile_update=False), seed=6)
    compiled = PPO(24, 4, _update_config(compile_update=True), seed=6)
    eager_stats = _run_updates(eager, eager.update)
    compiled_stats = _run_updates(compiled, compiled.update)
    from skyduel.oracles.ppo import algorithm
    if algorithm.compiled_ppo_losses().failed:
        pytest.skip("torch.compile does not run on this machine")
    _assert_agree(eager, compiled, eager_stats, compiled_stats)


def _compiled_weights(seed: int) -> tuple[bool, list[torch.Tensor]]:
    """In a fresh process: two compiled updates of a seeded agent; (compile failed?, the weights)."""
    from skyduel.oracles.ppo import algorithm

    torch.set_num_threads(1)
    agent = PPO(24, 4, _update_config(compile_update=True), seed=seed)
    _run_updates(agent, agent.update)
    return algorithm.compiled_ppo_losses().failed, [t.clone() for t in agent.model.state_dict().values()]


def test_a_compiled_update_gives_the_same_weights_in_every_process(tmp_path, monkeypatch):
    """The quick default compiles its update: a fresh worker process compiling on its own (an empty
    inductor cache of its own) must train the same seed to the same weights bit for bit as this process
    (the two-worker run equals the one-worker run). One fresh compile, not two at once: each costs ~25 s of
    a core."""
    import concurrent.futures
    import multiprocessing

    monkeypatch.setenv("TORCHINDUCTOR_CACHE_DIR", str(tmp_path / "inductor"))  # read by the child's torch
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        failed, theirs = pool.submit(_compiled_weights, 7).result()
    if failed:
        pytest.skip("torch.compile does not run on this machine")
    mine = _compiled_weights(7)[1]
    assert any((tmp_path / "inductor").iterdir()), "the worker did not compile into its own cache"
    assert all(torch.equal(a, b) for a, b in zip(mine, theirs, strict=True))
    from skyduel.oracles.ppo import algorithm
    assert torch._dynamo.config.recompile_limit >= algorithm.RECOMPILE_LIMIT


def _compiled_weights_after_other_shapes(seed: int) -> tuple[bool, list[torch.Tensor]]:
    """In a fresh process: nine other networks' compiled updates first (past dynamo's default recompile
    limit of 8), then ``_compiled_weights(seed)``."""
    torch.set_num_threads(1)
    for hidden in range(17, 26):
        agent = PPO(24, 4, _update_config(compile_update=True, actor_hidden=(hidden, hidden),
                                          critic_hidden=(hidden, hidden)), seed=1)
        _run_updates(agent, agent.update, rollouts=1)
    return _compiled_weights(seed)


@pytest.mark.slow
def test_a_worker_that_compiled_many_shapes_trains_a_seed_as_a_fresh_one_does():
    """Past dynamo's recompile limit a new shape would run eagerly (other roundings): a long-lived worker
    (many networks trained before) must still give the fresh process's weights bit for bit. ~10 compiles."""
    import concurrent.futures
    import multiprocessing

    spawn = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=spawn) as pool:
        failed, fresh = pool.submit(_compiled_weights, 7).result()
    if failed:
        pytest.skip("torch.compile does not run on this machine")
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=spawn) as pool:  # another fresh process
        seasoned = pool.submit(_compiled_weights_after_other_shapes, 7).result()[1]
    assert all(torch.equal(a, b) for a, b in zip(fresh, seasoned, strict=True))


def test_bfloat16_hidden_layers_keep_float32_outputs_and_gradients():
    from skyduel.oracles.ppo.networks import mlp, mlp_forward

    torch.manual_seed(0)
    network = mlp(24, (64, 64), 4)
    x = torch.randn(256, 24)
    exact = network(x)
    mixed = mlp_forward(network, x, torch.bfloat16)
    assert mixed.dtype == torch.float32 and mlp_forward(network, x) is not None
    assert torch.equal(mlp_forward(network, x), exact)  # no dtype: the plain float32 network
    # bfloat16 keeps 8 significant bits: the outputs agree to about a percent of their spread, not exactly
    error = (mixed - exact).abs().max() / exact.std()
    assert 0.0 < error < 0.05
    mixed.square().sum().backward()
    assert all(parameter.grad is not None and parameter.grad.dtype == torch.float32
               and parameter.grad.abs().sum() > 0 for parameter in network.parameters())


def test_a_bfloat16_update_moves_the_weights_as_the_float32_one_does():
    exact = PPO(24, 4, _update_config(), seed=7)
    mixed = PPO(24, 4, _update_config(update_precision="bfloat16"), seed=7)
    start = [parameter.detach().clone() for parameter in exact.model.parameters()]
    # on-policy rollouts (the observations the actions were sampled on), as the trainer's are
    exact.update(_filled_storage(exact, steps=4, games=32))
    mixed.update(_filled_storage(mixed, steps=4, games=32))
    exact_step = torch.cat([(new.detach() - old).flatten() for old, new in
                            zip(start, exact.model.parameters(), strict=True)])
    mixed_step = torch.cat([(new.detach() - old).flatten() for old, new in
                            zip(start, mixed.model.parameters(), strict=True)])
    assert not torch.equal(exact_step, mixed_step)  # the option does change the arithmetic
    cosine = torch.nn.functional.cosine_similarity(exact_step, mixed_step, dim=0)
    assert cosine > 0.98
    assert mixed_step.norm() == pytest.approx(float(exact_step.norm()), rel=0.05)


def test_a_bfloat16_update_starts_from_ratio_one_and_zero_kl():
    """Recomputed in the update's precision, the rollout policy's log-probs give the first mini-batch a
    ratio of 1 (no clipping) and a KL of 0; the float32 rollout's own log-probs do not, on a low-noise
    actor whose action mean bfloat16 rounding moves by a measurable KL."""
    from skyduel.oracles.ppo.algorithm import _STAT_NAMES, _pack_rollout, ppo_losses

    config = _update_config(update_precision="bfloat16", init_std=0.05, num_mini_batches=1)
    agent = PPO(24, 4, config, seed=8)
    storage = _filled_storage(agent, steps=4, games=32)
    data = storage.flat()
    obs = agent.model.normalized(data["obs"])
    arguments = (config.clip, config.clip, config.value_coef, config.entropy_coef)

    def first_step_stats(rollout: dict) -> torch.Tensor:
        with torch.no_grad():
            return ppo_losses(agent.model, obs, _pack_rollout(rollout, rollout["advantages"]), *arguments,
                              hidden_bfloat16=True)[1]

    recomputed = first_step_stats({**data, **agent.rollout_policy_in_update_precision(obs, data["actions"])})
    as_sampled = first_step_stats(data)
    kl, clip_fraction = _STAT_NAMES.index("policy/kl"), _STAT_NAMES.index("policy/clip_fraction")
    assert abs(float(recomputed[kl])) < 1e-6 and float(recomputed[clip_fraction]) == 0.0
    assert float(as_sampled[kl]) > 1e-5
