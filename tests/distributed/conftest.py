"""Fixtures of the distributed tests: tiny toy runs and an example sweep file (the shared Ray instance is
in tests/conftest.py)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from skyduel.egta import EmpiricalGame
from skyduel.egta import Member as GameMember
from skyduel.game import PURSUIT_EVASION
from skyduel.runner import EvaluationConfig, Member, PretrainConfig, RunConfig, method_preset
from skyduel.runner.store import COUNT_COLUMNS

EXAMPLE_SWEEP = Path(__file__).with_name("example_sweep.toml")


def tiny_toy_config(method: str = "amspbh", generations: int = 2, seed: int = 0) -> RunConfig:
    """A toy-world run config that finishes in about a second."""
    return RunConfig(method=method_preset(method), generations=generations, frames_per_oracle=200_000,
                     num_envs=8, seed=seed, world="toy", pretrain=PretrainConfig(frames=300_000),
                     evaluation=EvaluationConfig(training_episodes=64, final_episodes=128, num_envs=64,
                                                 trajectory_plots=1),
                     ppo_preset="cpu")


def handcrafted_pairs() -> list[tuple[Member, Member]]:
    """Every handcrafted pursuer x evader matchup of the toy game (2 x 6)."""
    from skyduel.policy import Role

    pursuers = [Member.handcrafted(Role.PURSUER, name) for name in ("frpn", "mpc_pursuer")]
    evaders = [Member.handcrafted(Role.EVADER, name)
               for name in ("hover", "circle", "lemniscate", "trajectories", "apf", "mpc_evader")]
    return [(p, e) for p in pursuers for e in evaders]


def as_empirical_game(rows: pd.DataFrame) -> EmpiricalGame:
    """Merge outcome rows into an ``EmpiricalGame`` (counts of a matchup seen twice would add up)."""
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for role in ("pursuer", "evader"):
        for name in dict.fromkeys(rows[role]):
            game.add_member(GameMember(name=name, role=role, kind="handcrafted"))
    for record in rows.to_dict("records"):
        game.record(record["pursuer"], record["evader"], episodes=int(record["episodes"]),
                    outcomes={column: int(record[column]) for column in COUNT_COLUMNS})
    return game


