"""Benchmark of the PPO oracle: the update's FLOP accounting, whole-loop rates, and per-preset rates.

- Update (``cpu`` preset): us/frame, matmul FLOPs/frame counted analytically (``update_flops_per_frame``
  states the convention), the FLOP/s that gives, and its ratio to the FLOP/s of the update's own matmuls
  (``torch.addmm`` / ``torch.matmul`` at the mini-batch x width shapes) measured in the same process on
  one thread. Both are thread-CPU times, so the ratio holds on a loaded machine; wall times there are
  lower bounds. The ``bfloat16`` row (``update_precision = "bfloat16"``, compiled) is also given as a
  ratio to the same matmuls in bfloat16. ``--variants`` compares the update options (fused Adam,
  torch.compile, bfloat16 hidden layers, fewer mini-batches).
- Whole loop (rollout + update, ``Trainer.learn``, pursuer vs trajectories, ``cpu`` preset): frames/s of
  one learner process, then of two spawned learner processes at once (one torch thread each): what two
  workers give on two cores. Update and loop are measured eagerly and with the update compiled
  (``compile_update``, as in the quick default; the compile happens in the untimed warm-up).
- Per preset: rollout (act + game step against a handcrafted opponent) and update frames/s. Per-frame
  update cost does not depend much on the rollout size, so ``--paper-envs`` (default 1024) shrinks the
  paper preset's 6144-game rollout to keep the run short.

- In run vs lone learner (``--in-run``): each role's generation-0 best response of the quick default
  trained the way ``skyduel run --workers 2`` trains it (``QuadrotorWorld.train``: the imitation pursuer's
  DAgger and kickstart, 16 scored checkpoints, two finalists), both roles at once in two spawned
  processes, then the same roles, shapes, opponents and frames the way ``skyduel train`` trains them
  (``PPOOracle.best_response`` without selection), two at once: frames/s of each over the whole call and
  in rollouts and updates alone, their ratio, and the share of the in-run call spent scoring checkpoints
  (``benchmarks/generation_profile.py`` has the full breakdown). ``--in-run-frames`` shrinks the budget
  (the scoring's games stay, so its share grows).

``--learning`` also runs the learning checks of the slow tests (hover pursuer, evader vs FRPN). Run:
``OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/ppo.py [--variants] [--cuda]
[--learning] [--in-run [--in-run-frames N]]``
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import os
import platform
import statistics
import time
from typing import Any

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import torch

from skyduel.game.env import ACTION_DIM as ACTION_SIZE
from skyduel.game.observation import OBS_DIM as OBS_SIZE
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
    agent = PPO(OBS_SIZE, ACTION_SIZE, config, seed=0)
    trainer = Trainer(_mixture_env(config, "pursuer", "hover"), agent, "pursuer", env_seed=0, progress=False)
    trainer._reset()
    trainer._rollout()  # warm-up
    start = time.perf_counter()
    for _ in range(rollouts):
        trainer._rollout()
    return rollouts * config.frames_per_rollout / (time.perf_counter() - start)


def synthetic_storage(agent: PPO, seed: int = 0) -> RolloutStorage:
    """A filled rollout of the agent's config shape: random observations, the agent's own actions."""
    config = agent.config
    generator = torch.Generator(device=agent.device).manual_seed(seed)
    steps, games = config.rollout_steps, config.num_envs
    storage = RolloutStorage(steps, games, OBS_SIZE, ACTION_SIZE, agent.device)
    for _ in range(steps):
        obs = torch.randn(games, OBS_SIZE, generator=generator, device=agent.device)
        step = agent.act(obs)
        storage.add(obs, step["actions"], step["log_probs"], step["values"], step["action_means"],
                    step["action_stds"], torch.randn(games, generator=generator, device=agent.device),
                    torch.zeros(games, dtype=torch.bool, device=agent.device),
                    torch.zeros(games, dtype=torch.bool, device=agent.device),
                    torch.zeros(games, device=agent.device))
    storage.compute_returns(torch.zeros(games, device=agent.device), config.gamma, config.lam)
    return storage


def _sync(device: torch.device) -> None:
    """Wait for queued CUDA work (no-op on CPU)."""
    if device.type == "cuda":
        torch.cuda.synchronize()


def update_cost(config: PPOConfig, updates: int = 3) -> dict[str, float]:
    """Per-frame cost of the PPO update (median of ``updates`` after one warm-up): wall and thread-CPU
    microseconds per frame, and the warm-up's wall seconds (one-time allocations, torch.compile)."""
    agent = PPO(OBS_SIZE, ACTION_SIZE, config, seed=0)
    storage = synthetic_storage(agent)
    start = time.perf_counter()
    agent.update(storage)
    _sync(agent.device)
    warm_up_s = time.perf_counter() - start
    walls, cpus = [], []
    for _ in range(updates):
        wall, cpu = time.perf_counter(), time.thread_time()
        agent.update(storage)
        _sync(agent.device)
        walls.append(time.perf_counter() - wall)
        cpus.append(time.thread_time() - cpu)
    frames = config.frames_per_rollout
    return {"wall_us": 1e6 * statistics.median(walls) / frames,
            "cpu_us": 1e6 * statistics.median(cpus) / frames, "warm_up_s": warm_up_s}


