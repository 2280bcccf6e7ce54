"""What a member's critic bootstraps its own flights out of the arena with, against its training mixture.

Usage::

    python papers/amspbh/scripts/exit_values.py RUN MEMBER [--opponents A B ...] [--probabilities p q ...]
        [--rollouts 40] [--games 256] [--seed 3]

Plays the member's stochastic policy (as PPO trains it) in the training game against its ``member.json``
opponents and mixture (or the ones given), for ``--rollouts`` PPO rollouts, without updating, and prints
the critic's value V(o) on the observation at each of the member's own flights out (what the paper's
truncation bootstraps them with), beside V at the last step before a capture and over all visited states.
Under the paper's truncation a flight out costs ``kappa_b - gamma V(o_out)``; under
``PPOConfig.own_out_of_bounds = "termination"`` it costs ``kappa_b``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

from skyduel.game import OpponentMixtureEnv, PursuitEvasionEnv
from skyduel.game.outcome import OWN_OUT_OF_BOUNDS, Outcome
from skyduel.oracles.ppo import Trainer, load_policy
from skyduel.oracles.ppo.checkpoint import agent_from_checkpoint, load_checkpoint
from skyduel.oracles.registry import make_policy
from skyduel.policy import Role
from skyduel.runner import load_run_config


class OutcomeRecorder:
    """Wraps an env and keeps each step's outcome codes."""

    def __init__(self, env: Any) -> None:
        """Wrap ``env``."""
        self.env = env
        self.num_envs = env.num_envs
        self.outcomes: list[np.ndarray] = []

    def reset(self, seed: int | None = None) -> Any:
        """Reset the wrapped env."""
        return self.env.reset(seed=seed)

    def step(self, actions: Any) -> Any:
        """Step the wrapped env and record the outcome codes."""
        result = self.env.step(actions)
        self.outcomes.append(np.asarray(result[4]["outcome"]))
        return result


def opponent_policy(run: Path, role: Role, name: str, games: int, game: Any, seed: int) -> Any:
    """A run member of the other role by name, else a registered handcrafted policy."""
    other = Role.EVADER if role is Role.PURSUER else Role.PURSUER
    folder = run / "members" / other.value / name
    if (folder / "policy.pt").is_file():
        return load_policy(folder / "policy.pt")
    return make_policy(name, games, game, seed)


def describe(values: torch.Tensor) -> str:
    """Mean, median and 10th/90th percentiles of ``values``."""
    if values.numel() == 0:
        return "none"
    quantiles = [float(values.quantile(q)) for q in (0.1, 0.5, 0.9)]
    return (f"mean {float(values.mean()):+.2f}, median {quantiles[1]:+.2f}, "
            f"10th-90th percentile [{quantiles[0]:+.2f}, {quantiles[2]:+.2f}] (n={values.numel()})")


def main() -> int:
    """Print the critic's values at the member's own flights out."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("member", help="member name, e.g. P-gen00")
    parser.add_argument("--opponents", nargs="+", help="default: the member's training opponents")
    parser.add_argument("--probabilities", nargs="+", type=float, help="default: its training mixture")
    parser.add_argument("--rollouts", type=int, default=40)
    parser.add_argument("--games", type=int, default=256)
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(1)
    role = Role.PURSUER if args.member.startswith("P") else Role.EVADER
    folder = args.run / "members" / role.value / args.member
    record = json.loads((folder / "member.json").read_text())
    names = args.opponents or record["opponents"]
    probabilities = args.probabilities or record["probabilities"]
    if len(names) != len(probabilities):
        parser.error(f"{len(names)} opponents but {len(probabilities)} probabilities")
    config = load_run_config(args.run / "config.toml")
    agent = agent_from_checkpoint(load_checkpoint(folder / "policy.pt"))
    opponents = [opponent_policy(args.run, role, name, args.games, config.game, args.seed + index)
                 for index, name in enumerate(names)]
    game = PursuitEvasionEnv(args.games, config.game, args.seed, backend="numpy", condition="training")
    env = OutcomeRecorder(OpponentMixtureEnv(game, role, opponents, probabilities, seed=args.seed))
    trainer = Trainer(env, agent, role, env_seed=args.seed, progress=False, tensorboard=False)
    trainer._reset()
    own = int(OWN_OUT_OF_BOUNDS[role])
    exits, captures, visited = [], [], []
    for _ in range(args.rollouts):
        trainer._rollout()
        storage = trainer.storage
        outcomes = torch.from_numpy(np.stack(env.outcomes[-storage.steps:]))
        exits.append(storage.final_values[outcomes == own])
        captures.append(storage.values[outcomes == int(Outcome.CAPTURE)])
        visited.append(storage.values.flatten())
    print(f"{args.member} ({role.value}) against {dict(zip(names, probabilities, strict=True))}, "
          f"{args.rollouts * storage.steps * args.games} frames, training game, stochastic actor")
    print(f"V(o) at its own flights out: {describe(torch.cat(exits))}")
    print(f"V(o) one step before a capture: {describe(torch.cat(captures))}")
    print(f"V(o) over every visited state: {describe(torch.cat(visited))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
