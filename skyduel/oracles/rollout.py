"""Play a pursuer policy against an evader policy on ``PursuitEvasionEnv`` and summarize the outcomes.

Each of the ``episodes`` games counts its first episode only (games that end early wait for the others),
so short episodes are not over-represented. Games run in batches of at most ``batch_size``.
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


def play_matchup(pursuer: Policy, evader: Policy, episodes: int, seed: int = 0,
                 condition: str = "evaluation", config: Any | None = None,
                 batch_size: int = 1024) -> MatchupResult:
    """Play ``episodes`` episodes of ``pursuer`` vs ``evader`` and return their outcome summary."""
    from skyduel.game import EPISODE_KEYS, Outcome, PursuitEvasionEnv

    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes!r}")
    counts = dict.fromkeys(OUTCOME_NAMES, 0)
    sums: dict[str, float] = {}
    finite_counts: dict[str, int] = {}
    rng = np.random.default_rng(seed)
    done_so_far = 0
    batch = 0
    while done_so_far < episodes:
        size = min(batch_size, episodes - done_so_far)
        env = PursuitEvasionEnv(size, config, seed=seed + 7919 * batch, condition=condition)
        obs, _ = env.reset(seed=seed + 7919 * batch)
        policy_rng = np.random.default_rng(rng.integers(2**63))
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
                    sums[key] = sums.get(key, 0.0) + float(values.sum())
                    finite_counts[key] = finite_counts.get(key, 0) + int(values.size)
                finished[ended] = True
                pursuer.reset(ended, policy_rng)
                evader.reset(ended, policy_rng)
            if finished.all():
                break
        env.close()
        done_so_far += size
        batch += 1
    statistics = {key: sums[key] / finite_counts[key] if finite_counts.get(key) else float("nan")
                  for key in sums}
    return MatchupResult(pursuer.name, evader.name, episodes, counts, statistics)
