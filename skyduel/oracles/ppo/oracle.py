"""``PPOOracle``: trains an approximate best response against a frozen opponent mixture (paper, PSRO)."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from skyduel.errors import ConfigError
from skyduel.io import atomic_write_with
from skyduel.oracles.ppo.algorithm import PPO
from skyduel.oracles.ppo.checkpoint import (
    agent_from_checkpoint,
    checkpoint_payload,
    export_onnx,
    load_checkpoint,
)
from skyduel.oracles.ppo.checkpoint_scoring import CheckpointScoring
from skyduel.oracles.ppo.config import PPOConfig, WarmStartMode
from skyduel.oracles.ppo.kickstart import Kickstart
from skyduel.oracles.ppo.networks import DeterministicActor
from skyduel.oracles.ppo.policy import NeuralPolicy
from skyduel.oracles.ppo.retention import Retention
from skyduel.oracles.ppo.selection import Candidate, choose_candidate
from skyduel.oracles.ppo.trainer import Trainer
from skyduel.oracles.stored import retained_opponents
from skyduel.oracles.warm_start import ppo_warm_start
from skyduel.policy import Policy, Role, as_policy

__all__ = ["ACTION_SIZE", "OBS_SIZE", "PPOOracle", "WarmStart"]

OBS_SIZE = 24  # paper eq. (obs): o_t in R^24
ACTION_SIZE = 4  # A = [-1, 1]^4: three body rates and collective thrust

# Two spinning OpenMP threads on 2 shared cores collapse 4x (README "Threads on CPU"); set before OpenMP.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

WarmStart = str | Path | NeuralPolicy | dict | None
EnvFactory = Callable[[int, int], Any]


class PPOOracle(CheckpointScoring):
    """PPO best responses on ``OpponentMixtureEnv(PursuitEvasionEnv(...), role, opponents, probs)``."""

    name = "ppo"

    def __init__(self, config: PPOConfig | None = None, game_config: Any = None, *,
                 env_factory: EnvFactory | None = None, progress: bool = True,
                 tensorboard: bool = True) -> None:
        """``env_factory(num_envs, seed)`` builds the two-player game (default: ``PursuitEvasionEnv`` in
        training condition, on torch tensors when ``config.device`` is CUDA)."""
        self.config = config or PPOConfig.paper()
        self.game_config = game_config
        self.env_factory = env_factory or self._default_env
        self.progress = progress
        self.tensorboard = tensorboard
        self.last_trainer: Trainer | None = None

    def _default_env(self, num_envs: int, seed: int) -> Any:
        """The paper's training game with domain randomization, numpy on CPU or torch on an accelerator."""
        from skyduel.game import PursuitEvasionEnv

        device = torch.device(self.config.device)
        backend = "numpy" if device.type == "cpu" else "torch"
        return PursuitEvasionEnv(num_envs, self.game_config, seed, backend=backend, device=str(device),
                                 condition="training")

    def make_env(self, role: Role | str, opponents: Sequence[Policy], probabilities: Sequence[float],
                 seed: int) -> Any:
        """The single-agent training env for ``role`` against the opponent mixture."""
        from skyduel.game import OpponentMixtureEnv

        game = self.env_factory(self.config.num_envs, seed)
        return OpponentMixtureEnv(game, Role(role), list(opponents), list(probabilities), seed=seed)

    def best_response(self, role: str, opponents: Sequence[Any], mixture: np.ndarray, *,
                      budget: int | None = None, warm_start: Any | None = None, seed: int = 0,
                      folder: Path | None = None, generation: int = 0) -> Policy:
        """The ``skyduel.egta.Oracle`` call: ``train`` for ``budget`` frames (None: ``config.frames``) from
        ``warm_start`` (a member, a policy with its agent, a ``policy.pt``), into ``folder`` (policy.pt,
        policy.onnx, train_log.csv; the policy is named ``folder.name``)."""
        policies = [as_policy(member, self.config.num_envs, seed + index)
                    for index, member in enumerate(opponents)]
        return self.train(role, policies, [float(p) for p in mixture], budget, ppo_warm_start(warm_start),
                          seed, folder, name=folder.name if folder is not None else None,
                          retain=retained_opponents(warm_start, opponents))

    def train(self, role: Role | str, opponents: Sequence[Policy], probabilities: Sequence[float],
              frames: int | None = None, warm_start: WarmStart = None, seed: int = 0,
              log_dir: str | Path | None = None, *, warm_start_mode: WarmStartMode | None = None,
              name: str | None = None, selection_opponents: Sequence[Policy] | None = None,
              select_start: bool = False, kickstart: Kickstart | None = None,
              retain: Sequence[int] | None = None) -> NeuralPolicy:
        """Train ``role`` for ``frames`` learner frames against the mixture; return the frozen policy (the
        learner's own call, with its options; ``best_response`` is the ``Oracle`` one).

        With ``config.retention_coef`` > 0 and a warm start, the loss keeps the warm start's actions on the
        games against the opponents ``retain`` names (indices into ``opponents``; None: all of them; empty:
        none, e.g. when the warm start is a clone that never played them), see ``ppo.retention``.

        ``warm_start`` (a ``policy.pt`` path or folder, a ``NeuralPolicy`` carrying its agent, or a checkpoint
        dict) is loaded per ``warm_start_mode`` (default ``config.warm_start_mode``): "full" agent (networks,
        normalizer, optimizer, learning rate; the paper's choice), "policy" (networks and normalizer, fresh
        optimizer) or "fresh" (ignore it). With ``log_dir``: policy.pt, policy.onnx, train_log.csv there.
        """
        role = Role(role)
        if len(opponents) == 0 or len(opponents) != len(probabilities):
            raise ConfigError(f"best_response: need one probability per opponent, got {len(opponents)} "
                              f"opponents and {len(probabilities)} probabilities")
        mode = warm_start_mode or self.config.warm_start_mode
        device = torch.device(self.config.device)
        if device.type == "cpu":
            torch.set_num_threads(self.config.torch_threads)
        agent = self._initial_agent(role, warm_start, mode, seed)
        env = self.make_env(role, opponents, probabilities, seed)
        log_path = Path(log_dir) if log_dir is not None else None
        retention = None
        if self.config.retention_coef > 0.0 and warm_start is not None and mode != "fresh":
            indices = range(len(opponents)) if retain is None else retain
            if len(indices) > 0:
                retention = Retention.of(agent.model, indices, self.config.retention_coef, len(opponents))
        trainer = Trainer(env, agent, role, env_seed=seed, log_dir=log_path, progress=self.progress,
                          tensorboard=self.tensorboard, kickstart=kickstart, retention=retention)
        self.last_trainer = trainer
        total = self.config.frames if frames is None else int(frames)
        metadata: dict[str, Any] = {}
        if self.config.selection_points > 0 and selection_opponents:
            trainer.planned_frames = math.ceil(total / self.config.frames_per_rollout) * \
                self.config.frames_per_rollout  # one bar over the segments and the scorings
            try:
                trained, metadata = self._learn_and_select(trainer, role, selection_opponents,
                                                           probabilities, total, seed, select_start)
            finally:
                trainer.close_progress()
                trainer.planned_frames = None
        else:
            trainer.learn(total)
            trained = trainer.frames
        name = name or f"ppo-{role.value}-s{seed}"
        start_frames = int(self._payload(warm_start).get("frames", 0)) if warm_start is not None and \
            mode != "fresh" else 0
        payload = checkpoint_payload(agent, role, name=name, frames=start_frames + trained,
                                     iteration=trainer.iteration, metadata=metadata)
        policy = NeuralPolicy(DeterministicActor(agent.model), role, name, device, agent_state=payload)
        if log_path is not None:
            atomic_write_with(log_path / "policy.pt", lambda temporary: torch.save(payload, temporary))
            export_onnx(DeterministicActor(agent.model).cpu(), log_path / "policy.onnx")
        return policy

    def _learn_and_select(self, trainer: Trainer, role: Role, opponents: Sequence[Policy],
                          probabilities: Sequence[float], frames: int, seed: int,
                          select_start: bool) -> tuple[int, dict[str, Any]]:
        """Train in ``selection_points`` segments, score each checkpoint, restore the one
        ``selection_rule`` keeps; return its frames and the selection record (``selection/win_rate``, and
        ``selection/worst_win_rate`` under ``mixture_then_worst``, are logged on each segment's last row)."""
        points = self.config.selection_points
        iterations = math.ceil(frames / self.config.frames_per_rollout)
        segments = [iterations // points + (1 if k < iterations % points else 0) for k in range(points)]
        candidates: list[Candidate] = []
        rows: list[dict[str, Any] | None] = []  # each checkpoint's train_log row, filled once scored

        def save() -> None:
            candidates.append(Candidate.of(trainer.agent, trainer.frames, float("nan"), trainer.iteration))
            rows.append(trainer.history[-1] if trainer.history else None)

        if select_start:
            save()
        for count in (count for count in segments if count > 0):
            trainer.learn(count * self.config.frames_per_rollout)
            save()
        if not candidates:  # no frames to train
            return trainer.frames, {}
        scorer, scores, actors = self._score_checkpoints(trainer, candidates, role, opponents, probabilities,
                                                         seed)
        for row, record in zip(rows, scores, strict=True):
            if row is not None:
                row["selection/win_rate"] = record["win_rate"]
                if "worst_win_rate" in record:
                    row["selection/worst_win_rate"] = record["worst_win_rate"]
        spent = len(candidates) * self.config.selection_games * len(self.config.selection_conditions)
        kept = list(range(len(candidates)))
        if scorer is not None:
            spent = scorer.games
            kept = [index for index, record in enumerate(scores) if not record["resolved_worse"]]
        open_candidates = [candidates[k] for k in kept]
        if self.config.selection_finalists > 0 and len(open_candidates) > 1:
            open_candidates = self._recheck_finalists(open_candidates, [scores[k] for k in kept],
                                                      [actors[k] for k in kept], role, opponents,
                                                      probabilities, seed)
            spent += (len(open_candidates) * self.config.selection_final_games
                      * len(self.config.selection_conditions))
        best = choose_candidate(open_candidates, self.config.selection_rule, self.config.selection_tolerance)
        if trainer.log_dir is not None:
            trainer.write_csv(trainer.log_dir / "train_log.csv")
        trainer.agent.load_state_dict(best.state)
        return best.frames, {"selection": {"frames": best.frames, "win_rate": best.win_rate,
                                           "rule": self.config.selection_rule, "games": spent,
                                           "sequential": scorer is not None, "candidates": scores}}

    @staticmethod
    def _payload(warm_start: WarmStart) -> dict[str, Any]:
        """The checkpoint dict behind a warm-start argument."""
        if isinstance(warm_start, dict):
            return warm_start
        if isinstance(warm_start, NeuralPolicy):
            if warm_start.agent_state is None:
                raise ConfigError(f"warm start: policy {warm_start.name!r} carries no training agent; "
                                  "pass its policy.pt instead")
            return warm_start.agent_state
        return load_checkpoint(warm_start)

    def _initial_agent(self, role: Role, warm_start: WarmStart, mode: str, seed: int) -> PPO:
        """A fresh agent, or one loaded from ``warm_start`` per ``mode``."""
        if warm_start is None or mode == "fresh":
            return PPO(OBS_SIZE, ACTION_SIZE, self.config, seed=seed)
        payload = self._payload(warm_start)
        if payload.get("role") != role.value:
            raise ConfigError(f"warm start: checkpoint is a {payload.get('role')} policy, training a "
                              f"{role.value}")
        return agent_from_checkpoint(payload, config=self.config, optimizer=(mode == "full"), seed=seed)