def update_rate(config: PPOConfig) -> float:
    """Learner frames/s of one PPO update (epochs x mini-batches) on a synthetic rollout (wall clock)."""
    return 1e6 / update_cost(config, updates=1)["wall_us"]


def layer_shapes(config: PPOConfig) -> list[tuple[int, int, bool]]:
    """(in, out, is first layer) of every Linear layer of the actor and the critic."""
    shapes = []
    for hidden, outputs in ((config.actor_hidden, ACTION_SIZE), (config.critic_hidden, 1)):
        pairs = itertools.pairwise((OBS_SIZE, *hidden, outputs))
        shapes += [(inputs, width, index == 0) for index, (inputs, width) in enumerate(pairs)]
    return shapes


def update_flops_per_frame(config: PPOConfig) -> int:
    """Matmul FLOPs of the update per rollout frame (multiply + add = 2 FLOPs).

    Per Linear layer (in, out) and sample: forward 2 in out; backward 2 in out for the weight gradient plus
    2 in out for the input gradient, except the first layer's (the observation needs no gradient), i.e.
    backward ~ 2 x forward. Times ``num_epochs`` (each frame is in one mini-batch per epoch). Bias adds,
    activations, the loss and Adam (O(width) per sample or per parameter) are not counted.
    """
    total = 0
    for inputs, outputs, first in layer_shapes(config):
        total += 2 * inputs * outputs * (2 if first else 3)
    return total * config.num_epochs


def _mini_batch_matmuls(config: PPOConfig, generator: torch.Generator,
                        dtype: torch.dtype = torch.float32) -> list[tuple[Any, int]]:
    """The update's matmuls of one mini-batch step as (thunk, FLOPs): forward addmm, input- and
    weight-gradient mm, at the mini-batch x width shapes, on fresh operands of ``dtype``."""
    batch = config.frames_per_rollout // config.num_mini_batches
    work = []
    for inputs, outputs, first in layer_shapes(config):
        x = torch.randn(batch, inputs, generator=generator).to(dtype)
        weight = torch.randn(outputs, inputs, generator=generator).to(dtype)
        bias = torch.randn(outputs, generator=generator).to(dtype)
        grad = torch.randn(batch, outputs, generator=generator).to(dtype)
        flops = 2 * batch * inputs * outputs
        work.append((lambda b=bias, x=x, w=weight: torch.addmm(b, x, w.t()), flops))
        work.append((lambda g=grad, x=x: torch.matmul(g.t(), x), flops))
        if not first:
            work.append((lambda g=grad, w=weight: torch.matmul(g, w), flops))
    return work


def _matmuls_flops(work: list[tuple[Any, int]], repeats: int) -> float:
    """Thread-CPU FLOP/s of ``work`` (thunk, FLOPs) run back to back, best of ``repeats`` after a warm-up."""
    flops = sum(count for _, count in work)
    for thunk, _ in work:
        thunk()
    best = math.inf
    for _ in range(repeats):
        cpu = time.thread_time()
        for thunk, _ in work:
            thunk()
        best = min(best, time.thread_time() - cpu)
    return flops / best


