"""Adaptive vs fixed evaluation on a real 13 x 13 quadrotor table: episodes used and ranking agreement.

The table: 13 pursuers (FRPN and pure-pursuit variants, the quick default run's trained pursuer
``tests/hardware/data/quick_pursuer.pt`` and any ``--learned`` checkpoints) x 13 evaders (hover, circle,
lemniscate, trajectories, APF variants and learned evaders), played by the matchup engine
(``skyduel.game.pursuit_evasion_player``) under training conditions (randomized spawns and dynamics, the
paper's per-generation protocol). A ``--reference``-episode evaluation (independent seed) gives the
reference win rates; the fixed protocol plays ``--fixed`` episodes per matchup; the adaptive one
(``skyduel.egta.adaptive``) spends at most the same budget. Reported per protocol: episodes, Kendall tau
of each population's ranking by mean win rate against the reference ranking (``scipy.stats.kendalltau``),
and the share of matchups whose side of 0.5 agrees with the reference. Run from the repository root:

    OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 nice -n 19 python papers/meta_solvers/adaptive_vs_fixed.py \\
        --reference 2000 --learned /path/P-gen01 /path/E-gen01 ...
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from skyduel.egta import EmpiricalGame
from skyduel.egta.adaptive import AdaptiveEvaluationConfig, engine_player, evaluate_adaptive
from skyduel.egta.evaluation import Matchup
from skyduel.game import PURSUIT_EVASION, pursuit_evasion_player

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


class _Fresh:
    """A handcrafted policy rebuilt at each pass (``reset(None)``), as in benchmarks/egta.py."""

    def __init__(self, name: str, base: str, **params: Any) -> None:
        from skyduel.oracles import make_policy

        self._make = lambda: make_policy(base, **params)
        self.inner = self._make()
        self.name, self.role = name, self.inner.role

    def reset(self, mask: Any = None, rng: Any = None) -> None:
        if mask is None:
            self.inner = self._make()
            return
        self.inner.reset(mask, rng)

    def act(self, obs: Any, index: Any = None) -> Any:
        return self.inner.act(obs, index)


def _policies(learned: list[str]) -> dict[str, Any]:
    """13 distinct pursuers and 13 distinct evaders (handcrafted variants filling up to 13 per role)."""
    from skyduel.oracles.ppo import load_policy

    policies: dict[str, Any] = {}
    for path in [str(ROOT / "tests/hardware/data/quick_pursuer.pt"), *learned]:
        policy = load_policy(path)
        source = Path(path)
        label = source.name if source.is_dir() else (source.parent.name if source.stem == "policy"
                                                     else source.stem)
        name = policy.name = f"learned-{label}"
        policies[name] = policy
    pursuers = [("frpn", "frpn", {}), ("frpn-v2.5", "frpn", {"max_speed": 2.5}),
                ("frpn-v1.5", "frpn", {"max_speed": 1.5}), ("frpn-g2", "frpn", {"gain": 2.0}),
                ("frpn-w0.6", "frpn", {"weight": 0.6}), ("frpn-g10", "frpn", {"gain": 10.0}),
                ("pure-v1", "pure_pursuit", {}), ("pure-v1.5", "pure_pursuit", {"max_speed": 1.5}),
                ("pure-v2", "pure_pursuit", {"max_speed": 2.0}),
                ("pure-v2.5", "pure_pursuit", {"max_speed": 2.5}),
                ("pure-v3", "pure_pursuit", {"max_speed": 3.0}),
                ("pure-v0.7", "pure_pursuit", {"max_speed": 0.7})]
    evaders = [("hover", "hover", {}), ("circle", "circle", {}), ("lemniscate", "lemniscate", {}),
               ("trajectories", "trajectories", {}), ("apf", "apf", {}),
               ("apf-v1", "apf", {"max_speed": 1.0}), ("apf-v1.5", "apf", {"max_speed": 1.5}),
               ("apf-v2.5", "apf", {"max_speed": 2.5}), ("apf-r1.5", "apf", {"pursuer_radius": 1.5}),
               ("apf-s0", "apf", {"swirl": 0.0}), ("apf-w0.4", "apf", {"wall_radius": 0.4}),
               ("apf-v3", "apf", {"max_speed": 3.0})]
    for role, table in (("pursuer", pursuers), ("evader", evaders)):
        have = sum(str(p.role) == role for p in policies.values())
        for name, base, params in table[:max(13 - have, 0)]:
            policies[name] = _Fresh(name, base, **params)
    return policies


def _game(policies: dict[str, Any]) -> EmpiricalGame:
    """An empty game with the policies as members."""
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for name, policy in policies.items():
        game.add_member(name=name, role=str(policy.role))
    return game


def _fixed(game: EmpiricalGame, play: Any, episodes: int) -> None:
    """Play ``episodes`` per matchup in one block each."""
    matchups = [Matchup(p, e, episodes) for p in game.names("pursuer") for e in game.names("evader")]
    game.record_frame(play(matchups))


def _agreement(game: EmpiricalGame, reference: EmpiricalGame) -> dict[str, float]:
    """Kendall tau of both rankings and the share of matchups on the reference's side of 0.5."""
    rates, truth = game.win_rates().to_numpy(), reference.win_rates().to_numpy()
    tau_p = stats.kendalltau(rates.mean(axis=1), truth.mean(axis=1)).statistic
    tau_e = stats.kendalltau(-rates.mean(axis=0), -truth.mean(axis=0)).statistic
    decided = np.abs(truth - 0.5) > 0.0
    sign = float(np.mean((rates > 0.5)[decided] == (truth > 0.5)[decided]))
    return {"episodes": int(game.episode_counts().to_numpy().sum()), "tau_pursuers": float(tau_p),
            "tau_evaders": float(tau_e), "side_of_half_agreement": sign}


