"""The rollout loop: collects transitions from a single-agent vectorized env, runs PPO updates, logs.

The environment is anything with ``OpponentMixtureEnv``'s interface: ``num_envs``, ``reset(seed) ->
(obs, info)`` and ``step(actions) -> (obs, reward, terminated, truncated, info)`` with
``info["final_obs"]`` (the pre-reset observation of games that ended) and ``info["outcome"]``; arrays
may be numpy (CPU game) or torch (torch game, e.g. on CUDA).
"""

from __future__ import annotations

import csv
import io
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from skyduel.game.outcome import OUTCOME_NAMES, OWN_OUT_OF_BOUNDS
from skyduel.game.outcome import wins as role_wins
from skyduel.io import atomic_write_text
from skyduel.oracles.ppo.algorithm import PPO
from skyduel.oracles.ppo.kickstart import Kickstart, KickstartBuffer
from skyduel.oracles.ppo.retention import Retention, RetentionBuffer
from skyduel.oracles.ppo.storage import RolloutStorage
from skyduel.policy import Role, opposite

CSV_WRITE_SECONDS = 10.0
"""Least wall time between two rewrites of ``train_log.csv`` during ``learn`` (it is always written when
``learn`` returns), so a long run's log on disk is at most this much behind."""

__all__ = ["Trainer"]


