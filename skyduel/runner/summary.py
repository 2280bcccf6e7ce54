"""A run directory as the report reads it: its ``RunSummary`` and its final-evaluation ``EmpiricalGame``.

This module is the one place that knows which files of a run directory the report needs
(``config.toml``, ``progress.json``, ``mixtures.parquet``, ``members/<role>/<member>/``, the
``game/evaluation`` empirical game, the recorded engagements under ``report/tables`` and, on request, the
exploits cached under ``exploit/``); ``skyduel.reports`` gets plain objects and never opens a run's files.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from skyduel.config import read_toml
from skyduel.egta import EmpiricalGame
from skyduel.errors import ConfigError
from skyduel.game.outcome import PURSUIT_EVASION
from skyduel.policy import ROLES
from skyduel.reports.exploit import CachedExploit
from skyduel.reports.run import RunMember, RunSummary
from skyduel.runner.agents import read_agents
from skyduel.runner.members import read_member

__all__ = ["load_evaluation_game", "load_exploits", "load_run_summary", "load_selection_records",
           "load_training_logs", "write_run_report"]

_ROLES = ("pursuer", "evader")


def load_training_logs(root: str | Path) -> pd.DataFrame:
    """All complete members' ``train_log.csv`` stacked, with ``role`` and ``generation`` columns."""
    frames = []
    for path in sorted(Path(root).glob("members/*/*/train_log.csv")):
        member = read_member(path.parent)
        if member is None:
            continue
        frames.append(pd.read_csv(path).assign(role=member.role.value, generation=int(member.generation)))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def load_evaluation_game(root: str | Path) -> EmpiricalGame:
    """The run's final-evaluation empirical game (``game/evaluation``; empty before any evaluation)."""
    root = Path(root)
    if not (root / "game" / "outcomes.parquet").is_file():
        raise ConfigError(f"{root} has no outcomes yet (game/outcomes.parquet); run it first")
    folder = root / "game" / "evaluation"
    if (folder / "manifest.json").is_file():
        return EmpiricalGame.load(folder)
    return EmpiricalGame(scheme=PURSUIT_EVASION)


def _members(root: Path, game: EmpiricalGame | None) -> tuple[RunMember, ...]:
    """Learned members from their folders (complete ones only), then the game's handcrafted members."""
    members = []
    for role in _ROLES:
        folder = root / "members" / role
        children = sorted(path for path in folder.iterdir() if path.is_dir()) if folder.is_dir() else []
        for child in children:
            member = read_member(child)
            if member is not None and member.learned:
                members.append(RunMember(member.name, role, member.generation, "learned", child))
    if game is not None:
        members += [RunMember(member.name, role, member.generation, "handcrafted")
                    for role in _ROLES for member in game.members(role) if member.kind == "handcrafted"]
    return tuple(members)


def load_selection_records(members: Sequence[RunMember]) -> dict[str, dict]:
    """The checkpoint-selection record of each learned member whose ``policy.pt`` carries one (what
    ``write_run_report`` puts in ``RunSummary.selections``; ``load_run_summary`` leaves it empty, as reading
    every member's full checkpoint is the report's need alone)."""
    from skyduel.oracles.ppo.checkpoint import load_checkpoint

    records = {}
    for member in members:
        if member.folder is None or not (member.folder / "policy.pt").is_file():
            continue
        selection = load_checkpoint(member.folder).get("metadata", {}).get("selection")
        if selection:
            records[member.name] = selection
    return records


def _game_config(root: Path) -> object | None:
    """The run's ``GameConfig``, None when its ``[game]`` table cannot be read."""
    from skyduel.replay import run_game_config

    try:
        return run_game_config(root)
    except (ConfigError, ImportError, TypeError):
        return None


def _solver_name(solver: object) -> str:
    """The meta-solver's name from a saved ``[method]`` table (a table with ``name``, or an older string)."""
    return str(solver.get("name", "?")) if isinstance(solver, dict) else str(solver)


def _solver_params(method: dict) -> dict:
    """The meta-solver's parameters: the ``[method.meta_solver]`` table less its name, or older ``params``."""
    solver = method.get("meta_solver")
    if isinstance(solver, dict):
        return {key: value for key, value in solver.items() if key != "name"}
    return dict(method.get("params", {}))


