"""Engagements to replay: one simulated game of two policies, or the engage phase of a hardware trial log.

``simulate_engagement`` plays one game under the evaluation protocol with the matchup engine
(``skyduel.game.play_first_episodes``: the spawn, the trajectory evader's path and any policy randomness
drawn from ``matchup_rng(seed, ...)``) and records both drones' positions every policy step.
``trial_engagement`` reads a trial's parquet log (``skyduel.hardware.trial_log``) and keeps its
engage-phase ticks. ``skyduel.reports.replay`` draws either.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from skyduel.errors import ConfigError
from skyduel.policy import Policy
from skyduel.reports.replay import Engagement

__all__ = ["run_game_config", "run_member", "simulate_engagement", "trial_engagement"]


def run_game_config(root: str | Path) -> Any:
    """The ``GameConfig`` of a run directory (its ``config.toml``'s ``[game]`` table over the defaults)."""
    from skyduel.config import from_dict, read_toml
    from skyduel.game import GameConfig

    path = Path(root) / "config.toml"
    if not path.is_file():
        raise ConfigError(f"{root} is not a run directory (no config.toml)")
    return from_dict(GameConfig, read_toml(path).get("game", {}), "game")


def run_member(root: str | Path, spec: str, role: str) -> str:
    """Resolve ``spec`` within a run: ``final`` (newest learned member of ``role``), ``agent`` (the run's
    deployable agent, ``RUN/agents/<role>``), a member name (``P-gen02``: its folder), or anything else
    unchanged (a handcrafted name or a path)."""
    from skyduel.runner.members import read_member

    if spec == "agent":
        agent = Path(root) / "agents" / role
        if not (agent / "agent.json").is_file():
            raise ConfigError(f"{root}: no deployable {role} agent yet (it is written after the final "
                              "evaluation; skyduel run --resume finishes the run)")
        return str(agent)
    folder = Path(root) / "members" / role
    if spec == "final":
        found = (read_member(child) for child in sorted(folder.glob("*")))
        members = [m for m in found if m is not None and m.learned]
        if not members:
            raise ConfigError(f"{root}: no learned {role} member to call 'final'")
        return str(folder / max(members, key=lambda m: m.generation).name)
    if (folder / spec / "policy.pt").is_file():
        return str(folder / spec)
    return spec


def simulate_engagement(pursuer: Policy, evader: Policy, seed: int = 0, config: Any | None = None,
                        title: str | None = None) -> Engagement:
    """Play one evaluation-condition game of ``pursuer`` vs ``evader`` (game ``seed``) and record it."""
    from skyduel.game import GameConfig, Matchup, play_first_episodes, pursuit_evasion_setup

    config = config if config is not None else GameConfig()
    factory, initial = pursuit_evasion_setup(config, "evaluation")
    names = (str(pursuer.name), str(evader.name))
    # Positions before each step: a finished game is reset inside the step, so the last sample is the
    # state one policy step before the outcome (as in the report's trajectory rollouts).
    played = play_first_episodes(factory, dict(zip(names, (pursuer, evader), strict=True)),
                                 [Matchup(*names, 1)], seed=seed, initial_conditions=initial,
                                 trace=lambda env: env.sim.state.to_numpy().pos.astype(np.float64))
    positions = played.trace  # (T, 2, 3): the pursuer, then the evader
    count = int(played.statistics["length"][0])
    return Engagement(np.arange(count) * config.dt, positions[:count, 0], positions[:count, 1],
                      int(played.outcome[0]), title or f"P {pursuer.name} vs E {evader.name} (seed {seed})")


def trial_engagement(path: str | Path, trial: int | None = None) -> Engagement:
    """The engage phase of one trial of a hardware trial log (the first trial unless ``trial`` is given)."""
    from skyduel.game import Outcome
    from skyduel.hardware.trial_log import read_trial_log

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such trial log")
    log = read_trial_log(path)
    trials = sorted(pd.unique(log["trial"]))
    if not trials:
        raise ConfigError(f"{path}: the log holds no trial")
    chosen = trials[0] if trial is None else trial
    if chosen not in trials:
        raise ConfigError(f"{path}: no trial {trial}; trials: {', '.join(map(str, trials))}")
    rows = log[(log["trial"] == chosen) & (log["phase"] == "engage")].sort_values("time")
    columns = [f"{role}_{axis}" for role in ("pursuer", "evader") for axis in "xyz"]
    rows = rows.dropna(subset=[c for c in columns if c in rows.columns])
    if rows.empty or any(c not in rows.columns for c in columns):
        raise ConfigError(f"{path}: trial {chosen} has no engage-phase positions to replay")
    final = str(rows["trial_outcome"].iloc[-1]) if "trial_outcome" in rows.columns else ""
    outcome = int(Outcome.__members__.get(final.upper(), Outcome.RUNNING))  # ABORTED, REFUSED: 0
    time = rows["time"].to_numpy(dtype=np.float64)
    xyz = {role: rows[[f"{role}_{axis}" for axis in "xyz"]].to_numpy(dtype=np.float64)
           for role in ("pursuer", "evader")}
    title = f"trial {chosen}: P {rows['pursuer'].iloc[0]} vs E {rows['evader'].iloc[0]} ({final or '?'})"
    return Engagement(time - time[0], xyz["pursuer"], xyz["evader"], outcome, title)
