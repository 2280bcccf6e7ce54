"""Fill missing matchups of an ``EmpiricalGame`` with any matchup player, chunked over an executor.

The module knows no game: episodes are played by a ``MatchupPlayer``, a picklable
``play(policies, matchups, seed) -> entries frame`` (``EmpiricalGame.record_frame`` format). The quadrotor
game's is ``skyduel.game.pursuit_evasion_player(...)``, which seeds every matchup block by
``skyduel.matchup.matchup_rng(seed, block)``: a block's results then depend only on the seed, the two names
and the episodes already recorded (``first_episode``), not on chunking, executors or the other matchups of
a chunk. ``MatchupEvaluator`` wraps a player as a ``PSROGame`` for the PSRO loop.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import pandas as pd

from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.executor import Executor, LocalExecutor
from skyduel.egta.members import EmpiricalGameError
from skyduel.matchup import Matchup, OutcomeScheme, matchup_rng

__all__ = [
    "EvaluationJob",
    "Matchup",
    "MatchupEvaluator",
    "MatchupPlayer",
    "chunk_matchups",
    "evaluate_missing",
    "matchup_rng",
    "plan_missing",
    "run_evaluation_job",
]


class MatchupPlayer(Protocol):
    """Plays matchup blocks and returns their entries frame (one row per block)."""

    def __call__(self, policies: Mapping[str, Any], matchups: Sequence[Matchup],
                 seed: int = 0) -> pd.DataFrame:
        """Play every block of ``matchups`` with ``policies`` (member name -> policy) under ``seed``."""
        ...


def plan_missing(game: EmpiricalGame, episodes: int, pursuers: Sequence[str] | None = None,
                 evaders: Sequence[str] | None = None) -> list[Matchup]:
    """Return the matchups of ``game`` with fewer than ``episodes`` episodes, topped up to that count."""
    return [Matchup(row, col, needed, game.episodes_of(row, col))
            for row, col, needed in game.missing(episodes, pursuers, evaders)]


def chunk_matchups(matchups: Sequence[Matchup], max_games: int) -> list[list[Matchup]]:
    """Pack whole matchups into chunks of at most ``max_games`` games (a larger matchup gets its own)."""
    if max_games < 1:
        raise EmpiricalGameError(f"max_games must be >= 1, got {max_games}")
    chunks: list[list[Matchup]] = []
    current: list[Matchup] = []
    size = 0
    for matchup in matchups:
        if current and size + matchup.episodes > max_games:
            chunks.append(current)
            current, size = [], 0
        current.append(matchup)
        size += matchup.episodes
    if current:
        chunks.append(current)
    return chunks


@dataclasses.dataclass(frozen=True)
class EvaluationJob:
    """One chunk of matchups for an executor (everything must be picklable for process executors)."""

    play: MatchupPlayer
    policies: Mapping[str, Any]
    matchups: tuple[Matchup, ...]
    seed: int


def run_evaluation_job(job: EvaluationJob) -> pd.DataFrame:
    """Play one job's matchups (module-level so process executors can pickle it)."""
    return job.play(job.policies, job.matchups, job.seed)


def evaluate_missing(game: EmpiricalGame, play: MatchupPlayer, policies: Mapping[str, Any], *,
                     episodes: int, seed: int = 0, max_games: int = 16_384, executor: Executor | None = None,
                     pursuers: Sequence[str] | None = None, evaders: Sequence[str] | None = None,
                     ) -> pd.DataFrame:
    """Top every matchup of ``game`` (or of the given members) up to ``episodes`` and merge the results.

    Matchups are packed into chunks of at most ``max_games`` parallel games; each chunk is one job of
    ``executor`` (in-process by default) that calls ``play`` with the chunk's policies. Returns the entries
    frame that was added.
    """
    matchups = plan_missing(game, episodes, pursuers, evaders)
    if not matchups:
        return pd.DataFrame(columns=[*game.roles, "episodes", *game.scheme.outcomes])
    missing = sorted({name for m in matchups for name in (m.pursuer, m.evader)} - set(policies))
    if missing:
        raise EmpiricalGameError(f"no policy given for members {missing}")
    jobs = []
    for chunk in chunk_matchups(matchups, max_games):
        names = dict.fromkeys(name for m in chunk for name in (m.pursuer, m.evader))
        jobs.append(EvaluationJob(play, {name: policies[name] for name in names}, tuple(chunk), seed))
    frames = (executor or LocalExecutor()).map(run_evaluation_job, jobs)
    result = pd.concat(frames, ignore_index=True)
    game.record_frame(result)
    return result


class MatchupEvaluator:
    """A game measured by a matchup player, as a ``PSROGame`` (missing entries: ``evaluate_missing``)."""

    def __init__(self, play: MatchupPlayer, scheme: OutcomeScheme, *,
                 roles: tuple[str, str] = ("pursuer", "evader"), episodes: int = 600, seed: int = 0,
                 max_games: int = 16_384) -> None:
        """Evaluate ``episodes`` episodes per matchup (the paper: about 600 under training conditions)."""
        self.play = play
        self.scheme = scheme
        self.roles = (str(roles[0]), str(roles[1]))
        self.episodes = episodes
        self.seed = seed
        self.max_games = max_games

    def new_empirical_game(self) -> EmpiricalGame:
        """Return an empty empirical game with the player's roles and outcome scheme."""
        return EmpiricalGame(self.roles, scheme=self.scheme)

    def evaluate(self, empirical: EmpiricalGame, policies: Mapping[str, Any],
                 executor: Executor | None = None) -> None:
        """Top every matchup up to ``episodes`` episodes."""
        evaluate_missing(empirical, self.play, policies, episodes=self.episodes, seed=self.seed,
                         max_games=self.max_games, executor=executor)