def _role_num_envs(config: dict) -> dict[str, int]:
    """Each role's own PPO game count (``oracles.<role>_num_envs``) where it differs from ``num_envs``."""
    oracles = config.get("oracles", {})
    counts = {role.value: int(oracles.get(f"{role.value}_num_envs", 0) or 0) for role in ROLES}
    return {role: count for role, count in counts.items() if count and count != config.get("num_envs")}


def load_run_summary(root: str | Path, game: EmpiricalGame | None = None) -> RunSummary:
    """Read the summary of the run in ``root``; ``game`` (its evaluation game) adds handcrafted members."""
    root = Path(root)
    if not (root / "config.toml").is_file():
        raise ConfigError(f"{root} is not a run directory (no config.toml)")
    config = read_toml(root / "config.toml")
    method = config.get("method", {})
    progress_path = root / "progress.json"
    progress = json.loads(progress_path.read_text(encoding="utf-8")) if progress_path.is_file() else {}
    completed = tuple(progress.get("completed", []))
    times = {str(step): float(seconds) for step, seconds in progress.get("times", {}).items()}
    mixtures_path = root / "mixtures.parquet"
    rollouts_path = root / "report" / "tables" / "rollouts.parquet"
    from skyduel.runner.hardening import hardened_records  # late: hardening reads this module's game

    return RunSummary(
        name=str(root), method=str(method.get("name", "?")), seed=int(config.get("seed", 0)),
        generations=int(config.get("generations", 0)), members=_members(root, game),
        meta_solver=_solver_name(method.get("meta_solver")), meta_params=_solver_params(method),
        opponents=str(method.get("opponents")), frames_per_oracle=int(config.get("frames_per_oracle", 0)),
        num_envs=int(config.get("num_envs", 0)), role_num_envs=_role_num_envs(config),
        world=str(config.get("world", config.get("backend"))),
        mixtures=pd.read_parquet(mixtures_path) if mixtures_path.is_file() else pd.DataFrame(),
        training_logs=load_training_logs(root), completed=completed, step_seconds=times,
        wall_seconds=float(progress.get("wall_seconds", 0.0)) or sum(times.values()),
        finished="final/evaluate" in completed, resume_command=f"skyduel run --resume {root}",
        game_config=_game_config(root),
        rollouts=pd.read_parquet(rollouts_path) if rollouts_path.is_file() else pd.DataFrame(),
        rollouts_time=rollouts_path.stat().st_mtime if rollouts_path.is_file() else 0.0,
        agents={role.value: agent for role, agent in read_agents(root).items()},
        hardened=hardened_records(root))


def load_exploits(root: str | Path, labels: Sequence[str] | None = None) -> tuple[CachedExploit, ...]:
    """The exploits cached under ``root/exploit`` (all, or the cache folders ``labels`` name), read with
    ``skyduel.runner.exploit``'s readers; an unknown label or a damaged file is a ``ConfigError``."""
    from skyduel.runner.exploit import cached_exploits, read_exploit_result, read_manifest

    exploits = []
    for label, kind, folder in cached_exploits(Path(root), labels):
        manifest = read_manifest(folder)
        exploits.append(CachedExploit(label, kind, read_exploit_result(folder), int(manifest["games"]),
                                      str(manifest.get("oracle", ""))))
    return tuple(exploits)


def write_run_report(root: str | Path, *, scorecard_episodes: int | None = None, replays: bool = True,
                     exploit_labels: Sequence[str] | None = None) -> Path:
    """Rebuild ``root/report`` from the run directory; return the path of ``report.md``.

    ``exploit_labels``: add the "Exploitability" section over the cached exploits those labels name (empty:
    every cached one; None: no section). The cache is read before anything is written, so a bad label
    leaves the report as it was."""
    from skyduel.reports import build_report

    root = Path(root)
    if not (root / "config.toml").is_file():
        raise ConfigError(f"{root} is not a run directory (no config.toml)")
    exploits = load_exploits(root, exploit_labels) if exploit_labels is not None else None
    game = load_evaluation_game(root)
    summary = load_run_summary(root, game)
    # Only the report shows the selection records, and they live in the members' full checkpoints: read
    # them here rather than in every load_run_summary (results.py reads every run's summary).
    summary = dataclasses.replace(summary, selections=load_selection_records(summary.members))
    return build_report(game, summary, root / "report",
                        scorecard_episodes=scorecard_episodes, replays=replays, exploits=exploits)