def matmul_limit(config: PPOConfig, repeats: int = 20) -> dict[str, float]:
    """Thread-CPU FLOP/s of the update's own matmuls run back to back (the update's ceiling if nothing
    else cost time), in float32 and in bfloat16 (the ceiling of ``update_precision = "bfloat16"``, whose
    output layers stay float32, so its real ceiling lies between the two), and of one square-ish
    3072 x 128 x 128 addmm for reference; best of ``repeats``."""
    generator = torch.Generator().manual_seed(0)
    limit = _matmuls_flops(_mini_batch_matmuls(config, generator), repeats)
    bfloat16 = _matmuls_flops(_mini_batch_matmuls(config, generator, torch.bfloat16), repeats)
    x, weight, bias = torch.randn(3072, 128), torch.randn(128, 128), torch.randn(128)
    square_best = math.inf
    for _ in range(repeats):
        cpu = time.thread_time()
        for _ in range(10):
            torch.addmm(bias, x, weight)
        square_best = min(square_best, (time.thread_time() - cpu) / 10)
    return {"update_shapes_flops": limit, "update_shapes_flops_bfloat16": bfloat16,
            "square_flops": 2 * 3072 * 128 * 128 / square_best}


def update_report(config: PPOConfig, name: str) -> None:
    """Print update us/frame, FLOPs/frame, achieved FLOP/s and its ratio to the measured matmul limit."""
    cost = update_cost(config)
    limit = matmul_limit(config)
    flops = update_flops_per_frame(config)
    achieved = flops / (cost["cpu_us"] * 1e-6)
    print(f"{name:>10} update: {cost['cpu_us']:.1f} us/frame thread CPU ({cost['wall_us']:.1f} wall, warm-up "
          f"{cost['warm_up_s']:.1f} s), {flops / 1e6:.3f} MFLOP/frame -> {achieved / 1e9:.1f} GFLOP/s; "
          f"matmuls alone at the update's shapes {limit['update_shapes_flops'] / 1e9:.1f} GFLOP/s "
          f"(3072x128x128 addmm {limit['square_flops'] / 1e9:.1f}): ratio "
          f"{achieved / limit['update_shapes_flops']:.2f}"
          + (f"; bfloat16 matmuls at those shapes {limit['update_shapes_flops_bfloat16'] / 1e9:.1f} GFLOP/s: "
             f"ratio {achieved / limit['update_shapes_flops_bfloat16']:.2f}"
             if config.update_precision == "bfloat16" else ""))


def loop_rate(config: PPOConfig, iterations: int = 4, barrier: Any = None) -> dict[str, float]:
    """Whole training loop (rollout + update, ``Trainer.learn``) of one learner, pursuer vs trajectories:
    frames/s over ``iterations`` rollouts after one warm-up iteration; ``barrier`` lines up processes."""
    from skyduel.game import OpponentMixtureEnv, PursuitEvasionEnv
    from skyduel.oracles import make_policy

    torch.set_num_threads(1)
    game = PursuitEvasionEnv(config.num_envs, None, 0, backend="numpy")
    env = OpponentMixtureEnv(game, "pursuer", [make_policy("trajectories", config.num_envs, None, 1)], [1.0])
    trainer = Trainer(env, PPO(OBS_SIZE, ACTION_SIZE, config, seed=0), "pursuer", env_seed=0, progress=False,
                      tensorboard=False)
    trainer.learn(config.frames_per_rollout)  # warm-up (first update, torch.compile if on)
    if barrier is not None:
        barrier.wait()
    wall, cpu = time.perf_counter(), time.process_time()
    rows = trainer.learn(iterations * config.frames_per_rollout)[-iterations:]
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    frames = iterations * config.frames_per_rollout
    return {"frames_per_s": frames / wall, "cpu_frames_per_s": frames / cpu,
            "rollout_s": sum(row["time/rollout_s"] for row in rows),
            "update_s": sum(row["time/update_s"] for row in rows)}


def _loop_worker(config: PPOConfig, iterations: int, barrier: Any, results: Any) -> None:
    """One learner process of ``parallel_loop_rate``."""
    results.put(loop_rate(config, iterations, barrier))


