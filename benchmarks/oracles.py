"""Benchmark: per-step cost of each handcrafted policy at N = 1 and N = 1024 games, and MPC solve times.

    OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/oracles.py
    OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/oracles.py --solvers ipopt

A policy's step is one ``act`` on a batch of observations taken from a live game (evaluation spawn,
advanced by FRPN vs circle so the observations are realistic). The MPC policies are timed in closed loop
(MPC pursuer vs hover, MPC evader vs a 1 m/s pure-pursuit pursuer) and report the wall time of each solve
per game, median and 95th percentile, for IPOPT and for sqpmethod + qrqp.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import time

import numpy as np

HANDCRAFTED = ("frpn", "pure_pursuit", "hover", "circle", "lemniscate", "trajectories", "apf")


def _observations(count: int, steps: int = 40) -> dict[str, np.ndarray]:
    """Observations of ``count`` games after ``steps`` policy steps of FRPN vs circle."""
    from skyduel.game import PursuitEvasionEnv
    from skyduel.oracles import make_policy

    env = PursuitEvasionEnv(count, seed=0, condition="evaluation")
    obs, _ = env.reset(seed=0)
    pursuer, evader = make_policy("frpn", count, seed=0), make_policy("circle", count, seed=1)
    for _ in range(steps):
        obs, *_ = env.step({"pursuer": pursuer.act(obs["pursuer"]), "evader": evader.act(obs["evader"])})
    return obs


def time_policy(name: str, obs: np.ndarray, repeats: int) -> float:
    """Median wall time of one ``act`` call [s]."""
    from skyduel.oracles import make_policy

    policy = make_policy(name, obs.shape[0], seed=0)
    policy.act(obs)
    times = []
    for _ in range(repeats):
        began = time.perf_counter()
        policy.act(obs)
        times.append(time.perf_counter() - began)
    return float(np.median(times))


def time_mpc(role: str, solver: str, games: int, steps: int) -> np.ndarray:
    """Per-game solve times [s] of the MPC for ``role`` in closed loop."""
    from skyduel.game import PursuitEvasionEnv
    from skyduel.oracles import PurePursuit, make_policy
    from skyduel.oracles.mpc import MPCConfig, MPCPolicy

    mpc = dataclasses.replace(MPCConfig.for_role(role), solver=solver)
    policy = MPCPolicy(games, None, 0, role=role, mpc=mpc)
    opponent = make_policy("hover", games, seed=1) if role == "pursuer" else PurePursuit(games, max_speed=1.0)
    env = PursuitEvasionEnv(games, seed=0, condition="evaluation")
    obs, _ = env.reset(seed=0)
    other = "evader" if role == "pursuer" else "pursuer"
    for _ in range(steps):
        actions = {role: policy.act(obs[role]), other: opponent.act(obs[other])}
        obs, _, terminated, truncated, _ = env.step(actions)
        ended = np.asarray(terminated) | np.asarray(truncated)
        if ended.any():
            policy.reset(ended)
            opponent.reset(ended)
    return np.asarray(policy.solve_times[1:])  # the first call includes building the mapped function


def main() -> None:
    """Print the measurements."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--mpc-games", type=int, default=4)
    parser.add_argument("--mpc-steps", type=int, default=60)
    parser.add_argument("--solvers", nargs="+", default=["ipopt", "sqpmethod"])
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs "
          f"(shared; figures measured under load)")
    batches = {1: _observations(1), 1024: _observations(1024)}
    print(f"{'policy':<14} {'role':<8} {'N=1 [us/step]':>14} {'N=1024 [us/step]':>17} "
          f"{'N=1024 [us/game]':>17}")
    from skyduel.oracles import policy_entry

    for name in HANDCRAFTED:
        role = policy_entry(name).role.value
        single = time_policy(name, batches[1][role], args.repeats)
        batch = time_policy(name, batches[1024][role], args.repeats)
        print(f"{name:<14} {role:<8} {single * 1e6:14.1f} {batch * 1e6:17.1f} {batch * 1e6 / 1024:17.2f}")
    print(f"\nMPC in closed loop ({args.mpc_games} games x {args.mpc_steps} steps, horizon 20 x 20 ms), "
          "per game per solve:")
    print(f"{'policy':<12} {'solver':<10} {'median [ms]':>12} {'p95 [ms]':>10} {'max [ms]':>10}")
    for role in ("pursuer", "evader"):
        for solver in args.solvers:
            times = time_mpc(role, solver, args.mpc_games, args.mpc_steps) * 1e3
            print(f"mpc_{role:<8} {solver:<10} {np.median(times):12.2f} {np.percentile(times, 95):10.2f} "
                  f"{times.max():10.2f}", flush=True)


if __name__ == "__main__":
    main()
