"""The paper's backend: PPO best responses in ``PursuitEvasionEnv`` and evaluation with the egta engine.

Learned members are ``members/<role>/<name>/policy.pt`` (full PPO agent, loaded as a deterministic actor);
handcrafted members come from ``skyduel.oracles.make_policy``. Evaluation runs every pair of a chunk in one
vectorized pass of ``skyduel.egta.evaluation.evaluate_matchups`` with per-matchup generators, under
``training`` (randomized spawn, Table I randomization) or ``evaluation`` conditions (paper's spawn within
0.1 m, nominal dynamics); actors are deterministic in both.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from skyduel import config as config_io
from skyduel.errors import ConfigError
from skyduel.oracles.registry import OracleContext, make_oracle
from skyduel.oracles.stored import StoredMember, save_member_policy
from skyduel.policy import Policy, Role
from skyduel.runner.backend import Rollout
from skyduel.runner.config import RunConfig
from skyduel.runner.members import Member
from skyduel.runner.store import COUNT_COLUMNS

__all__ = ["QuadrotorBackend", "game_config_of", "ppo_config_of"]


def game_config_of(config: RunConfig) -> Any:
    """The ``GameConfig`` of a run: paper defaults with the ``game`` table applied (keys named on error)."""
    from skyduel.game import GameConfig

    try:
        return config_io.from_dict(GameConfig, config.game, "game")
    except ConfigError:
        raise
    except (TypeError, ValueError) as error:
        raise ConfigError(f"game: {error}") from error


def ppo_config_of(config: RunConfig) -> Any:
    """The ``PPOConfig`` of a run: the preset, the ``ppo`` table, then the run's ``num_envs`` and device."""
    from skyduel.oracles.ppo.config import PPOConfig, preset

    owned = {"num_envs": "num_envs", "device": "device", "frames": "frames_per_oracle"}
    for key, top_level in owned.items():
        if key in config.ppo:
            raise ConfigError(f"ppo.{key}: set it as the run's top-level {top_level!r} instead")
    base = config_io.to_dict(preset(config.ppo_preset))
    merged = {**base, **config.ppo, "num_envs": config.num_envs, "device": config.device}
    return config_io.from_dict(PPOConfig, merged, "ppo")


