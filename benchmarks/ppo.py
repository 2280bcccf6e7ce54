"""Benchmark of the PPO oracle: rollout and update frames/s for the ``cpu`` and ``paper`` presets.

Rollout = learner act + game step against a handcrafted opponent (``OpponentMixtureEnv``); update = the
PPO epochs x mini-batches on one rollout. Per-frame update cost does not depend much on the rollout size,
so ``--paper-envs`` (default 1024) shrinks the paper preset's 6144-game rollout to keep the run short.
``--learning`` also runs the learning checks of the slow tests (hover pursuer, evader vs FRPN) and prints
frames, wall time and whole-loop frames/s. Run:
``OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/ppo.py [--cuda] [--learning]``
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import time

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import torch

from skyduel.oracles.ppo import PPO, PPOConfig, RolloutStorage, Trainer, preset


def _mixture_env(config: PPOConfig, role: str, opponent: str, seed: int = 0):
    """The training env of ``role`` against the registered policy ``opponent``."""
    from skyduel.game import OpponentMixtureEnv, PursuitEvasionEnv
    from skyduel.oracles import make_policy

    device = torch.device(config.device)
    backend = "numpy" if device.type == "cpu" else "torch"
    game = PursuitEvasionEnv(config.num_envs, None, seed, backend=backend, device=str(device))
    return OpponentMixtureEnv(game, role, [make_policy(opponent, config.num_envs, None, seed + 1)], [1.0])


def rollout_rate(config: PPOConfig, rollouts: int = 3) -> float:
    """Learner frames/s of collecting rollouts (act + game step + bookkeeping), pursuer vs hover."""
    agent = PPO(24, 4, config, seed=0)
    trainer = Trainer(_mixture_env(config, "pursuer", "hover"), agent, "pursuer", env_seed=0, progress=False)
    trainer._reset()
    trainer._rollout()  # warm-up
    start = time.perf_counter()
    for _ in range(rollouts):
        trainer._rollout()
    return rollouts * config.frames_per_rollout / (time.perf_counter() - start)


def update_rate(config: PPOConfig) -> float:
    """Learner frames/s of one PPO update (epochs x mini-batches) on a synthetic rollout."""
    agent = PPO(24, 4, config, seed=0)
    generator = torch.Generator(device=agent.device).manual_seed(0)
    steps, games = config.rollout_steps, config.num_envs
    storage = RolloutStorage(steps, games, 24, 4, agent.device)
    for _ in range(steps):
        obs = torch.randn(games, 24, generator=generator, device=agent.device)
        step = agent.act(obs)
        storage.add(obs, step["actions"], step["log_probs"], step["values"], step["action_means"],
                    step["action_stds"], torch.randn(games, device=agent.device),
                    torch.zeros(games, dtype=torch.bool, device=agent.device),
                    torch.zeros(games, dtype=torch.bool, device=agent.device),
                    torch.zeros(games, device=agent.device))
    storage.compute_returns(torch.zeros(games, device=agent.device), config.gamma, config.lam)
    agent.update(storage)  # warm-up: the first optimizer step pays one-time imports and allocations
    if agent.device.type == "cuda":
        torch.cuda.synchronize()
    start = time.perf_counter()
    agent.update(storage)
    if agent.device.type == "cuda":
        torch.cuda.synchronize()
    return config.frames_per_rollout / (time.perf_counter() - start)


def learning_checks(pursuer_frames: int, evader_frames: int) -> None:
    """Train the slow tests' two oracles with the cpu preset and print frames, time and win rates."""
    from skyduel.oracles import make_policy
    from skyduel.oracles.ppo import PPOOracle
    from skyduel.oracles.ppo.evaluation import outcome_rates, play_games

    for role, trainer_opponent, eval_opponent in (("pursuer", "trajectories", "hover"),
                                                  ("evader", "frpn", "frpn")):
        frames = pursuer_frames if role == "pursuer" else evader_frames
        config = dataclasses.replace(preset("cpu"), frames=frames)
        oracle = PPOOracle(config, progress=False, tensorboard=False)
        start = time.perf_counter()
        policy = oracle.best_response(role, [make_policy(trainer_opponent, config.num_envs, None, 1)], [1.0],
                                      seed=0)
        elapsed = time.perf_counter() - start
        opponent = make_policy(eval_opponent, 256, None, 7)
        games = play_games(policy, opponent, 256, seed=7) if role == "pursuer" else \
            play_games(opponent, policy, 256, seed=7)
        rates = outcome_rates(games)
        frames_done = oracle.last_trainer.frames
        print(f"learning {role} vs {trainer_opponent}: {frames_done} frames in {elapsed:.0f} s "
              f"({frames_done / elapsed:.0f} game-frames/s whole loop); eval vs {eval_opponent} "
              f"(256 games): capture {rates['capture']:.3f}, pursuer win {rates['pursuer_win']:.3f}, "
              f"evader win {rates['evader_win']:.3f}")


def main() -> None:
    """Print the rates for both presets (and CUDA when asked and available)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--paper-envs", type=int, default=1024, help="games in the paper preset's rollout")
    parser.add_argument("--cuda", action="store_true", help="also measure on CUDA (full paper preset)")
    parser.add_argument("--learning", action="store_true", help="also run the learning checks")
    parser.add_argument("--pursuer-frames", type=int, default=8_000_000)
    parser.add_argument("--evader-frames", type=int, default=14_000_000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, torch "
          f"{torch.__version__}, 1 torch thread (timings on a shared machine are noisy)")
    paper = dataclasses.replace(preset("paper"), num_envs=args.paper_envs)
    cases = [("cpu", preset("cpu")), ("paper", paper)]
    if args.cuda and torch.cuda.is_available():
        cases += [("cpu@cuda", dataclasses.replace(preset("cpu"), device="cuda")),
                  ("paper@cuda", dataclasses.replace(preset("paper"), device="cuda"))]
    for name, config in cases:
        rollout = rollout_rate(config)
        update = update_rate(config)
        whole = 1.0 / (1.0 / rollout + 1.0 / update)
        print(f"{name:>10}: {config.num_envs} games x {config.rollout_steps} steps, "
              f"nets {config.actor_hidden}: rollout {rollout:,.0f} frames/s, "
              f"update {update:,.0f} frames/s ({1e6 / update:.0f} us/frame), "
              f"whole loop ~{whole:,.0f} frames/s -> 50M frames in {50e6 / whole / 3600:.1f} h")
    if args.learning:
        learning_checks(args.pursuer_frames, args.evader_frames)


if __name__ == "__main__":
    main()
