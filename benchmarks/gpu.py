"""The GPU throughput check, as one prepared script (a few minutes on one CUDA GPU).

Prints, on the device given by ``--device`` (default ``cuda``):
- simulator drone-steps/s (one drone, one 2 ms physics step, rate PID and allocation included) at
  N = 4096, 65536 and 262144 (torch backend, eager);
- game-steps/s of ``PursuitEvasionEnv`` at 6144 games (both drones, 10 substeps, observations, rewards,
  resets);
- PPO frames/s of the ``paper`` preset (6144 games, [512, 256, 256, 128]): rollout, update, whole loop;
- the numpy-vs-device agreement of a 500-step (policy-step) trajectory.
Targets: >= 300M drone-steps/s at N = 4096, >= 2G at N >= 65536, PPO >= 300k frames/s.
``--device cpu --quick`` runs the same code on the CPU as a smoke test. Run:
``OMP_WAIT_POLICY=PASSIVE .venv/bin/python benchmarks/gpu.py [--device cuda] [--quick]``
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np
import torch

from skyduel.dynamics import QuadrotorParams, QuadrotorSim, Randomization

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ppo import rollout_rate, update_rate  # the sibling benchmark script

from skyduel.oracles.ppo import preset


def _synchronize(device: torch.device) -> None:
    """Wait for queued CUDA work so wall-clock timings are honest."""
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _seconds(step: Callable[[], object], steps: int, device: torch.device) -> float:
    """Wall time of ``steps`` calls of ``step`` after three warm-up calls, synchronized on CUDA."""
    for _ in range(3):
        step()
    _synchronize(device)
    start = time.perf_counter()
    for _ in range(steps):
        step()
    _synchronize(device)
    return time.perf_counter() - start


def _hover_actions(num: int, device: torch.device) -> torch.Tensor:
    """Normalized actions that command zero rates and the hover thrust."""
    params = QuadrotorParams.crazyflie_brushless()
    thrust = params.mass * 9.81 / params.thrust_max * 2.0 - 1.0
    actions = torch.zeros(num, 4, device=device)
    actions[:, 3] = thrust
    return actions


def simulator_rate(num: int, device: torch.device, steps: int) -> float:
    """Drone physics steps per second of the torch simulator at ``num`` drones."""
    sim = QuadrotorSim(num, randomization=Randomization.paper(), seed=0, backend="torch", device=str(device))
    actions = _hover_actions(num, device)
    return num * sim.substeps * steps / _seconds(lambda: sim.step(actions), steps, device)


def game_rate(num: int, device: torch.device, steps: int) -> float:
    """Game (policy) steps per second of the pursuit-evasion env at ``num`` games."""
    from skyduel.game import PursuitEvasionEnv

    env = PursuitEvasionEnv(num, None, 0, backend="torch", device=str(device))
    env.reset(seed=0)
    actions = {"pursuer": _hover_actions(num, device), "evader": _hover_actions(num, device)}
    return num * steps / _seconds(lambda: env.step(actions), steps, device)


def trajectory_agreement(device: torch.device, steps: int = 500) -> float:
    """Largest position difference [m] between numpy and the device over ``steps`` policy steps."""
    num = 64
    generator = np.random.default_rng(0)
    actions = generator.uniform(-0.3, 0.3, size=(steps, num, 4)).astype(np.float32)
    actions[..., 3] += 0.05
    simulators = [QuadrotorSim(num, seed=0, backend="numpy"),
                  QuadrotorSim(num, seed=0, backend="torch", device=str(device))]
    worst = 0.0
    for step in range(steps):
        simulators[0].step(actions[step])
        simulators[1].step(torch.as_tensor(actions[step], device=device))
        reference = simulators[0].state.pos
        other = simulators[1].state.pos.detach().cpu().numpy()
        worst = max(worst, float(np.max(np.abs(reference - other))))
    return worst


def main() -> None:
    """Run every measurement of the issue and print one line each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cuda")
    parser.add_argument("--quick", action="store_true", help="small sizes and few steps (smoke test)")
    args = parser.parse_args()
    device = torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise SystemExit("benchmarks/gpu.py: no CUDA device is available "
                         "(use --device cpu --quick to smoke-test)")
    torch.set_num_threads(1)
    name = torch.cuda.get_device_name(device) if device.type == "cuda" else platform.processor()
    print(f"device: {device} ({name}), torch {torch.__version__}, {os.cpu_count()} CPUs")
    sizes = (64, 256) if args.quick else (4096, 65536, 262144)
    steps = 3 if args.quick else 50
    for num in sizes:
        print(f"simulator N={num}: {simulator_rate(num, device, steps) / 1e6:,.1f}M drone-steps/s")
    games = 64 if args.quick else 6144
    print(f"game N={games}: {game_rate(games, device, steps) / 1e3:,.1f}k game-steps/s")
    paper = preset("paper")
    config = dataclasses.replace(paper, device=str(device), **({"num_envs": 64} if args.quick else {}))
    rollout, update = rollout_rate(config, rollouts=1 if args.quick else 3), update_rate(config)
    whole = 1.0 / (1.0 / rollout + 1.0 / update)
    print(f"ppo paper preset ({config.num_envs} games, {config.actor_hidden}): rollout {rollout:,.0f} "
          f"frames/s, update {update:,.0f} frames/s, whole loop {whole:,.0f} frames/s "
          f"-> 50M frames in {50e6 / whole / 60:.1f} min")
    agreement = trajectory_agreement(device, steps=20 if args.quick else 500)
    print(f"numpy vs {device}: max position difference {agreement:.2e} m over "
          f"{20 if args.quick else 500} policy steps")


if __name__ == "__main__":
    main()
