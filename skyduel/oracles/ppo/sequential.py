"""Sequential checkpoint scoring: spend the selection games where the choice is still open.

With ``PPOConfig.selection_sequential`` checkpoints are scored in rounds of ``selection_round_games`` games
per condition (round ``r`` plays the same games for every checkpoint: common random numbers), at most
``ceil(selection_games / selection_round_games)`` rounds each: after training every checkpoint plays its
first round, then the checkpoints still open play the rounds that follow, one round at a time (successive
elimination), all open checkpoints' games of a round in one batched game (``race_batched``). Before each
round, and after the last, a checkpoint is dropped once it is resolved worse than the best open one: the
upper end of its ``selection_confidence`` Wilson interval (``skyduel.egta.intervals``) plus
``selection_tolerance`` lies below the lower end of the best's. Such a checkpoint can be neither the best
(rule ``mixture``) nor within the tolerance of it (``mixture_then_worst``), so the oracle keeps none that
was dropped; the games it did not play are saved. Racing after training, rather than as checkpoints
arrive, also drops the early checkpoints of a rising learning curve, which were the best so far when they
were saved.

A score is a weighted mean of win rates: over the conditions (equal weights) and, per opponent, the
mixture's weights (``mixture_then_worst``). Its interval is the Wilson interval at Kish's effective number
of games ``1 / sum(a_i^2 / n_i)`` (``a_i`` the weight of the rate measured on ``n_i`` games, summing to 1):
for the ``mixture`` rule's equal games per condition that is the pooled games exactly.
"""

from __future__ import annotations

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
    """Successive elimination over a best response's checkpoints: each comes with its first round
    (``add``), then ``race`` plays the further rounds of those still open, round by round, and
    drops a checkpoint once it is resolved worse than the best by more than ``tolerance``."""

    def __init__(self, rounds: int, weights: Sequence[float], tolerance: float, level: float = 0.95) -> None:
        """``rounds`` at most per checkpoint; ``weights`` of the opponents (one weight for a pooled score)."""
        if rounds < 1:
            raise ValueError(f"rounds: need at least 1, got {rounds}")
        self.rounds = int(rounds)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.tolerance = float(tolerance)
        self.level = float(level)
        self.wins: list[np.ndarray] = []
        self.played: list[np.ndarray] = []
        self.rounds_played: list[int] = []
        self.dropped: list[bool] = []
        self.games = 0
        """Games played so far, all checkpoints, conditions and rounds together."""

    def add(self, first_round: RoundResult) -> int:
        """A new checkpoint with its first round's counts; return its index."""
        wins, games = (np.asarray(part, dtype=np.float64) for part in first_round)
        self.wins.append(wins)
        self.played.append(games)
        self.rounds_played.append(1)
        self.dropped.append(False)
        self.games += int(games.sum())
        return len(self.wins) - 1

    def interval(self, index: int) -> tuple[float, float, float]:
        """Score, low and high of checkpoint ``index`` on its games so far."""
        return score_interval(self.wins[index], self.played[index], self.weights, self.level)

    def eliminate(self) -> list[int]:
        """Drop the open checkpoints resolved worse than the best open one; return the open ones."""
        open_ = [index for index, dropped in enumerate(self.dropped) if not dropped]
        if not open_:
            return open_
        intervals = {index: self.interval(index) for index in open_}
        best = max(open_, key=lambda index: intervals[index][0])
        for index in open_:
            if intervals[index][2] + self.tolerance < intervals[best][1]:
                self.dropped[index] = True
        return [index for index in open_ if not self.dropped[index]]

    def race(self, play_round: Callable[[int, int], RoundResult]) -> None:
        """Play rounds 1, 2, ... (``play_round(checkpoint, round)``) of the open checkpoints, eliminating
        before each round and after the last, until every open one has played all rounds."""
        self.race_batched(lambda indices, round_index: [play_round(index, round_index) for index in indices])

    def race_batched(self, play_rounds: Callable[[list[int], int], Sequence[RoundResult]]) -> None:
        """``race`` with one call per round: ``play_rounds(checkpoints, round)`` plays that round of every
        open checkpoint that has not played it yet (in one batched game, say) and returns their counts in
        the order given."""
        for round_index in range(1, self.rounds):
            due = [index for index in self.eliminate() if self.rounds_played[index] <= round_index]
            if not due:
                continue
            results = list(play_rounds(due, round_index))
            if len(results) != len(due):
                raise ValueError(f"play_rounds returned {len(results)} results for {len(due)} checkpoints")
            for index, result in zip(due, results, strict=True):
                wins, games = (np.asarray(part, dtype=np.float64) for part in result)
                self.wins[index] = self.wins[index] + wins
                self.played[index] = self.played[index] + games
                self.rounds_played[index] += 1
                self.games += int(games.sum())
        self.eliminate()

    def record(self, index: int) -> dict[str, Any]:
        """Checkpoint ``index``'s counts (``wins``, ``games``: (C, K)), ``score``, ``low``, ``high``,
        ``rounds`` and ``resolved_worse``."""
        score, low, high = self.interval(index)
        return {"wins": self.wins[index], "games": self.played[index], "score": score, "low": low,
                "high": high, "rounds": self.rounds_played[index], "resolved_worse": self.dropped[index]}