class QuadrotorBackend:
    """``Backend`` over the quadrotor game, the PPO oracle and the handcrafted oracles."""

    def __init__(self, config: RunConfig, members_root: Path, progress: bool = False) -> None:
        """Validate the game and PPO tables now, so a bad key fails before any training."""
        self.config = config
        self.members_root = Path(members_root)
        self.progress = progress
        self.game_config = game_config_of(config)
        self.ppo_config = ppo_config_of(config)

    # ----- policies ------------------------------------------------------------------------------

    def stored(self, member: Member) -> StoredMember:
        """``member`` as an oracle's opponent or warm start: it builds fresh policy instances on demand."""
        folder = self.members_root / member.role.value / member.name if member.learned else None
        return StoredMember(member.name, member.role, member.kind, folder, self.game_config,
                            self.config.device)

    def policy(self, member: Member, num_envs: int, seed: int) -> Policy:
        """Build the policy of ``member`` for ``num_envs`` game slots."""
        return self.stored(member).policy(num_envs, seed)

    # ----- training ------------------------------------------------------------------------------

    def oracle_context(self) -> OracleContext:
        """What the registered oracles get from this run: game, PPO and imitation settings, device."""
        return OracleContext(self.game_config, self.ppo_config, self.config.oracles.imitation,
                             self.config.device, self.progress)

    def train(self, role: Role, opponents: Sequence[Member], probabilities: np.ndarray, frames: int,
              warm_start: Member | None, seed: int, folder: Path, oracle: str = "ppo") -> pd.DataFrame:
        """Run the registered ``oracle`` against the mixture into ``folder``; return its training log.

        The oracle gets the opponents and the warm start as ``StoredMember`` objects; what it returns is
        stored in ``folder`` unless it wrote its own member files there (``skyduel.oracles.stored``).
        """
        learner = make_oracle(oracle, self.oracle_context())
        result = learner.best_response(role.value, [self.stored(member) for member in opponents],
                                       np.asarray(probabilities, dtype=np.float64), budget=frames,
                                       warm_start=self.stored(warm_start) if warm_start is not None else None,
                                       seed=seed, folder=folder)
        save_member_policy(folder, result)
        log = getattr(learner, "log", None)
        return pd.DataFrame(log) if log else pd.DataFrame(columns=["frames"])

    # ----- evaluation ----------------------------------------------------------------------------

    def _chunks(self, pairs: Sequence[tuple[Member, Member]],
                episodes: int) -> list[list[tuple[Member, Member]]]:
        """Split pairs so each pass has at most ``evaluation.num_envs`` games (one matchup at least)."""
        per_pass = max(1, self.config.evaluation.num_envs // max(episodes, 1))
        return [list(pairs[start:start + per_pass]) for start in range(0, len(pairs), per_pass)]

    def evaluate(self, pairs: Sequence[tuple[Member, Member]], episodes: int, condition: str,
                 seed: int) -> pd.DataFrame:
        """Outcome counts of each pair; one vectorized pass per chunk of pairs."""
        from skyduel.egta.evaluation import Matchup, evaluate_matchups, pursuit_evasion_setup
        from skyduel.progress import progress_bar as tqdm  # bars on a terminal, lines in a log

        backend = "numpy" if self.config.device == "cpu" else "torch"
        factory, initial = pursuit_evasion_setup(self.game_config, condition, backend=backend,
                                                 device=self.config.device)
        frames = []
        chunks = self._chunks(pairs, episodes)
        for chunk in tqdm(chunks, desc=f"evaluate ({condition})", unit="pass", disable=not self.progress,
                          leave=False):
            total = episodes * len(chunk)
            members = {m.name: m for pair in chunk for m in pair}
            policies = {name: self.policy(member, total, seed) for name, member in members.items()}
            matchups = [Matchup(p.name, e.name, episodes) for p, e in chunk]
            frames.append(evaluate_matchups(factory, policies, matchups, seed=seed,
                                            initial_conditions=initial))
        if not frames:
            return pd.DataFrame(columns=["pursuer", "evader", "condition", *COUNT_COLUMNS, "episodes"])
        result = pd.concat(frames, ignore_index=True)
        result["condition"] = condition
        for column in (*COUNT_COLUMNS, "episodes"):
            result[column] = result[column].astype(np.int64)
        return result

    # ----- rollouts for plots --------------------------------------------------------------------

    def rollouts(self, pursuer: Member, evader: Member, count: int, seed: int) -> list[Rollout]:
        """Play ``count`` evaluation-condition engagements and record both drones' positions."""
        from skyduel.egta.evaluation import Matchup, matchup_rng, pursuit_evasion_setup

        factory, initial = pursuit_evasion_setup(self.game_config, "evaluation")
        rng = matchup_rng(seed, Matchup(pursuer.name, evader.name, count))
        env = factory(count)
        obs, _ = env.reset(seed=seed, options=initial([(count, rng)]))
        policies = {"pursuer": self.policy(pursuer, count, seed), "evader": self.policy(evader, count, seed)}
        for policy in policies.values():
            policy.reset(np.ones(count, dtype=bool), rng)
        paths: dict[str, list[np.ndarray]] = {"pursuer": [], "evader": []}
        outcome = np.zeros(count, dtype=np.int64)
        ended_at = np.full(count, -1)
        max_steps = self.game_config.horizon_steps + 2
        for step in range(max_steps):
            positions = np.asarray(env.sim.state.to_numpy().pos, dtype=np.float64)
            paths["pursuer"].append(positions[:count])
            paths["evader"].append(positions[count:])
            actions = {role: policies[role].act(obs[role]) for role in ("pursuer", "evader")}
            obs, _, _, _, info = env.step(actions)
            finished = (np.asarray(info["outcome"]) != 0) & (ended_at < 0)
            outcome[finished] = np.asarray(info["outcome"])[finished]
            ended_at[finished] = step + 1
            if (ended_at >= 0).all():
                break
        ended_at[ended_at < 0] = len(paths["pursuer"])
        stacked = {role: np.stack(paths[role], axis=1) for role in paths}  # (count, T, 3)
        return [{"pursuer": stacked["pursuer"][game, :ended_at[game]],
                 "evader": stacked["evader"][game, :ended_at[game]], "outcome": int(outcome[game])}
                for game in range(count)]