def to_tensor(array: Any, device: torch.device, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """Return ``array`` (numpy or torch) as a tensor on ``device``."""
    if isinstance(array, torch.Tensor):
        return array.to(device=device, dtype=dtype)
    return torch.as_tensor(np.asarray(array), device=device).to(dtype)


class Trainer:
    """Runs PPO on one vectorized env: ``learn(frames)`` collects rollouts and updates the agent."""

    def __init__(self, env: Any, agent: PPO, role: Role | str, *, env_seed: int | None = None,
                 log_dir: str | Path | None = None, progress: bool = True, tensorboard: bool = True,
                 kickstart: Kickstart | None = None, retention: Retention | None = None) -> None:
        """Wrap ``env`` and ``agent``; logs go to ``log_dir`` (CSV, plus TensorBoard if installed);
        ``kickstart`` adds a teacher-distillation phase after each update (see ``ppo.kickstart``);
        ``retention`` adds the predecessor term to the PPO loss (``ppo.retention``; the env must say which
        opponent each game plays, ``OpponentMixtureEnv.assignment``)."""
        self.env = env
        self.agent = agent
        self.role = Role(role)
        self.config = agent.config
        self.device = agent.device
        self.num_envs = int(env.num_envs)
        self.env_seed = env_seed
        self.progress = progress
        self.log_dir = Path(log_dir) if log_dir is not None else None
        self.history: list[dict[str, float]] = []
        self.frames = 0
        self.iteration = 0
        self.seconds = 0.0
        """Wall time spent in ``learn`` so far, over all its calls (``time/total_s`` of the log)."""
        self._obs: torch.Tensor | None = None
        self._numpy_env = True
        self._writer = self._tensorboard_writer() if tensorboard and self.log_dir is not None else None
        self.storage: RolloutStorage | None = None
        self.kickstart = kickstart
        self._kick: KickstartBuffer | None = None
        if retention is not None and getattr(env, "assignment", None) is None:
            raise TypeError(f"retention needs an env that names each game's opponent (an "
                            f"OpponentMixtureEnv's assignment); {type(env).__name__} has none")
        self.retention = retention
        self._retained: RetentionBuffer | None = None
        self.planned_frames: int | None = None
        """Frames of the whole best response when ``learn`` is called per segment (checkpoint selection):
        one progress bar then spans every segment, open (so a log keeps hearing of it) while checkpoints
        are scored between and after them, until ``close_progress``; None: a bar per ``learn`` call."""
        self._bar: Any = None
        self._csv_written_at = -math.inf  # perf_counter of the last train_log.csv write
        self._episode_return = torch.zeros(self.num_envs, device=self.device)
        self._episode_length = torch.zeros(self.num_envs, device=self.device)
        # The outcome code of the learner's own flight out when the config makes it terminal, else None.
        self._own_out_of_bounds = (int(OWN_OUT_OF_BOUNDS[self.role])
                                   if self.config.own_out_of_bounds == "termination" else None)
        self._opponent_out_of_bounds = int(OWN_OUT_OF_BOUNDS[opposite(self.role)])

    def _tensorboard_writer(self) -> Any:
        """Return a SummaryWriter when tensorboard is installed, else None."""
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError:
            return None
        return SummaryWriter(log_dir=str(self.log_dir / "tensorboard"))

    def _reset(self) -> None:
        """Reset the env and remember whether it speaks numpy or torch."""
        obs, _ = self.env.reset(seed=self.env_seed)
        self._numpy_env = not isinstance(obs, torch.Tensor)
        self._obs = to_tensor(obs, self.device)
        obs_size = self._obs.shape[1]
        self.storage = RolloutStorage(self.config.rollout_steps, self.num_envs, obs_size,
                                      self.agent.model.action_size, self.device)
        if self.kickstart is not None:
            self._kick = KickstartBuffer(self.kickstart, self.agent, self.config.rollout_steps, self.num_envs,
                                         self.env_seed or 0)
        if self.retention is not None:
            self._retained = RetentionBuffer(self.retention, self.config.rollout_steps, self.num_envs,
                                             self.device)

    def _env_actions(self, actions: torch.Tensor, obs: torch.Tensor) -> Any:
        """Actions for the env: clamped to [-1, 1], through the model's geofence if it has one (the filter
        is part of the env for PPO: the stored action and its likelihood are the actor's), numpy for a numpy
        game."""
        actions = actions.clamp(-1.0, 1.0)
        geofence = self.agent.model.geofence
        if geofence is not None:
            actions = geofence(obs, actions)
        return actions.cpu().numpy() if self._numpy_env else actions

    def learn(self, frames: int) -> list[dict[str, float]]:
        """Train for at least ``frames`` learner frames (whole rollouts); return the log rows."""
        if self._obs is None:
            self._reset()
        iterations = math.ceil(int(frames) / (self.num_envs * self.config.rollout_steps))
        bar = self._open_bar(iterations * self.num_envs * self.config.rollout_steps)
        start = time.perf_counter() - self.seconds
        try:
            for _ in range(iterations):
                row = self._iteration()
                row["time/total_s"] = self.seconds = time.perf_counter() - start
                self._log(row)
                if bar is not None:
                    bar.set_postfix({"fps": f"{row['time/frames_per_second']:.0f}",
                                     "win": f"{row['episode/win_rate']:.2f}"})
                    bar.update(self.num_envs * self.config.rollout_steps)
        except BaseException:
            self.close_progress()
            raise
        finally:
            if self.log_dir is not None:  # every row of this call is on disk when it returns
                self._write_log()
            if self._writer is not None:
                self._writer.flush()
        if self.planned_frames is None:
            self.close_progress()
        return self.history

    def _open_bar(self, frames: int) -> Any:
        """The open progress bar, or a new one over ``planned_frames`` (else ``frames``)."""
        if self._bar is None:
            planned = self.planned_frames - self.frames if self.planned_frames is not None else 0
            self._bar = self._progress_bar(max(planned, frames))
        return self._bar

    def close_progress(self) -> None:
        """Close the progress bar (its last line in a log)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def _progress_bar(self, total: int) -> Any:
        """A tqdm bar over frames, or None when progress is off."""
        if not self.progress:
            return None
        from skyduel.progress import progress_bar  # a tqdm bar on a terminal, plain lines in a log
        return progress_bar(total=total, unit="frame", unit_scale=True, desc=f"ppo {self.role.value}")

    def _iteration(self) -> dict[str, float]:
        """One rollout and one update; return its log row."""
        tick = time.perf_counter()
        outcomes = self._rollout()
        rollout_s = time.perf_counter() - tick
        tick = time.perf_counter()
        stats = self.agent.update(self.storage, self._retained)
        if self._kick is not None:
            stats["loss/kickstart"] = self._kick.distill(self.storage.obs)
        self.agent.model.update_normalizer(self.storage.obs)
        update_s = time.perf_counter() - tick
        frames = self.num_envs * self.config.rollout_steps
        self.frames += frames
        self.iteration += 1
        row: dict[str, float] = {"iteration": self.iteration, "frames": self.frames}
        row.update(stats)
        row.update(outcomes)
        row["time/rollout_s"] = rollout_s
        row["time/update_s"] = update_s
        row["time/frames_per_second"] = frames / max(rollout_s + update_s, 1e-9)
        return row

    @torch.no_grad()
    def _rollout(self) -> dict[str, float]:
        """Fill the storage with one rollout; return the episode statistics of the games that ended."""
        storage = self.storage
        storage.clear()
        counts = torch.zeros(5, device=self.device)
        returns_sum = 0.0
        lengths_sum = 0.0
        wins = 0.0
        obs = self._obs
        while not storage.full:
            if self._kick is not None:
                self._kick.record(storage.step, obs)
            if self._retained is not None:
                self._retained.record(storage.step, obs, self.env.assignment)
            step = self.agent.act(obs)
            actions = self._env_actions(step["actions"], obs)
            next_obs, reward, terminated, truncated, info = self.env.step(actions)
            next_obs = to_tensor(next_obs, self.device)
            reward = to_tensor(reward, self.device)
            terminated = to_tensor(terminated, self.device, torch.bool)
            truncated = to_tensor(truncated, self.device, torch.bool)
            if self._own_out_of_bounds is not None:  # own flight out ends the learner's game: value 0
                own_exit = to_tensor(info["outcome"], self.device, torch.long) == self._own_out_of_bounds
                terminated = terminated | (own_exit & truncated)
            if self.config.opponent_out_of_bounds_reward > 0.0:  # the win rule's credit for its exit
                outcome = to_tensor(info["outcome"], self.device, torch.long)
                opponent_exit = (outcome == self._opponent_out_of_bounds).to(reward.dtype)
                reward = reward + self.config.opponent_out_of_bounds_reward * opponent_exit
            final_values = torch.zeros_like(reward)
            bootstrap = truncated & ~terminated
            if bool(bootstrap.any()):
                final_obs = to_tensor(info["final_obs"], self.device)
                final_values[bootstrap] = self.agent.value(final_obs[bootstrap])
            storage.add(obs, step["actions"], step["log_probs"], step["values"], step["action_means"],
                        step["action_stds"], reward, terminated, truncated, final_values)
            self._episode_return += reward
            self._episode_length += 1
            done = terminated | truncated
            if bool(done.any()):
                if self._kick is not None:
                    self._kick.episodes_ended(done)
                outcome = to_tensor(info["outcome"], self.device, torch.long)[done]
                counts += torch.bincount(outcome.clamp(0, 4), minlength=5).to(counts.dtype)
                wins += float(role_wins(outcome, self.role).sum())
                returns_sum += float(self._episode_return[done].sum())
                lengths_sum += float(self._episode_length[done].sum())
                self._episode_return[done] = 0.0
                self._episode_length[done] = 0.0
            obs = next_obs
        self._obs = obs
        storage.compute_returns(self.agent.value(obs), self.config.gamma, self.config.lam)
        episodes = float(counts[1:].sum())
        result = {"episode/count": episodes,
                  "episode/win_rate": wins / episodes if episodes else float("nan"),
                  "episode/return": returns_sum / episodes if episodes else float("nan"),
                  "episode/length": lengths_sum / episodes if episodes else float("nan"),
                  "rollout/reward": float(storage.rewards.mean())}
        for code, name in OUTCOME_NAMES.items():
            result[f"episode/{name}"] = float(counts[code]) / episodes if episodes else float("nan")
        return result

    def _log(self, row: dict[str, float]) -> None:
        """Keep the row, add TensorBoard scalars and rewrite the CSV atomically at most every
        ``CSV_WRITE_SECONDS`` (each rewrite holds every row so far: rewriting it after every iteration made
        the writes quadratic in the iterations, 3% of a quick-default best response)."""
        self.history.append(row)
        if self._writer is not None:
            for key, value in row.items():
                if key not in ("iteration", "frames"):
                    self._writer.add_scalar(key, value, int(row["frames"]))
        if self.log_dir is not None and time.perf_counter() - self._csv_written_at >= CSV_WRITE_SECONDS:
            self._write_log()

    def _write_log(self) -> None:
        """Rewrite ``log_dir/train_log.csv`` with every row so far."""
        self.write_csv(self.log_dir / "train_log.csv")
        self._csv_written_at = time.perf_counter()

    def write_csv(self, path: str | Path) -> None:
        """Write the log rows so far to ``path`` as CSV (atomically)."""
        if not self.history:
            return
        columns = list(dict.fromkeys(key for row in self.history for key in row))  # rows may add keys
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(self.history)
        atomic_write_text(path, buffer.getvalue())