def parallel_loop_rate(config: PPOConfig, workers: int = 2, iterations: int = 4) -> list[dict[str, float]]:
    """``loop_rate`` in ``workers`` spawned processes at once (one torch thread each), timed together."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    barrier, results = context.Barrier(workers), context.Queue()
    processes = [context.Process(target=_loop_worker, args=(config, iterations, barrier, results))
                 for _ in range(workers)]
    for process in processes:
        process.start()
    rates = [results.get() for _ in processes]
    for process in processes:
        process.join()
    return rates


def loop_report(config: PPOConfig, iterations: int, name: str = "cpu") -> None:
    """Print whole-loop frames/s of one learner, then of two learner processes at once."""
    one = loop_rate(config, iterations)
    print(f"{name:>10} whole loop, 1 learner: {one['frames_per_s']:,.0f} frames/s wall "
          f"({one['cpu_frames_per_s']:,.0f} per CPU second; rollout {one['rollout_s']:.1f} s + update "
          f"{one['update_s']:.1f} s)")
    two = parallel_loop_rate(config, 2, iterations)
    total = sum(rate["frames_per_s"] for rate in two)
    print(f"{name:>10} whole loop, 2 learner processes at once: {total:,.0f} frames/s together ("
          + ", ".join(f"{rate['frames_per_s']:,.0f}" for rate in two)
          + f"), {total / one['frames_per_s']:.2f}x one learner; per CPU second "
          + ", ".join(f"{rate['cpu_frames_per_s']:,.0f}" for rate in two))


def learning_checks(pursuer_frames: int, evader_frames: int) -> None:
    """Train the slow tests' two oracles with the cpu preset and print frames, time and win rates."""
    from skyduel.game import play_matchup
    from skyduel.oracles import make_policy
    from skyduel.oracles.ppo import PPOOracle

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
        result = play_matchup(policy, opponent, 256, seed=7) if role == "pursuer" else \
            play_matchup(opponent, policy, 256, seed=7)
        frames_done = oracle.last_trainer.frames
        print(f"learning {role} vs {trainer_opponent}: {frames_done} frames in {elapsed:.0f} s "
              f"({frames_done / elapsed:.0f} game-frames/s whole loop); eval vs {eval_opponent} "
              f"(256 games): capture {result.counts['capture'] / result.episodes:.3f}, "
              f"pursuer win {result.pursuer_win_rate:.3f}, evader win {result.evader_win_rate:.3f}")


def with_options(config: PPOConfig, **options: Any) -> PPOConfig:
    """``config`` with extra update options (``fused_optimizer``, ``compile_update``) set, whether or not
    ``PPOConfig`` declares them yet (``PPO`` reads them with getattr)."""
    declared = {field.name for field in dataclasses.fields(config)}
    config = dataclasses.replace(config, **{key: value for key, value in options.items() if key in declared})
    for key, value in options.items():
        if key not in declared:
            object.__setattr__(config, key, value)
    return config


UPDATE_VARIANTS = {
    "eager": {"fused_optimizer": False, "compile_update": False},
    "fused": {"fused_optimizer": True, "compile_update": False},
    "compile": {"fused_optimizer": False, "compile_update": True},
    "both": {"fused_optimizer": True, "compile_update": True},
    "bfloat16": {"fused_optimizer": False, "compile_update": True, "update_precision": "bfloat16"},
}


def variants_report(config: PPOConfig, rounds: int) -> None:
    """Update us/frame (thread CPU, best of ``rounds`` interleaved medians) of each update variant, and of
    4 and 2 mini-batches (a different algorithm: fewer, larger gradient steps)."""
    cases = {name: with_options(config, **options) for name, options in UPDATE_VARIANTS.items()}
    for batches in (4, 2):
        cases[f"eager, {batches} mini-batches"] = with_options(
            dataclasses.replace(config, num_mini_batches=batches), **UPDATE_VARIANTS["eager"])
    best = dict.fromkeys(cases, math.inf)
    warm_up = {}
    for _ in range(rounds):
        for name, case in cases.items():
            cost = update_cost(case, updates=2)
            best[name] = min(best[name], cost["cpu_us"])
            warm_up.setdefault(name, cost["warm_up_s"])
    for name, cost in best.items():
        print(f"  {name:>22}: {cost:5.1f} us/frame ({best['eager'] / cost:.2f}x eager), first update "
              f"{warm_up[name]:.1f} s")


