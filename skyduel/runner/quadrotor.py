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

from skyduel.errors import ConfigError
from skyduel.io import atomic_write_with
from skyduel.policy import Policy, Role
from skyduel.runner.backend import Rollout
from skyduel.runner.config import RunConfig
from skyduel.runner.members import Member
from skyduel.runner.store import COUNT_COLUMNS

__all__ = ["QuadrotorBackend", "game_config_of", "ppo_config_of"]


def game_config_of(config: RunConfig) -> Any:
    """The ``GameConfig`` of a run (``config.game``, typed and checked when the config was made)."""
    return config.game


def ppo_config_of(config: RunConfig) -> Any:
    """The ``PPOConfig`` of a run (``config.ppo``: the preset, the ``ppo`` table and the top-level keys)."""
    return config.ppo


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

    def policy(self, member: Member, num_envs: int, seed: int) -> Policy:
        """Build the policy of ``member`` for ``num_envs`` game slots."""
        if member.learned:
            from skyduel.oracles.ppo import load_policy

            folder = self.members_root / member.role.value / member.name
            return load_policy(folder, member.role, device=self.config.device, name=member.name)
        from skyduel.oracles import make_policy

        return make_policy(member.name, num_envs, self.game_config, seed)

    # ----- training ------------------------------------------------------------------------------

    def train(self, role: Role, opponents: Sequence[Member], probabilities: np.ndarray, frames: int,
              warm_start: Member | None, seed: int, folder: Path, oracle: str = "ppo") -> pd.DataFrame:
        """PPO best response against the mixture, warm-started from the previous generation's full agent.

        ``oracle = "imitation:<teacher>"`` first clones the teacher by DAgger against the same mixture
        (``imitation_log.csv``) and fine-tunes that actor-critic with ``frames`` of PPO (fresh optimizer).
        """
        from skyduel.oracles.ppo import PPOOracle

        learner = PPOOracle(self.ppo_config, self.game_config, progress=self.progress, tensorboard=False)
        mixture = [float(p) for p in probabilities]
        start: Any = None
        mode = None
        if oracle.startswith("imitation:"):
            start = self._imitate(oracle.partition(":")[2], role, opponents, mixture, seed, folder)
            mode = "policy"
        elif oracle != "ppo":
            raise ConfigError(f"unknown oracle {oracle!r}; known: ppo, imitation:<teacher>")
        elif warm_start is not None:
            start = self.members_root / warm_start.role.value / warm_start.name / "policy.pt"
        policies = [self.policy(member, self.ppo_config.num_envs, seed + index)
                    for index, member in enumerate(opponents)]
        judges = None
        if self.ppo_config.selection_points > 0:  # separate instances: stateful opponents keep per-slot state
            judges = [self.policy(member, self.ppo_config.selection_games, seed + index)
                      for index, member in enumerate(opponents)]
        learner.best_response(role, policies, mixture, frames=frames, warm_start=start, seed=seed,
                              log_dir=folder, name=folder.name, warm_start_mode=mode,
                              selection_opponents=judges, select_start=oracle != "ppo",
                              kickstart=self._kickstart(role, seed))
        history = learner.last_trainer.history if learner.last_trainer is not None else []
        return pd.DataFrame(history)

    def _kickstart(self, role: Role, seed: int) -> Any:
        """The teacher distillation of ``role``'s PPO runs: its generation-0 imitation teacher, when
        ``pretrain.imitation.kickstart_steps`` > 0 (None otherwise)."""
        from skyduel.oracles.ppo.kickstart import Kickstart

        oracle = self.config.pretrain.oracle(role.value)
        imitation = self.config.pretrain.imitation
        if not oracle.startswith("imitation:") or imitation.kickstart_steps == 0:
            return None
        from skyduel.oracles import make_policy

        teacher = make_policy(oracle.partition(":")[2], self.ppo_config.num_envs, self.game_config, seed)
        return Kickstart(teacher, imitation.kickstart_steps, learning_rate=imitation.kickstart_learning_rate)

    def _imitate(self, teacher: str, role: Role, opponents: Sequence[Member], mixture: list[float], seed: int,
                 folder: Path) -> dict[str, Any]:
        """DAgger of ``teacher`` against the mixture; return the checkpoint PPO starts from."""
        from skyduel.oracles.imitation import ImitationOracle

        imitation = self.config.pretrain.imitation
        policies = [self.policy(member, imitation.num_envs, seed + index)
                    for index, member in enumerate(opponents)]
        oracle = ImitationOracle(teacher, imitation, self.ppo_config, self.game_config)
        _, payload = oracle.best_response(role, policies, mixture, seed=seed, name=folder.name)
        frame = pd.DataFrame(oracle.history)
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_with(folder / "imitation_log.csv", lambda path: frame.to_csv(path, index=False))
        return payload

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
