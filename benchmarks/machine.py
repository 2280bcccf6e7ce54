"""A fixed reference workload that states this machine's speed, so wall times of two machines compare.

Three parts, each a fixed amount of work on one thread (nothing here follows the project's presets, so
the work stays the same when they change):

- ``matmul``: the float32 matmuls of one PPO mini-batch step at fixed shapes (3,072 samples, [128, 128]
  actor and critic: forward addmm, input and weight gradients), 150 times;
- ``simulator``: ``skyduel.dynamics.QuadrotorSim`` stepping 2,048 drones 600 policy steps (numpy, 500 Hz
  physics, 50 Hz policy steps), reset to hover every 50 steps;
- ``update``: PPO updates (``skyduel.oracles.ppo.PPO``, 5 epochs x 8 mini-batches) of a fixed
  [128, 128] actor-critic on a fixed synthetic rollout of 1,024 games x 24 steps, twice.

About 20-30 s in all on an idle 2-core x86_64 machine with the default three timed runs per part.

Each part reports its best wall time over ``--repeats`` runs (the least disturbed one) and its thread-CPU
time; ``speed`` is the reference machine's seconds over this machine's, per part and their geometric mean
(1.00: as fast as the reference, 2.00: twice as fast). ``REFERENCE_SECONDS`` holds the reference machine's
best wall times; ``--calibrate`` prints that line for the machine it runs on (run it once on the reference
machine, idle, and paste it here). Until then the speed line says ``uncalibrated``. The last line is the
one to quote beside a wall time: ``machine speed ...`` with the CPU model, cores, versions and load.

Run: ``OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/machine.py [--repeats 3]
[--calibrate]``
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time
from collections.abc import Callable

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np
import torch

REFERENCE_MACHINE = 'AMD EPYC, 2 cores, torch 2.13.0+cpu, numpy 2.4.6, 1 torch thread(s), idle (2026-12-23)'
"""What ``REFERENCE_SECONDS`` was measured on (CPU model, cores, versions), as ``--calibrate`` prints it."""
REFERENCE_SECONDS: dict[str, float] | None = {'matmul': 1.3698, 'simulator': 1.0193, 'update': 1.7501}
"""Best wall seconds of each part on the reference machine (``--calibrate`` prints this dict)."""

MATMUL_BATCH = 3072
MATMUL_WIDTHS = ((24, 128), (128, 128), (128, 4), (24, 128), (128, 128), (128, 1))
"""(in, out) of the Linear layers of a [128, 128] actor (24 -> 4) and critic (24 -> 1)."""
MATMUL_STEPS = 150
SIM_DRONES = 2048
SIM_STEPS = 600
UPDATE_GAMES, UPDATE_STEPS, UPDATES = 1024, 24, 2


def cpu_model() -> str:
    """The CPU model from /proc/cpuinfo (else ``platform``'s answer)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine_description() -> str:
    """CPU model, cores, torch and numpy versions, torch threads and the 1-minute load average."""
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{cpu_model()}, {os.cpu_count()} cores, torch {torch.__version__}, numpy {np.__version__}, "
            f"{torch.get_num_threads()} torch thread(s), load average {load:.2f}")


def matmul_part() -> Callable[[], None]:
    """The fixed matmul workload (operands drawn once, outside the timing)."""
    generator = torch.Generator().manual_seed(0)
    work = []
    for first, (inputs, outputs) in zip((True, False, False, True, False, False), MATMUL_WIDTHS, strict=True):
        x = torch.randn(MATMUL_BATCH, inputs, generator=generator)
        weight = torch.randn(outputs, inputs, generator=generator)
        bias = torch.randn(outputs, generator=generator)
        grad = torch.randn(MATMUL_BATCH, outputs, generator=generator)
        work.append(lambda b=bias, x=x, w=weight: torch.addmm(b, x, w.t()))
        work.append(lambda g=grad, x=x: torch.matmul(g.t(), x))
        if not first:
            work.append(lambda g=grad, w=weight: torch.matmul(g, w))

    def run() -> None:
        for _ in range(MATMUL_STEPS):
            for thunk in work:
                thunk()
    return run


