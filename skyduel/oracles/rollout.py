"""Play a pursuer policy against an evader policy on ``PursuitEvasionEnv`` and summarize the outcomes.

Each of the ``episodes`` games counts its first episode only (games that end early wait for the others),
so short episodes are not over-represented. Games run in batches of at most ``batch_size``, each batch one
job of an executor (in this process by default; a process pool or Ray from ``skyduel evaluate --executor``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from skyduel.policy import Policy

__all__ = ["MatchupResult", "play_matchup"]

OUTCOME_NAMES = ("capture", "escape", "pursuer_oob", "evader_oob")


@dataclasses.dataclass
class MatchupResult:
    """Outcome counts, win rates and mean episode statistics of one matchup."""

    pursuer: str
    evader: str
    episodes: int
    counts: dict[str, int]
    statistics: dict[str, float]

    @property
    def pursuer_win_rate(self) -> float:
        """Capture or evader out of bounds, over all episodes (the paper's definition)."""
        return (self.counts["capture"] + self.counts["evader_oob"]) / max(self.episodes, 1)

    @property
    def evader_win_rate(self) -> float:
        """Escape or pursuer out of bounds, over all episodes."""
        return (self.counts["escape"] + self.counts["pursuer_oob"]) / max(self.episodes, 1)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        return {"pursuer": self.pursuer, "evader": self.evader, "episodes": self.episodes,
                "counts": dict(self.counts), "pursuer_win_rate": self.pursuer_win_rate,
                "evader_win_rate": self.evader_win_rate, "statistics": dict(self.statistics)}


def _numpy(array: Any) -> np.ndarray:
    """A numpy view of a numpy array or torch tensor."""
    return array.detach().cpu().numpy() if hasattr(array, "detach") else np.asarray(array)


@dataclasses.dataclass(frozen=True)
class BatchJob:
    """One batch of games of a matchup: what ``_play_batch`` needs, picklable for process/Ray executors."""

    pursuer: Policy
    evader: Policy
    size: int
    env_seed: int
    policy_seed: int
    condition: str
    config: Any | None


@dataclasses.dataclass
class BatchTally:
    """A batch's outcome counts and, in the order they were recorded, its (statistic, sum, count) terms."""

    counts: dict[str, int]
    terms: list[tuple[str, float, int]]


def _play_batch(job: BatchJob) -> BatchTally:
    """Play one batch of games to the end of each game's first episode and tally its outcomes."""
    from skyduel.game import EPISODE_KEYS, Outcome, PursuitEvasionEnv

    pursuer, evader, size = job.pursuer, job.evader, job.size
    counts = dict.fromkeys(OUTCOME_NAMES, 0)
    terms: list[tuple[str, float, int]] = []
    env = PursuitEvasionEnv(size, job.config, seed=job.env_seed, condition=job.condition)
    obs, _ = env.reset(seed=job.env_seed)
    policy_rng = np.random.default_rng(job.policy_seed)
    pursuer.reset(np.ones(size, dtype=bool), policy_rng)
    evader.reset(np.ones(size, dtype=bool), policy_rng)
    finished = np.zeros(size, dtype=bool)
    for _ in range(env.config.horizon_steps + 1):
        actions = {"pursuer": pursuer.act(obs["pursuer"]), "evader": evader.act(obs["evader"])}
        obs, _, terminated, truncated, info = env.step(actions)
        ended = _numpy(terminated) | _numpy(truncated)
        if ended.any():
            episode = {key: _numpy(value) for key, value in info["episode"].items()}
            first = ~finished[episode["index"].astype(np.int64)]
            for code in episode["outcome"][first]:
                counts[OUTCOME_NAMES[int(code) - int(Outcome.CAPTURE)]] += 1
            for key in EPISODE_KEYS:
                if key in ("index", "outcome"):
                    continue
                values = episode[key][first].astype(np.float64)
                values = values[np.isfinite(values)]
                terms.append((key, float(values.sum()), int(values.size)))
            finished[ended] = True
            pursuer.reset(ended, policy_rng)
            evader.reset(ended, policy_rng)
        if finished.all():
            break
    env.close()
    return BatchTally(counts, terms)


def play_matchup(pursuer: Policy, evader: Policy, episodes: int, seed: int = 0,
                 condition: str = "evaluation", config: Any | None = None,
                 batch_size: int = 1024, executor: Any | None = None) -> MatchupResult:
    """Play ``episodes`` episodes of ``pursuer`` vs ``evader`` and return their outcome summary; the
    batches run as jobs of ``executor`` (an ``Executor``; default: one after another in this process).

    Batch ``b`` has its own environment seed and policy seed (drawn here, in order), so the result does
    not depend on the executor."""
    from skyduel.egta.executor import LocalExecutor

    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes!r}")
    rng = np.random.default_rng(seed)
    jobs = []
    for batch, start in enumerate(range(0, episodes, batch_size)):
        size = min(batch_size, episodes - start)
        jobs.append(BatchJob(pursuer, evader, size, seed + 7919 * batch, int(rng.integers(2**63)), condition,
                             config))
    counts = dict.fromkeys(OUTCOME_NAMES, 0)
    sums: dict[str, float] = {}
    finite_counts: dict[str, int] = {}
    for tally in (executor or LocalExecutor()).map(_play_batch, jobs):
        for name, count in tally.counts.items():
            counts[name] += count
        for key, total, count in tally.terms:  # the same additions, in the same order, as one loop
            sums[key] = sums.get(key, 0.0) + total
            finite_counts[key] = finite_counts.get(key, 0) + count
    statistics = {key: sums[key] / finite_counts[key] if finite_counts.get(key) else float("nan")
                  for key in sums}
    return MatchupResult(pursuer.name, evader.name, episodes, counts, statistics)
