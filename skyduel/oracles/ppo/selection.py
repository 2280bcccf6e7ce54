"""Checkpoint selection by win rate: which of a best response's checkpoints is kept as the new member.

PPO maximizes the shaped return of the paper's rewards, but the empirical game scores members by their win
rate (capture or evader out of bounds for the pursuer; escape or pursuer out of bounds for the evader). The
two can disagree: a pursuer can learn gentler, more "rewarding" interceptions (the capture bonus decays
with the closing speed) that win fewer games. When ``PPOConfig.selection_points`` > 0 the oracle trains in
that many equal segments, scores the deterministic actor after each on the same games against the training
mixture (common random numbers; under each of ``selection_conditions``: the training conditions, and, if
listed, the paper's evaluation spawn with nominal dynamics, which is also the hardware trials' spawn, so
that a member is chosen that also wins from there) and keeps the checkpoint with the highest mean win rate,
as an approximate best response in the payoff of the empirical game (the meta-game of PSRO; Lanctot et
al. 2017, "A Unified Game-Theoretic Approach to Multiagent Reinforcement Learning").

``selection_rule = "mixture_then_worst"`` scores every opponent of the mixture on its own share of the games
(spread evenly over them, not by weight) and reweights those win rates by the mixture: among the
checkpoints within ``selection_tolerance`` of the best mixture win rate (near-equal best responses, given
the sampling error of a few hundred games), it keeps the one whose worst opponent it beats most often, so a
member does not trade away a low-weight opponent (the handcrafted ones, an early generation) for a
statistically invisible gain against the rest.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from skyduel.policy import Policy, Role

__all__ = ["Candidate", "choose_candidate", "mixture_win_rate", "opponent_win_rates", "rank_candidates"]


@dataclasses.dataclass
class Candidate:
    """One scored checkpoint: frames trained so far, its win rate and the agent state to restore."""

    frames: int
    win_rate: float
    state: dict[str, Any]
    iteration: int
    worst_win_rate: float = float("nan")

    @classmethod
    def of(cls, agent: Any, frames: int, win_rate: float, iteration: int,
           worst_win_rate: float = float("nan")) -> Candidate:
        """Snapshot ``agent`` (a deep copy of its state dict)."""
        return cls(frames, win_rate, copy.deepcopy(agent.state_dict()), iteration, worst_win_rate)


def rank_candidates(candidates: Sequence[Candidate], rule: str = "mixture",
                    tolerance: float = 0.0) -> list[Candidate]:
    """The candidates in the rule's order of preference (earlier first among equals): by mixture win rate
    (``"mixture"``); for ``"mixture_then_worst"``, those within ``tolerance`` of the best mixture win rate by
    worst-opponent win rate (the mixture win rate breaks exact ties), then the others by mixture win rate."""
    if not candidates:
        raise ValueError("checkpoint selection: no candidates")
    by_mixture = sorted(candidates, key=lambda candidate: candidate.win_rate, reverse=True)  # stable
    if rule == "mixture":
        return by_mixture
    if rule != "mixture_then_worst":
        raise ValueError(f"unknown selection rule {rule!r} (known: mixture, mixture_then_worst)")
    floor = by_mixture[0].win_rate - tolerance
    eligible = [candidate for candidate in candidates if candidate.win_rate >= floor]
    eligible.sort(key=lambda candidate: (candidate.worst_win_rate, candidate.win_rate), reverse=True)
    return eligible + [candidate for candidate in by_mixture if candidate.win_rate < floor]


def choose_candidate(candidates: Sequence[Candidate], rule: str = "mixture",
                     tolerance: float = 0.0) -> Candidate:
    """The kept checkpoint: the first of ``rank_candidates``, i.e. the first with the highest mixture win
    rate (``"mixture"``), or, for ``"mixture_then_worst"``, among those within ``tolerance`` of it the first
    with the highest worst-opponent win rate (the mixture win rate breaks exact ties)."""
    return rank_candidates(candidates, rule, tolerance)[0]


def mixture_win_rate(policy: Policy, role: Role | str, opponents: Sequence[Policy],
                     probabilities: Sequence[float], games: int, seed: int, game_config: Any = None,
                     condition: str = "training") -> float:
    """Win rate of ``policy`` over the first episode of ``games`` games under ``condition`` against
    opponents drawn from the mixture (the same games for the same ``seed``)."""
    from skyduel.game.outcome import wins

    outcome, _ = _first_outcomes(policy, role, opponents, probabilities, games, seed, game_config, condition)
    return float(wins(outcome, Role(role)).mean())


def opponent_win_rates(policy: Policy, role: Role | str, opponents: Sequence[Policy], games: int, seed: int,
                       game_config: Any = None, condition: str = "training") -> tuple[np.ndarray, np.ndarray]:
    """Win rate of ``policy`` against each opponent (NaN for one that drew no game) and its game count,
    over the first episode of ``games`` games whose opponents are drawn uniformly (the same games for the
    same ``seed``)."""
    from skyduel.game.outcome import wins

    count = len(opponents)
    outcome, opponent = _first_outcomes(policy, role, opponents, np.full(count, 1.0 / count), games, seed,
                                        game_config, condition)
    won = wins(outcome, Role(role)).astype(np.float64)
    played = np.bincount(opponent, minlength=count)
    totals = np.bincount(opponent, weights=won, minlength=count)
    return np.where(played > 0, totals / np.maximum(played, 1), np.nan), played


def _first_outcomes(policy: Policy, role: Role | str, opponents: Sequence[Policy],
                    probabilities: Sequence[float], games: int, seed: int, game_config: Any,
                    condition: str) -> tuple[np.ndarray, np.ndarray]:
    """Outcome codes of the first episode of each of ``games`` games against the mixture, and the index of
    the opponent each game drew."""
    from skyduel.game import OpponentMixtureEnv, PursuitEvasionEnv

    game = PursuitEvasionEnv(games, game_config, seed, condition=condition)
    env = OpponentMixtureEnv(game, Role(role), list(opponents), list(probabilities), seed=seed)
    obs, info = env.reset(seed=seed)
    opponent = np.asarray(info["opponent"], dtype=np.int64)
    outcome = np.zeros(games, dtype=np.int64)
    for _ in range(game.config.horizon_steps + 1):
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        ended = (np.asarray(terminated) | np.asarray(truncated)) & (outcome == 0)
        outcome[ended] = np.asarray(info["outcome"])[ended]
        if (outcome != 0).all():
            break
    env.close()
    return outcome, opponent
