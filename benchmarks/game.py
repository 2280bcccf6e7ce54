"""Game-steps per second of ``PursuitEvasionEnv`` next to the bare ``QuadrotorSim`` in the same run.

One game-step = one game advanced one 20 ms policy step: both drones, 10 physics substeps, observations,
rewards, outcome checks and autoresets. The bare simulator is timed on the same 2N drones under the same
actions, and its throughput is printed as drone-steps/s (one drone, one 2 ms physics substep), the unit of
the issue's target. Run: ``OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/game.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np


def _hover_actions(num: int, env_params: object) -> np.ndarray:
    """Actions (num, 4): zero body rates and the nominal hover thrust, with a little noise."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.05, 0.05, (num, 4)).astype(np.float32)
    actions[:, 3] += 2.0 * env_params.mass * 9.81 / env_params.thrust_max - 1.0
    return actions


def _time_interleaved(functions: list, steps: int, repeats: int) -> tuple[list[float], list[float]]:
    """Best (wall, process CPU) time per call [s] of each function, timing blocks of ``steps`` calls in turn.

    Interleaving the blocks exposes both functions to the same background load on a shared machine.
    """
    wall = [float("inf")] * len(functions)
    cpu = [float("inf")] * len(functions)
    for _ in range(repeats):
        for k, function in enumerate(functions):
            start_wall, start_cpu = time.perf_counter(), time.process_time()
            for _ in range(steps):
                function()
            wall[k] = min(wall[k], (time.perf_counter() - start_wall) / steps)
            cpu[k] = min(cpu[k], (time.process_time() - start_cpu) / steps)
    return wall, cpu


def main() -> None:
    """Time the game and the bare simulator; print both."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--backend", default="numpy", choices=("numpy", "torch"))
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--profile", action="store_true", help="print a cProfile of the game loop")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    from skyduel.dynamics import QuadrotorSim
    from skyduel.game.env import PursuitEvasionEnv

    num = args.num_envs
    env = PursuitEvasionEnv(num, seed=0, backend=args.backend, device=args.device, condition="training")
    env.reset()
    actions = _hover_actions(2 * num, env.params)
    if args.backend == "torch":
        actions = torch.as_tensor(actions, device=args.device)
    pair = {"pursuer": actions[:num], "evader": actions[num:]}
    sim = QuadrotorSim(2 * num, env.params, backend=args.backend, device=args.device)
    substeps = sim.substeps

    def sync() -> None:
        if args.backend == "torch" and str(args.device).startswith("cuda"):
            torch.cuda.synchronize()

    ended = [0, 0]  # games that ended, game steps taken

    def game_step() -> None:
        info = env.step(pair)[4]
        ended[0] += int(info["episode"]["index"].shape[0])
        ended[1] += 1
        sync()

    def sim_step() -> None:
        sim.step(actions)
        sync()

    for _ in range(5):
        game_step()
        sim_step()
    walls, cpus = _time_interleaved([game_step, sim_step], args.steps, args.repeats)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"backend {args.backend} on {args.device}, N = {num} games ({2 * num} drones); best of "
          f"{args.repeats} interleaved blocks of {args.steps} steps")
    print(f"games restarted per step: {ended[0] / ended[1]:.1f} (hovering drones under domain randomization "
          f"drift out of the arena)")
    for label, (game_time, sim_time) in (("wall clock", walls), ("process CPU time", cpus)):
        print(f"[{label}] bare QuadrotorSim: {sim_time * 1e3:.2f} ms per policy step, "
              f"{2 * num * substeps / sim_time / 1e6:.2f}M drone-steps/s (physics substeps) | "
              f"PursuitEvasionEnv: {game_time * 1e3:.2f} ms per policy step, "
              f"{num / game_time / 1e6:.3f}M game-steps/s | game keeps {sim_time / game_time:.0%} of the "
              f"bare drone throughput (overhead {(game_time - sim_time) * 1e3:.2f} ms/step; target >= 50%)")
    if args.profile:
        import cProfile
        import pstats

        profiler = cProfile.Profile()
        profiler.enable()
        for _ in range(args.steps):
            game_step()
        profiler.disable()
        pstats.Stats(profiler).sort_stats("tottime").print_stats(25)


if __name__ == "__main__":
    main()
