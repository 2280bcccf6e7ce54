"""Time the matchup engine on the paper's table: 13 pursuers x 13 evaders, 600 episodes per matchup.

The engine is ``skyduel.game``'s, filling an ``EmpiricalGame`` through egta's ``evaluate_missing``.
Prints games/s (one game = one full episode) and game-steps/s for handcrafted policies
(``skyduel.oracles.make_policy``) and for small learned policies (untrained ``skyduel.oracles.ppo`` actors
of the "cpu" preset's size, [128, 128]), with the machine it ran on. Quick run:
``OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/egta.py --episodes 10``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from typing import Any

HANDCRAFTED_PURSUERS = ("frpn", "pure_pursuit")
HANDCRAFTED_EVADERS = ("hover", "circle", "lemniscate", "trajectories", "apf")


class _FreshSlots:
    """Rebuild a handcrafted policy when a pass of another size starts (``reset(None)``).

    Works around trajectory evaders that cannot be reset with a mask shorter than their slot state.
    """

    def __init__(self, base: str, name: str) -> None:
        from skyduel.oracles import make_policy

        self._make = lambda: make_policy(base)
        self.inner = self._make()
        self.name = name
        self.role = self.inner.role

    def reset(self, mask: Any = None, rng: Any = None) -> None:
        if mask is None:
            self.inner = self._make()
            return
        self.inner.reset(mask, rng)

    def act(self, obs: Any, index: Any = None) -> Any:
        return self.inner.act(obs, index)


def _handcrafted(size: int) -> dict[str, Any]:
    """``size`` pursuers and evaders cycling through the handcrafted policies, with distinct names."""
    policies = {}
    for bases in (HANDCRAFTED_PURSUERS, HANDCRAFTED_EVADERS):
        for k in range(size):
            base = bases[k % len(bases)]
            policies[f"{base}_{k}"] = _FreshSlots(base, f"{base}_{k}")
    return policies


def _learned(size: int) -> dict[str, Any]:
    """``size`` untrained PPO actors per role ([128, 128], the "cpu" preset), each with its own seed."""
    from skyduel.oracles.ppo.algorithm import PPO
    from skyduel.oracles.ppo.config import PPOConfig
    from skyduel.oracles.ppo.networks import DeterministicActor
    from skyduel.oracles.ppo.policy import NeuralPolicy

    policies = {}
    for role in ("pursuer", "evader"):
        for k in range(size):
            agent = PPO(24, 4, PPOConfig.cpu(), seed=100 * (role == "evader") + k)
            name = f"ppo_{role}_{k}"
            policies[name] = NeuralPolicy(DeterministicActor(agent.model), role, name=name)
    return policies


def _time_table(policies: dict[str, Any], episodes: int, max_games: int, condition: str) -> dict[str, float]:
    """Evaluate the full table once; return games, game-steps and seconds."""
    from skyduel.egta import EmpiricalGame, evaluate_missing
    from skyduel.game import PURSUIT_EVASION, pursuit_evasion_player

    play = pursuit_evasion_player(condition=condition)
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for name, policy in policies.items():
        game.add_member(name=name, role=str(policy.role))
    start = time.perf_counter()
    added = evaluate_missing(game, play, policies, episodes=episodes, seed=0, max_games=max_games)
    seconds = time.perf_counter() - start
    return {"games": float(added["episodes"].sum()), "game_steps": float(added["stat.length"].sum()),
            "seconds": seconds, "pursuer_win_rate": float(game.win_rates().to_numpy().mean())}


def main() -> None:
    """Run the benchmark and print what it measured."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=13, help="members per population (paper: 13)")
    parser.add_argument("--episodes", type=int, default=600, help="episodes per matchup (paper: ~600)")
    parser.add_argument("--max-games", type=int, default=16_384, help="parallel games per pass")
    parser.add_argument("--condition", default="training", choices=("training", "evaluation"))
    parser.add_argument("--kind", default="both", choices=("handcrafted", "learned", "both"))
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs; "
          f"table {args.size}x{args.size}, {args.episodes} episodes/matchup, condition={args.condition}, "
          f"max {args.max_games} games per pass")
    kinds = ("handcrafted", "learned") if args.kind == "both" else (args.kind,)
    for kind in kinds:
        policies = _handcrafted(args.size) if kind == "handcrafted" else _learned(args.size)
        result = _time_table(policies, args.episodes, args.max_games, args.condition)
        print(f"{kind:>11}: {result['games']:.0f} games in {result['seconds']:.1f} s = "
              f"{result['games'] / result['seconds']:.0f} games/s, "
              f"{result['game_steps'] / result['seconds']:.0f} game-steps/s "
              f"(mean pursuer win rate {result['pursuer_win_rate']:.2f})", flush=True)


if __name__ == "__main__":
    main()