def main() -> None:
    """Evaluate the reference, the fixed and the adaptive tables and write the result files."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", type=int, default=2000, help="episodes per matchup of the reference")
    parser.add_argument("--fixed", type=int, default=600, help="episodes per matchup of the fixed protocol")
    parser.add_argument("--repeats", type=int, default=1, help="independent fixed/adaptive pairs (seeds)")
    parser.add_argument("--learned", nargs="*", default=[], help="extra policy.pt files or member folders")
    parser.add_argument("--max-games", type=int, default=4096, help="parallel games per engine pass")
    parser.add_argument("--initial", type=int, default=64, help="adaptive: episodes per matchup, round 1")
    parser.add_argument("--batch", type=int, default=32, help="adaptive: episodes per pick, later rounds")
    parser.add_argument("--round", type=int, default=2048, help="adaptive: most episodes per later round")
    parser.add_argument("--out", default=str(HERE / "results"), help="output folder")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    policies = _policies(args.learned)
    player = pursuit_evasion_player(condition="training")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    reference_path = out / f"adaptive_reference_{args.reference}"
    start = time.perf_counter()
    if (reference_path / "manifest.json").is_file():
        reference = EmpiricalGame.load(reference_path)  # resume: the reference is the costly part
    else:
        reference = _game(policies)
        _fixed(reference, engine_player(player, policies, seed=10_000, max_games=args.max_games),
               args.reference)
        reference.save(reference_path)
    reference_seconds = time.perf_counter() - start
    config = AdaptiveEvaluationConfig(initial_episodes=args.initial, batch_episodes=args.batch,
                                      round_episodes=args.round, budget_per_matchup=args.fixed,
                                      max_episodes=args.reference)
    rows = []
    for repeat in range(args.repeats):
        play = engine_player(player, policies, seed=repeat, max_games=args.max_games)
        fixed = _game(policies)
        _fixed(fixed, play, args.fixed)
        rows.append({"protocol": f"fixed {args.fixed}", "repeat": repeat, **_agreement(fixed, reference)})
        adaptive = _game(policies)
        result = evaluate_adaptive(adaptive, play, config)
        rows.append({"protocol": "adaptive", "repeat": repeat, "rounds": len(result.rounds),
                     "stopped": result.stopped, **_agreement(adaptive, reference)})
        print(pd.DataFrame(rows).to_string(index=False), flush=True)
    frame = pd.DataFrame(rows)
    frame.to_csv(out / "adaptive_vs_fixed.csv", index=False)
    meta = {"reference_episodes": args.reference, "fixed_episodes": args.fixed, "repeats": args.repeats,
            "members": {role: reference.names(role) for role in reference.roles},
            "learned": ["tests/hardware/data/quick_pursuer.pt", *args.learned],
            "adaptive_config": dataclasses.asdict(config), "condition": "training",
            "reference_seconds": reference_seconds}
    (out / "adaptive_vs_fixed.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
