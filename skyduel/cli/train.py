"""``skyduel train``: one PPO best response against named handcrafted opponents or a saved policy.

Writes ``DIR/policy.pt`` (the full agent, for ``skyduel evaluate`` and warm starts), ``DIR/policy.onnx``,
``DIR/config.toml`` (the resolved PPO and game configs and the command's settings) and
``DIR/train_log.csv``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import tomli_w

from skyduel.config import from_dict, read_toml, to_dict
from skyduel.errors import ConfigError
from skyduel.io import atomic_write_text
from skyduel.policy import Policy, Role, opposite

__all__ = ["add_parser", "build_opponents", "run"]


def add_parser(subparsers: Any) -> None:
    """Register ``skyduel train``."""
    parser = subparsers.add_parser(
        "train", help="train one PPO policy against handcrafted opponents or a saved policy",
        description="Train one PPO pursuer or evader as a best response to a uniform mixture of named\n"
                    "handcrafted opponents, or to a saved policy. Writes DIR/policy.pt (the full agent,\n"
                    "for `skyduel evaluate` and warm starts), DIR/policy.onnx (for deployment),\n"
                    "DIR/config.toml and DIR/train_log.csv. A --config whose [ppo] table sets\n"
                    "selection_points > 0 scores that many checkpoints against the opponents and keeps one\n"
                    "by its selection_rule, as a run's best responses do; the presets keep the last agent.",
        epilog="example:\n"
               "  skyduel train --role pursuer --against trajectories --preset cpu --frames"
               " 8000000 --seed 0 --out runs/p0",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--role", required=True, choices=[role.value for role in Role], help="role to train")
    parser.add_argument("--against", required=True,
                        help="opponents: registered policy names separated by commas (uniform mixture), or "
                             "the path of a policy.pt / run folder")
    parser.add_argument("--allow-heldout", action="store_true",
                        help="let --against name held-out opponents (skyduel.oracles.heldout); the policy "
                             "trained is then no longer scored on an unseen pool, so --pool heldout says "
                             "nothing about it")
    parser.add_argument("--preset", default="cpu", choices=["cpu", "paper"], help="PPO preset (default cpu)")
    parser.add_argument("--config", type=Path, default=None,
                        help="TOML file with optional [ppo] and [game] tables overriding the preset/defaults")
    parser.add_argument("--frames", type=int, default=None, help="learner frames (default: the preset's)")
    parser.add_argument("--num-envs", type=int, default=None, help="parallel games (default: the preset's)")
    parser.add_argument("--device", default=None, help="torch device, e.g. cpu or cuda (default: cpu)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the agent, the game and the opponents")
    parser.add_argument("--warm-start", type=Path, default=None, help="policy.pt (or folder) to start from")
    parser.add_argument("--warm-start-mode", choices=["full", "policy", "fresh"], default=None,
                        help="what a warm start loads (default: the config's, 'full')")
    parser.add_argument("--out", required=True, type=Path, help="output folder")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run)


def _read_overrides(path: Path | None) -> dict[str, Any]:
    """The tables of a ``--config`` TOML file."""
    if path is None:
        return {}
    data = read_toml(path, label="--config:")
    unknown = sorted(set(data) - {"ppo", "game", "train"})
    if unknown:
        raise ConfigError(f"--config: unknown tables {', '.join(unknown)}; known: ppo, game, train (ignored)")
    for table, value in data.items():
        if not isinstance(value, dict):
            raise ConfigError(f"--config: {table} must be a table ([{table}]), got {type(value).__name__}")
    return data


def _resolve_configs(args: argparse.Namespace) -> tuple[Any, Any]:
    """The PPO config (preset, then file, then flags) and the game config."""
    from skyduel.game import GameConfig
    from skyduel.oracles.ppo import PPOConfig, preset

    overrides = _read_overrides(args.config)
    ppo = to_dict(preset(args.preset))
    ppo.update(overrides.get("ppo", {}))
    for key, value in (("frames", args.frames), ("num_envs", args.num_envs), ("device", args.device),
                       ("warm_start_mode", args.warm_start_mode)):
        if value is not None:
            ppo[key] = value
    game = from_dict(GameConfig, overrides.get("game", {}), "game")
    return from_dict(PPOConfig, ppo, "ppo"), game


def build_opponents(against: str, role: Role, num_envs: int, game_config: Any, seed: int,
                    allow_heldout: bool = False) -> list[Policy]:
    """Opponent policies for ``role`` from ``--against``: a saved policy path, or registered names (the
    held-out pool only with ``allow_heldout``)."""
    from skyduel.oracles.ppo import load_policy

    opponent_role = opposite(role)
    if Path(against).exists():
        return [load_policy(against, role=opponent_role)]
    names = [name.strip() for name in against.split(",") if name.strip()]
    if not names:
        raise ConfigError("--against: give at least one policy name or a policy path")
    from skyduel.oracles import make_policy, policy_entry
    from skyduel.oracles.heldout import check_not_heldout

    if not allow_heldout:
        check_not_heldout("--against", names)  # a training path; --allow-heldout lifts it
    opponents = []
    for index, name in enumerate(names):
        entry = policy_entry(name)
        if entry.role is not opponent_role:
            raise ConfigError(f"--against: {name!r} is a {entry.role.value} policy; training a {role.value} "
                              f"needs {opponent_role.value} opponents")
        opponents.append(make_policy(name, num_envs, game_config, seed + 1000 * (index + 1)))
    return opponents


def run(args: argparse.Namespace) -> int:
    """Train and write the outputs; print a one-line summary."""
    if args.seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {args.seed}")
    import torch

    from skyduel.oracles.ppo import PPOOracle

    torch.set_num_threads(1)
    role = Role(args.role)
    ppo_config, game_config = _resolve_configs(args)
    if ppo_config.device.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError("--device cuda: no CUDA GPU is available")
    opponents = build_opponents(args.against, role, ppo_config.num_envs, game_config, args.seed,
                                args.allow_heldout)
    args.out.mkdir(parents=True, exist_ok=True)
    settings = {"role": role.value, "against": args.against, "allow_heldout": args.allow_heldout,
                "preset": args.preset, "seed": args.seed,
                "warm_start": str(args.warm_start) if args.warm_start else ""}
    document = {"train": settings, "ppo": to_dict(ppo_config), "game": to_dict(game_config)}
    atomic_write_text(args.out / "config.toml", tomli_w.dumps(document))
    oracle = PPOOracle(ppo_config, game_config, progress=not args.no_progress)
    start = time.perf_counter()
    # With [ppo] selection_points > 0 the checkpoints are scored against the same opponents and one is kept,
    # by the config's rule, as in a run's best responses (the presets score none: the last agent is kept).
    oracle.train(role, opponents, [1.0 / len(opponents)] * len(opponents),
                 frames=ppo_config.frames, warm_start=args.warm_start, seed=args.seed,
                 log_dir=args.out, name=args.out.name, selection_opponents=opponents)
    elapsed = time.perf_counter() - start
    trainer = oracle.last_trainer
    last = trainer.history[-1] if trainer.history else {}
    print(f"trained {role.value} for {trainer.frames} frames in {elapsed:.0f} s "
          f"({trainer.frames / max(elapsed, 1e-9):.0f} frames/s); last rollout win rate "
          f"{last.get('episode/win_rate', float('nan')):.3f}; wrote {args.out}/policy.pt")
    return 0


