"""Benchmark: per-step cost of each handcrafted policy at N = 1 and N = 1024 games, and MPC solve times.

    OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/oracles.py
    OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/oracles.py --only-mpc \
        --closed-loop-games 16

A policy's step is one ``act`` on a batch of observations taken from a live game (evaluation spawn,
advanced by FRPN vs circle so the observations are realistic). The MPC policies are timed in closed loop
(MPC pursuer vs hover, MPC evader vs a 1 m/s pure-pursuit pursuer) and report the wall time of each solve
per game, median and 95th percentile, for each MPC setup: "before" (IPOPT, start velocity unclipped: the
default), "after" (fatrop with IPOPT for the games it fails, start velocity clipped: the candidate), and
any ``--solvers``. Before and after alternate in the same process (``--rounds`` times), so their
ratio holds under load. ``--closed-loop-games N`` also plays N evaluation games of each MPC matchup
(pursuer vs hover and APF, evader vs FRPN and 1 m/s pure pursuit) per setup and prints the outcomes.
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


def mpc_setups(role: str, solvers: list[str]) -> dict[str, object]:
    """The MPC configs compared: before (IPOPT, the default), after (fatrop, clipped start), extra solvers."""
    from skyduel.oracles.mpc import MPCConfig

    default = MPCConfig.for_role(role)
    before = dataclasses.replace(default, solver="ipopt", clip_start_speed=False)
    after = dataclasses.replace(default, solver="fatrop", clip_start_speed=True)
    setups = {"before": before, "after": after}
    for solver in solvers:
        setups[solver] = dataclasses.replace(default, solver=solver)
    return setups


def time_mpc(role: str, mpc: object, games: int, steps: int) -> tuple[np.ndarray, int]:
    """Per-game solve times [s] of the MPC for ``role`` in closed loop, and its IPOPT fallback count."""
    from skyduel.game import PursuitEvasionEnv
    from skyduel.oracles import PurePursuit, make_policy
    from skyduel.oracles.mpc import MPCPolicy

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
    # The first call includes building the mapped function.
    return np.asarray(policy.solve_times[1:]), policy.fallback_solves


OUTCOMES = ("capture", "escape", "pursuer_oob", "evader_oob")
CLOSED_LOOP = {"pursuer": ("hover", "apf"), "evader": ("frpn", "pure_pursuit_1mps")}


def closed_loop(role: str, mpc: object, opponent: str, games: int) -> tuple[dict[str, int], float]:
    """Outcome counts of ``games`` evaluation games of the MPC ``role`` against ``opponent``, and seconds."""
    from skyduel.game import play_matchup
    from skyduel.oracles import PurePursuit, make_policy
    from skyduel.oracles.mpc import MPCPolicy

    policy = MPCPolicy(games, None, 0, role=role, mpc=mpc)
    other = (PurePursuit(games, max_speed=1.0) if opponent == "pure_pursuit_1mps"
             else make_policy(opponent, games, None, 1))
    pursuer, evader = (policy, other) if role == "pursuer" else (other, policy)
    began = time.perf_counter()
    result = play_matchup(pursuer, evader, games, seed=0, condition="evaluation", batch_size=games)
    return result.counts, time.perf_counter() - began


def _mpc_report(args: argparse.Namespace) -> None:
    """MPC solve times per setup (alternating rounds) and, if asked, closed-loop outcomes."""
    print(f"\nMPC in closed loop ({args.mpc_games} games x {args.mpc_steps} steps, horizon 20 x 20 ms, "
          f"{args.rounds} alternating rounds), per game per solve:")
    print(f"{'policy':<12} {'setup':<10} {'median [ms]':>12} {'p95 [ms]':>10} {'max [ms]':>10} "
          f"{'fallbacks':>10}")
    for role in ("pursuer", "evader"):
        setups = mpc_setups(role, args.solvers)
        times: dict[str, list[np.ndarray]] = {name: [] for name in setups}
        fallbacks = dict.fromkeys(setups, 0)
        for _ in range(args.rounds):
            for name, mpc in setups.items():
                measured, count = time_mpc(role, mpc, args.mpc_games, args.mpc_steps)
                times[name].append(measured * 1e3)
                fallbacks[name] += count
        summary = {}
        for name in setups:
            values = np.concatenate(times[name])
            summary[name] = (np.median(values), np.percentile(values, 95))
            print(f"mpc_{role:<8} {name:<10} {summary[name][0]:12.2f} {summary[name][1]:10.2f} "
                  f"{values.max():10.2f} {fallbacks[name]:10d}", flush=True)
        print(f"mpc_{role:<8} after/before: median x{summary['after'][0] / summary['before'][0]:.2f}, "
              f"p95 x{summary['after'][1] / summary['before'][1]:.2f}", flush=True)
    if args.closed_loop_games:
        print(f"\nclosed loop, {args.closed_loop_games} evaluation games per matchup (seed 0), "
              "outcome counts capture/escape/pursuer_oob/evader_oob:")
        for role in ("pursuer", "evader"):
            for opponent in CLOSED_LOOP[role]:
                for name, mpc in mpc_setups(role, []).items():
                    counts, seconds = closed_loop(role, mpc, opponent, args.closed_loop_games)
                    wins = (counts["capture"] + counts["evader_oob"] if role == "pursuer"
                            else counts["escape"] + counts["pursuer_oob"])
                    outcomes = "/".join(str(counts[key]) for key in OUTCOMES)
                    print(f"mpc_{role:<8} vs {opponent:<18} {name:<7} {outcomes}  {role} win rate "
                          f"{wins / args.closed_loop_games:.2f}  [{seconds:.0f} s]", flush=True)


def main() -> None:
    """Print the measurements."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--mpc-games", type=int, default=4)
    parser.add_argument("--mpc-steps", type=int, default=60)
    parser.add_argument("--rounds", type=int, default=2, help="alternating before/after timing rounds")
    parser.add_argument("--solvers", nargs="*", default=[], help="more MPC solvers to time (e.g. sqpmethod)")
    parser.add_argument("--closed-loop-games", type=int, default=0, help="closed-loop games per matchup")
    parser.add_argument("--only-mpc", action="store_true", help="skip the handcrafted policy timings")
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs "
          f"(shared; figures measured under load, load average {os.getloadavg()[0]:.1f})")
    if not args.only_mpc:
        batches = {1: _observations(1), 1024: _observations(1024)}
        print(f"{'policy':<14} {'role':<8} {'N=1 [us/step]':>14} {'N=1024 [us/step]':>17} "
              f"{'N=1024 [us/game]':>17}")
        from skyduel.oracles import policy_entry

        for name in HANDCRAFTED:
            role = policy_entry(name).role.value
            single = time_policy(name, batches[1][role], args.repeats)
            batch = time_policy(name, batches[1024][role], args.repeats)
            print(f"{name:<14} {role:<8} {single * 1e6:14.1f} {batch * 1e6:17.1f} "
                  f"{batch * 1e6 / 1024:17.2f}")
    _mpc_report(args)


if __name__ == "__main__":
    main()