def in_run_report(frames: int | None, roles: list[str]) -> None:
    """Print in-run vs lone-learner frames/s per role and the in-run call's share spent on selection."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from generation_profile import lone_role, profile_role, quick_config, run_children

    config = quick_config(frames, sequential=False)
    inside = {result["role"]: result for result in run_children(profile_role, roles, config)}
    lone = {result["role"]: result for result in run_children(lone_role, roles, config)}
    print(f"in run vs lone learner ({len(roles)} process(es) at once, quick default generation 0, "
          f"{config.pretrain_frames:,} PPO frames per role):")
    for role in roles:
        run, alone = inside[role], lone[role]
        run_rate, lone_rate = run["frames"] / run["whole"], alone["frames"] / alone["whole"]
        parts = run["parts"]
        selection = parts["selection"] + parts["finalists"]
        print(f"  {role:>8}: in run {run_rate:,.0f} frames/s over the call "
              f"({run['frames'] / max(run['learner_seconds'], 1e-9):,.0f} in rollouts and updates), lone "
              f"{lone_rate:,.0f} ({alone['frames'] / max(alone['learner_seconds'], 1e-9):,.0f}): ratio "
              f"{run_rate / lone_rate:.2f}; checkpoint selection {selection:.1f} s = "
              f"{selection / run['whole']:.1%} of the in-run call (finalists {parts['finalists']:.1f} s), "
              f"kickstart {parts['kickstart']:.1f} s, imitation {parts['imitation']:.1f} s")


def main() -> None:
    """Print the update's FLOP accounting, the whole-loop rates and the per-preset rates."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--paper-envs", type=int, default=1024, help="games in the paper preset's rollout")
    parser.add_argument("--cuda", action="store_true", help="also measure on CUDA (full paper preset)")
    parser.add_argument("--learning", action="store_true", help="also run the learning checks")
    parser.add_argument("--variants", action="store_true", help="compare the update options (compile, ...)")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds of --variants")
    parser.add_argument("--loop-iterations", type=int, default=4, help="timed rollouts of the whole loop")
    parser.add_argument("--in-run", action="store_true", help="only the in-run vs lone-learner section")
    parser.add_argument("--in-run-frames", type=int, default=None,
                        help="PPO frames per role of --in-run (default: the quick default's generation 0)")
    parser.add_argument("--in-run-roles", default="pursuer,evader", help="roles of --in-run")
    parser.add_argument("--pursuer-frames", type=int, default=8_000_000)
    parser.add_argument("--evader-frames", type=int, default=14_000_000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, torch "
          f"{torch.__version__}, 1 torch thread, load average {os.getloadavg()[0]:.1f} (wall times on a "
          "shared machine are lower bounds; the FLOP ratio is thread-CPU time in one process)")
    if args.in_run:
        in_run_report(args.in_run_frames, [role.strip() for role in args.in_run_roles.split(",") if role])
        return
    cpu = preset("cpu")
    # The quick default compiles its update (``compile_update``); the cpu preset alone runs it eagerly.
    compiled = dataclasses.replace(cpu, compile_update=True)
    bfloat16 = dataclasses.replace(compiled, update_precision="bfloat16")
    update_report(cpu, "cpu")
    update_report(compiled, "compiled")
    update_report(bfloat16, "bfloat16")
    if args.variants:
        variants_report(cpu, args.rounds)
    loop_report(cpu, args.loop_iterations)
    loop_report(compiled, args.loop_iterations, "compiled")
    loop_report(bfloat16, args.loop_iterations, "bfloat16")
    paper = dataclasses.replace(preset("paper"), num_envs=args.paper_envs)
    cases = [("cpu", cpu), ("paper", paper)]
    if args.cuda and torch.cuda.is_available():
        cases += [("cpu@cuda", dataclasses.replace(cpu, device="cuda")),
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
