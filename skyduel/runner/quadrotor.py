"""The paper's world: PPO best responses in ``PursuitEvasionEnv`` and evaluation with the matchup engine.

Learned members are ``members/<role>/<name>/policy.pt`` (full PPO agent, loaded as a deterministic actor);
handcrafted members come from ``skyduel.oracles.make_policy``. Evaluation runs every pair of a chunk in one
vectorized pass of the matchup engine (``skyduel.game.pursuit_evasion_player``, per-matchup generators), under
``training`` (randomized spawn, Table I randomization) or ``evaluation`` conditions (paper's spawn within
0.1 m, nominal dynamics); actors are deterministic in both.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from skyduel.egta.oracle import LoggingOracle
from skyduel.oracles.registry import OracleContext, make_oracle
from skyduel.oracles.stored import StoredMember, save_member_policy
from skyduel.policy import Policy, Role
from skyduel.runner.config import RunConfig
from skyduel.runner.members import Member
from skyduel.runner.store import COUNT_COLUMNS
from skyduel.runner.world import Rollout

__all__ = ["QuadrotorWorld"]


class QuadrotorWorld:
    """``World`` over the quadrotor game, the PPO oracle and the handcrafted oracles."""

    def __init__(self, config: RunConfig, members_root: Path, progress: bool = False) -> None:
        """Bind the run's typed game and PPO settings (checked when the config was made)."""
        self.config = config
        self.members_root = Path(members_root)
        self.progress = progress
        self.game_config = config.game
        self.ppo_config = config.ppo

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

    def oracle_context(self, role: Role | None = None) -> OracleContext:
        """What the registered oracles get from this run: game, PPO and imitation settings, device; for a
        ``role``, its PPO settings use that role's game count (``oracles.<role>_num_envs``) and geofence
        (``oracles.geofence``)."""
        ppo = self.ppo_config
        if role is not None and ppo is not None:
            count = self.config.oracles.num_envs(role.value, ppo.num_envs)
            ppo = dataclasses.replace(ppo, num_envs=count) if count != ppo.num_envs else ppo
            geofence = self.config.oracles.geofence_for(role.value)
            if geofence is not None:
                ppo = dataclasses.replace(ppo, geofence=geofence)
        return OracleContext(self.game_config, ppo, self.config.oracles.imitation, self.config.device,
                             self.progress)

    def train(self, role: Role, opponents: Sequence[Member], probabilities: np.ndarray, frames: int,
              warm_start: Member | None, seed: int, folder: Path, oracle: str = "ppo") -> pd.DataFrame:
        """Run the registered ``oracle`` against the mixture into ``folder``; return its training log.

        The oracle gets the opponents and the warm start as ``StoredMember`` objects; what it returns is
        stored in ``folder`` unless it wrote its own member files there (``skyduel.oracles.stored``).
        """
        start = time.perf_counter()
        learner = make_oracle(oracle, self.oracle_context(role))
        result = learner.best_response(role.value, [self.stored(member) for member in opponents],
                                       np.asarray(probabilities, dtype=np.float64), budget=frames,
                                       warm_start=self.stored(warm_start) if warm_start is not None else None,
                                       seed=seed, folder=folder)
        save_member_policy(folder, result)
        log = learner.log if isinstance(learner, LoggingOracle) else None
        frame = pd.DataFrame(log) if log else pd.DataFrame(columns=["frames"])
        # The whole call: an imitation oracle's cloning and critic fit come before its PPO log starts.
        frame.attrs["seconds"] = time.perf_counter() - start
        return frame

    # ----- evaluation ----------------------------------------------------------------------------

    def _chunks(self, pairs: Sequence[tuple[Member, Member]],
                episodes: int) -> list[list[tuple[Member, Member]]]:
        """Split pairs so each pass has at most ``evaluation.num_envs`` games (one matchup at least)."""
        per_pass = max(1, self.config.evaluation.num_envs // max(episodes, 1))
        return [list(pairs[start:start + per_pass]) for start in range(0, len(pairs), per_pass)]

    def evaluate(self, pairs: Sequence[tuple[Member, Member]], episodes: int, condition: str,
                 seed: int) -> pd.DataFrame:
        """Outcome counts of each pair; one vectorized pass of the matchup engine per chunk of pairs."""
        from skyduel.game import Matchup, pursuit_evasion_player
        from skyduel.progress import progress_bar as tqdm  # bars on a terminal, lines in a log

        backend = "numpy" if self.config.device == "cpu" else "torch"
        play = pursuit_evasion_player(self.game_config, condition, backend=backend, device=self.config.device)
        frames = []
        chunks = self._chunks(pairs, episodes)
        for chunk in tqdm(chunks, desc=f"evaluate ({condition})", unit="pass", disable=not self.progress,
                          leave=False):
            total = episodes * len(chunk)
            members = {m.name: m for pair in chunk for m in pair}
            policies = {name: self.policy(member, total, seed) for name, member in members.items()}
            frames.append(play(policies, [Matchup(p.name, e.name, episodes) for p, e in chunk], seed))
        if not frames:
            return pd.DataFrame(columns=["pursuer", "evader", "condition", *COUNT_COLUMNS, "episodes"])
        result = pd.concat(frames, ignore_index=True)
        result["condition"] = condition
        for column in (*COUNT_COLUMNS, "episodes"):
            result[column] = result[column].astype(np.int64)
        return result

    # ----- rollouts for plots --------------------------------------------------------------------

    def rollouts(self, pursuer: Member, evader: Member, count: int, seed: int) -> list[Rollout]:
        """Play ``count`` evaluation-condition engagements (one matchup block) and record both drones'
        positions before every step of each game's first episode."""
        from skyduel.game import Matchup, play_first_episodes, pursuit_evasion_setup

        factory, initial = pursuit_evasion_setup(self.game_config, "evaluation")
        policies = {member.name: self.policy(member, count, seed) for member in (pursuer, evader)}
        played = play_first_episodes(factory, policies, [Matchup(pursuer.name, evader.name, count)],
                                     seed=seed, initial_conditions=initial,
                                     trace=lambda env: env.sim.state.to_numpy().pos.astype(np.float64))
        positions = played.trace  # (T, 2 count, 3): pursuers first
        steps = played.statistics["length"].astype(np.int64)
        return [{"pursuer": positions[:steps[game], game], "evader": positions[:steps[game], count + game],
                 "outcome": int(played.outcome[game])} for game in range(count)]
