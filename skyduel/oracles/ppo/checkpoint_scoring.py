"""Checkpoint scoring of a PPO best response: every saved checkpoint against the training mixture.

``CheckpointScoring`` is the part of ``PPOOracle`` that scores the checkpoints a best response saved
(``skyduel.oracles.ppo.selection`` for the rules and the batched games, ``skyduel.oracles.ppo.sequential``
for sequential scoring): all checkpoints in one batched game after training, the finalists' second
scoring, and the rounds of sequential scoring. It needs the oracle's ``config`` (a ``PPOConfig``) and
``game_config``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from skyduel.oracles.ppo.networks import DeterministicActor
from skyduel.oracles.ppo.policy import NeuralPolicy
from skyduel.oracles.ppo.selection import (
    Candidate,
    batched_mixture_win_rates,
    batched_opponent_win_rates,
    rank_candidates,
)
from skyduel.oracles.ppo.sequential import SequentialScorer
from skyduel.oracles.ppo.trainer import Trainer
from skyduel.policy import Policy, Role

__all__ = ["FINALIST_SEED_OFFSET", "ROUND_SEED_OFFSET", "CheckpointScoring"]

FINALIST_SEED_OFFSET = 1_000_003
"""Added to a best response's seed for the finalists' second scoring, so it plays games the first did not."""
ROUND_SEED_OFFSET = 7_919
"""Round ``r`` of sequential scoring plays the games of seed ``seed + r * ROUND_SEED_OFFSET``."""


class CheckpointScoring:
    """Scores a best response's saved checkpoints (mixed into ``PPOOracle``: uses ``config`` and
    ``game_config``)."""

    config: Any
    game_config: Any

    def _score_checkpoints(self, trainer: Trainer, candidates: list[Candidate], role: Role,
                           opponents: Sequence[Policy], probabilities: Sequence[float],
                           seed: int) -> tuple[SequentialScorer | None, list[dict[str, Any]], list[Policy]]:
        """Score the saved checkpoints after training, all of them in one batched game (every
        checkpoint's ``selection_games``, or under ``selection_sequential`` their first round); return the
        sequential scorer (None when scoring in full), each checkpoint's record (its candidate's scores set
        from it) and each checkpoint's actor, for the finalists' scoring."""
        actors = self._actors(trainer, candidates, role)
        if not self.config.selection_sequential:
            records = self._score_many(actors, role, opponents, probabilities, seed)
            scorer = None
        else:
            scorer = self._sequential_scorer(probabilities)
            for result in self._play_rounds(actors, role, opponents, probabilities, seed, 0):
                scorer.add(result)
            records = [self._sequential_record(scorer, index, opponents, probabilities)
                       for index in range(len(candidates))]
        scores = [{"frames": candidate.frames, **record} for candidate, record in zip(candidates, records,
                                                                                      strict=True)]
        if scorer is not None:
            self._race(scorer, actors, scores, role, opponents, probabilities, seed)
        for index, (candidate, record) in enumerate(zip(candidates, scores, strict=True)):
            candidates[index] = dataclasses.replace(candidate, win_rate=record["win_rate"],
                                                    worst_win_rate=record.get("worst_win_rate", float("nan")))
        return scorer, scores, actors

    @staticmethod
    def _actors(trainer: Trainer, candidates: Sequence[Candidate], role: Role) -> list[Policy]:
        """Each candidate's deterministic actor on the CPU (its own copy of the model, from its saved
        weights)."""
        actors: list[Policy] = []
        for candidate in candidates:
            model = copy.deepcopy(trainer.agent.model)
            model.load_state_dict(candidate.state["model"])
            actors.append(NeuralPolicy(DeterministicActor(model).cpu(), role, "candidate"))
        return actors

    def _race(self, scorer: SequentialScorer, actors: Sequence[Policy], scores: list[dict[str, Any]],
              role: Role, opponents: Sequence[Policy], probabilities: Sequence[float], seed: int) -> None:
        """Sequential scoring's further rounds: the open checkpoints (``actors``, one per checkpoint) play
        each round in one batched game; every record then holds its final scores."""
        def play_rounds(indices: list[int], round_index: int) -> list[tuple[np.ndarray, np.ndarray]]:
            return self._play_rounds([actors[index] for index in indices], role, opponents, probabilities,
                                     seed, round_index)

        scorer.race_batched(play_rounds)
        for index in range(len(scores)):
            scores[index].update(self._sequential_record(scorer, index, opponents, probabilities))

    def _recheck_finalists(self, candidates: list[Candidate], scores: list[dict[str, Any]],
                           actors: Sequence[Policy], role: Role, opponents: Sequence[Policy],
                           probabilities: Sequence[float], seed: int) -> list[Candidate]:
        """Score the ``selection_finalists`` candidates the rule ranks first again on
        ``selection_final_games`` fresh games per condition, pool both scorings (weighted by their games)
        into each finalist's record and return the finalists with the pooled scores: the kept checkpoint is
        chosen among them, so the luck of the first games (the best of many noisy scores is biased upwards)
        weighs less."""
        ranked = rank_candidates(candidates, self.config.selection_rule, self.config.selection_tolerance)
        second = self.config.selection_final_games
        position = {id(candidate): index for index, candidate in enumerate(candidates)}
        chosen = ranked[:self.config.selection_finalists]
        scored = self._score_many([actors[position[id(candidate)]] for candidate in chosen], role, opponents,
                                  probabilities, seed + FINALIST_SEED_OFFSET, second)  # one batched game
        finalists = []
        for candidate, again in zip(chosen, scored, strict=True):
            record = scores[position[id(candidate)]]
            first = record.get("games_per_condition", self.config.selection_games)
            pooled = self._pool(record, again, first, second, probabilities)
            first_scores = {key: record[key] for key in ("win_rate", "worst_win_rate", "opponents")
                            if key in record}
            record.update({"finalist": True, "first": first_scores, "final": again, **pooled})
            finalists.append(dataclasses.replace(candidate, win_rate=pooled["win_rate"],
                                                 worst_win_rate=pooled.get("worst_win_rate", float("nan"))))
        return finalists

    @staticmethod
    def _pool(first: dict[str, Any], second: dict[str, Any], first_games: int, second_games: int,
              probabilities: Sequence[float]) -> dict[str, Any]:
        """The scores of two scorings pooled by their game counts (per opponent when scored per opponent)."""
        share = second_games / (first_games + second_games)
        if "opponents" not in first:
            return {"win_rate": _pooled_rate(first["win_rate"], second["win_rate"], share)}
        rates = [_pooled_rate(rate, second["opponents"][name], share)
                 for name, rate in first["opponents"].items()]
        weights = np.asarray(probabilities, dtype=np.float64)
        return _support_scores(list(first["opponents"]), np.asarray(rates), weights[weights > 0])

    def _score(self, actor: Policy, role: Role, opponents: Sequence[Policy], probabilities: Sequence[float],
               seed: int, games: int | None = None) -> dict[str, Any]:
        """A checkpoint's selection score over ``games`` (default ``selection_games``) per condition, the
        mean over ``selection_conditions``: its mixture win rate (``mixture``), or (``mixture_then_worst``)
        its win rate per opponent of the mixture's support, the mixture's reweighting of those and the worst
        of them."""
        return self._score_many([actor], role, opponents, probabilities, seed, games)[0]

    def _score_many(self, actors: Sequence[Policy], role: Role, opponents: Sequence[Policy],
                    probabilities: Sequence[float], seed: int,
                    games: int | None = None) -> list[dict[str, Any]]:
        """``_score`` of each of ``actors`` on the same games, every condition and actor in one batched
        game."""
        games = self.config.selection_games if games is None else games
        conditions = self.config.selection_conditions
        if self.config.selection_rule == "mixture":
            per_actor = batched_mixture_win_rates(actors, role, opponents, probabilities, games, seed,
                                                  self.game_config, conditions)
            return [{"win_rate": float(np.mean(rates))} for rates in per_actor]
        weights = np.asarray(probabilities, dtype=np.float64)
        support = np.flatnonzero(weights > 0)
        judged = [opponents[k] for k in support]
        names = [str(getattr(opponent, "name", k)) for k, opponent in zip(support, judged, strict=True)]
        return [_support_scores(names, np.nanmean(per_condition, axis=0), weights[support])
                for per_condition, _ in batched_opponent_win_rates(actors, role, judged, games, seed,
                                                                   self.game_config, conditions)]

    def _sequential_scorer(self, probabilities: Sequence[float]) -> SequentialScorer:
        """The scorer of one best response's checkpoints (``selection_sequential``)."""
        weights = np.asarray(probabilities, dtype=np.float64)
        rounds = math.ceil(self.config.selection_games / self.config.selection_round_games)
        support = [1.0] if self.config.selection_rule == "mixture" else weights[weights > 0]
        return SequentialScorer(rounds, support, self.config.selection_tolerance,
                                self.config.selection_confidence)

    def _play_round(self, actor: Policy, role: Role, opponents: Sequence[Policy],
                    probabilities: Sequence[float], seed: int, index: int) -> tuple[np.ndarray, np.ndarray]:
        """Round ``index`` of sequential scoring (``selection_round_games`` per condition, seed ``seed +
        index x ROUND_SEED_OFFSET``): wins and games per condition (C, 1), or per condition and opponent
        of the support (C, K) under ``mixture_then_worst``."""
        return self._play_rounds([actor], role, opponents, probabilities, seed, index)[0]

    def _play_rounds(self, actors: Sequence[Policy], role: Role, opponents: Sequence[Policy],
                     probabilities: Sequence[float], seed: int,
                     index: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """``_play_round`` of each of ``actors`` on the same games, all in one batched game."""
        games, conditions = self.config.selection_round_games, self.config.selection_conditions
        round_seed = seed + index * ROUND_SEED_OFFSET
        if self.config.selection_rule == "mixture":
            per_actor = batched_mixture_win_rates(actors, role, opponents, probabilities, games, round_seed,
                                                  self.game_config, conditions)
            return [(np.round(rates * games)[:, None], np.full((len(conditions), 1), float(games)))
                    for rates in per_actor]
        weights = np.asarray(probabilities, dtype=np.float64)
        judged = [opponents[k] for k in np.flatnonzero(weights > 0)]
        return [(np.round(np.nan_to_num(rates) * played), played.astype(np.float64))
                for rates, played in batched_opponent_win_rates(actors, role, judged, games, round_seed,
                                                                self.game_config, conditions)]

    def _sequential_record(self, scorer: SequentialScorer, index: int, opponents: Sequence[Policy],
                           probabilities: Sequence[float]) -> dict[str, Any]:
        """``_score``'s record of checkpoint ``index`` from its games so far, with its ``rounds``,
        ``games_per_condition``, interval (``low``, ``high``) and ``resolved_worse``."""
        result = scorer.record(index)
        if self.config.selection_rule == "mixture":
            record: dict[str, Any] = {"win_rate": result["score"]}
        else:
            weights = np.asarray(probabilities, dtype=np.float64)
            support = np.flatnonzero(weights > 0)
            names = [str(getattr(opponents[k], "name", k)) for k in support]
            games = result["games"]
            rates = np.where(games > 0, result["wins"] / np.maximum(games, 1), np.nan)
            with np.errstate(all="ignore"):
                record = _support_scores(names, np.nanmean(rates, axis=0), weights[support])
        record.update({"rounds": result["rounds"],
                       "games_per_condition": result["rounds"] * self.config.selection_round_games,
                       "low": result["low"], "high": result["high"],
                       "resolved_worse": result["resolved_worse"]})
        return record


def _support_scores(names: list[str], rates: np.ndarray, weights: np.ndarray) -> dict[str, Any]:
    """The ``mixture_then_worst`` record from win rates against the support's opponents: their mixture
    reweighting (over the opponents with a rate), the worst of them, and each by name."""
    seen = np.isfinite(rates)
    return {"win_rate": float(np.sum(weights[seen] * rates[seen]) / np.sum(weights[seen])),
            "worst_win_rate": float(np.min(rates[seen])),
            "opponents": {name: float(rate) for name, rate in zip(names, rates, strict=True)}}


def _pooled_rate(first: float, second: float, share: float) -> float:
    """``(1 - share) * first + share * second``, or the one of them that is not NaN (an opponent that drew
    no game in one scoring)."""
    if not math.isfinite(second):
        return first
    if not math.isfinite(first):
        return second
    return (1 - share) * first + share * second
