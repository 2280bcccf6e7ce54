"""Sequential checkpoint scoring: spend the selection games where the choice is still open.

With ``PPOConfig.selection_sequential`` a checkpoint is scored in rounds of ``selection_round_games`` games
per condition (round ``r`` plays the same games for every checkpoint: common random numbers) up to
``ceil(selection_games / selection_round_games)`` rounds, and its scoring stops as soon as it is resolved
worse than the best checkpoint so far: the upper end of its ``selection_confidence`` Wilson interval
(``skyduel.egta.intervals``) plus ``selection_tolerance`` lies below the lower end of the best's. Such a
checkpoint can be neither the best (rule ``mixture``) nor within the tolerance of it (``mixture_then_worst``),
so neither rule would keep it; the games it did not play are saved.

A score is a weighted mean of win rates: over the conditions (equal weights) and, per opponent, the
mixture's weights (``mixture_then_worst``). Its interval is the Wilson interval at Kish's effective number
of games ``1 / sum(a_i^2 / n_i)`` (``a_i`` the weight of the rate measured on ``n_i`` games, summing to 1):
for the ``mixture`` rule's equal games per condition that is the pooled games exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from skyduel.egta.intervals import wilson_interval

__all__ = ["RoundResult", "SequentialScorer", "score_interval"]

RoundResult = tuple[np.ndarray, np.ndarray]
"""One round of a checkpoint: wins and games per condition and opponent, both (C, K)."""


def _rates(wins: np.ndarray, games: np.ndarray) -> np.ndarray:
    """Win rate per condition and opponent (NaN where no game was played)."""
    return np.where(games > 0, wins / np.maximum(games, 1), np.nan)


def score_interval(wins: np.ndarray, games: np.ndarray, weights: np.ndarray,
                   level: float = 0.95) -> tuple[float, float, float]:
    """The score (mean over conditions of the ``weights``-weighted win rate over opponents with games) of
    counts ``wins``/``games`` (C, K), and its Wilson interval at Kish's effective number of games."""
    rates = _rates(wins, games)
    seen = games > 0
    shares = np.where(seen, np.asarray(weights, dtype=np.float64)[None, :], 0.0)
    per_condition = shares.sum(axis=1, keepdims=True)
    shares = np.divide(shares, per_condition, out=np.zeros_like(shares), where=per_condition > 0)
    shares /= max(int((per_condition[:, 0] > 0).sum()), 1)  # conditions weigh alike
    score = float(np.sum(shares[seen] * rates[seen]))
    effective = 1.0 / float(np.sum(shares[seen] ** 2 / games[seen]))
    low, high = wilson_interval(score * effective, effective, level)
    return score, float(low), float(high)


class SequentialScorer:
    """Scores checkpoints one after another in rounds, stopping one once it is resolved worse than the
    best so far by more than ``tolerance``; remembers the best and the games spent."""

    def __init__(self, rounds: int, weights: Sequence[float], tolerance: float, level: float = 0.95) -> None:
        """``rounds`` at most per checkpoint; ``weights`` of the opponents (one weight for a pooled score)."""
        if rounds < 1:
            raise ValueError(f"rounds: need at least 1, got {rounds}")
        self.rounds = int(rounds)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.tolerance = float(tolerance)
        self.level = float(level)
        self.best: tuple[float, float] | None = None
        """(score, lower bound) of the best checkpoint scored so far."""
        self.games = 0
        """Games played so far, all checkpoints, conditions and rounds together."""

    def score(self, play_round: Callable[[int], RoundResult]) -> dict[str, Any]:
        """Score one checkpoint: ``play_round(r)`` plays its round ``r``; returns its counts (``wins``,
        ``games``, (C, K)), ``score``, ``low``, ``high``, ``rounds`` played and ``resolved_worse``."""
        wins = games = None
        resolved_worse = False
        played = 0
        score = low = high = math.nan
        for round_index in range(self.rounds):
            round_wins, round_games = (np.asarray(part, dtype=np.float64) for part in play_round(round_index))
            wins = round_wins if wins is None else wins + round_wins
            games = round_games if games is None else games + round_games
            played += 1
            self.games += int(round_games.sum())
            score, low, high = score_interval(wins, games, self.weights, self.level)
            if self.best is not None and high + self.tolerance < self.best[1]:
                resolved_worse = True
                break
        if not resolved_worse and (self.best is None or score > self.best[0]):
            self.best = (score, low)
        return {"wins": wins, "games": games, "score": score, "low": low, "high": high, "rounds": played,
                "resolved_worse": resolved_worse}