def simulator_part() -> Callable[[], None]:
    """The fixed simulator-stepping workload."""
    from skyduel.dynamics import QuadrotorSim, QuadrotorState

    sim = QuadrotorSim(SIM_DRONES, seed=0)
    hover = QuadrotorState.at_rest(np.zeros((SIM_DRONES, 3)), sim.params.hover_rotor_speed)
    actions = np.random.default_rng(0).uniform(-0.2, 0.2, (SIM_DRONES, 4)).astype(np.float32)

    def run() -> None:
        for step in range(SIM_STEPS):
            if step % 50 == 0:
                sim.reset(None, hover)
            sim.step(actions)
    return run


def update_part() -> Callable[[], None]:
    """The fixed PPO-update workload (a fresh agent per run, so every run does the same work)."""
    from skyduel.oracles.ppo import PPO, PPOConfig, RolloutStorage

    config = PPOConfig(actor_hidden=(128, 128), critic_hidden=(128, 128), learning_rate=1e-3,
                       num_envs=UPDATE_GAMES, rollout_steps=UPDATE_STEPS, num_epochs=5, num_mini_batches=8,
                       schedule="fixed", device="cpu")
    generator = torch.Generator().manual_seed(0)
    agent = PPO(24, 4, config, seed=0)
    storage = RolloutStorage(UPDATE_STEPS, UPDATE_GAMES, 24, 4, agent.device)
    for _ in range(UPDATE_STEPS):
        obs = torch.randn(UPDATE_GAMES, 24, generator=generator)
        step = agent.act(obs)
        none = torch.zeros(UPDATE_GAMES, dtype=torch.bool)
        storage.add(obs, step["actions"], step["log_probs"], step["values"], step["action_means"],
                    step["action_stds"], torch.randn(UPDATE_GAMES, generator=generator), none, none,
                    torch.zeros(UPDATE_GAMES))
    storage.compute_returns(torch.zeros(UPDATE_GAMES), config.gamma, config.lam)
    state = {key: value.clone() for key, value in agent.model.state_dict().items()}

    def run() -> None:
        fresh = PPO(24, 4, config, seed=0)
        fresh.model.load_state_dict(state)
        for _ in range(UPDATES):
            fresh.update(storage)
    return run


PARTS: dict[str, Callable[[], Callable[[], None]]] = {"matmul": matmul_part, "simulator": simulator_part,
                                                       "update": update_part}


def measure(repeats: int) -> dict[str, tuple[float, float]]:
    """Best wall seconds and its thread-CPU seconds of each part over ``repeats`` runs (after a warm-up)."""
    results = {}
    for name, build in PARTS.items():
        run = build()
        run()  # warm-up: allocations, first-call dispatch
        best = (math.inf, math.inf)
        for _ in range(repeats):
            wall, cpu = time.perf_counter(), time.thread_time()
            run()
            best = min(best, (time.perf_counter() - wall, time.thread_time() - cpu))
        results[name] = best
    return results


def speed_line(results: dict[str, tuple[float, float]]) -> str:
    """The ``machine speed`` line: geometric mean over the parts of reference seconds / these seconds."""
    if REFERENCE_SECONDS is None:
        return f"machine speed: uncalibrated (no reference yet; --calibrate) | {machine_description()}"
    ratios = {name: REFERENCE_SECONDS[name] / results[name][0] for name in results}
    mean = math.exp(sum(math.log(ratio) for ratio in ratios.values()) / len(ratios))
    parts = ", ".join(f"{name} {ratio:.2f}" for name, ratio in ratios.items())
    return (f"machine speed: {mean:.2f} x the reference ({REFERENCE_MACHINE}) [{parts}] | "
            f"{machine_description()}")


def main() -> None:
    """Run the parts, print each one's seconds, then the machine-speed line."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per part (best kept)")
    parser.add_argument("--calibrate", action="store_true",
                        help="print REFERENCE_SECONDS and REFERENCE_MACHINE for this machine")
    args = parser.parse_args()
    torch.set_num_threads(1)
    results = measure(args.repeats)
    for name, (wall, cpu) in results.items():
        print(f"{name:>10}: best {wall:.3f} s wall, {cpu:.3f} s thread CPU (of {args.repeats} runs)")
    if args.calibrate:
        print(f"REFERENCE_MACHINE = {machine_description()!r}")
        seconds = ", ".join(f"{name!r}: {wall:.4f}" for name, (wall, _) in results.items())
        print(f"REFERENCE_SECONDS = {{{seconds}}}")
    print(speed_line(results))


if __name__ == "__main__":
    main()
