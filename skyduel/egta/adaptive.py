"""Adaptive evaluation: spend a table's episodes on the matchups whose interval still overlaps a decision.

In the spirit of ResponseGraphUCB (Rowland et al. 2019, "Multiagent Evaluation under Incomplete
Information", NeurIPS), episodes are played in rounds. Every matchup first gets ``initial_episodes``;
each later round gives ``batch_episodes`` more to the matchups, widest interval first, that take part in a
decision their confidence intervals do not settle yet, until every such matchup's half-width is at most
``target_half_width``, no decision is open, or the episode ``budget`` is spent. The decisions are:

- ``"threshold"``: is the row role's win rate above or below 0.5 (the heatmap's question)?
- ``"ranking"``: the order of each population by its mean win rate against the other population (the
  ranking a uniform or Hedge meta-solver reads); two members are ordered once the normal-approximation
  intervals of their mean scores are disjoint.
- ``"best_response"``: for every opponent, which member beats it best (the response-graph edges of the
  best response, as in ResponseGraphUCB): the leading cell against every cell whose interval overlaps it.

Intervals are Wilson intervals (``skyduel.egta.intervals``) of the stored counts; with
``sequential_correction`` the decisions use a Bonferroni level over each matchup's possible looks, since
a decision re-tested every round would otherwise be wrong more often than ``1 - level``. The planner is a pure
function of the game's counts and the config, and the matchup engine seeds each block by
``(seed, names, episodes already recorded)``, so a run stopped between rounds resumes where it stopped
and gives the same table as an uninterrupted one. The module knows nothing about quadrotors: episodes are
played by any ``play(matchups) -> entries frame`` callable (``engine_player`` binds a ``MatchupPlayer``,
such as the quadrotor game's ``skyduel.game.pursuit_evasion_player``, to its policies and seed).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
import pandas as pd
from scipy import stats

from skyduel import config as config_io
from skyduel.config import Checked, bounded, choice
from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.evaluation import Matchup, MatchupPlayer, chunk_matchups
from skyduel.egta.intervals import wilson_interval
from skyduel.errors import ConfigError

__all__ = [
    "DECISIONS",
    "AdaptiveEvaluationConfig",
    "AdaptiveResult",
    "engine_player",
    "evaluate_adaptive",
    "grouped_player",
    "open_matchups",
    "plan_round",
]

DECISIONS = ("threshold", "ranking", "best_response")

Player = Callable[[Sequence[Matchup]], pd.DataFrame]
"""Plays the given matchup blocks and returns their entries frame (``EmpiricalGame.record_frame``)."""


@dataclasses.dataclass(frozen=True)
class AdaptiveEvaluationConfig(Checked):
    """Budget and stopping rule of an adaptive evaluation (TOML: ``[evaluation.adaptive]``)."""

    config_label: ClassVar[str] = "evaluation.adaptive."

    initial_episodes: int = bounded(64, 1)
    """Episodes every matchup gets in the first round."""
    batch_episodes: int = bounded(32, 1)
    """Episodes added to each matchup picked in a later round."""
    round_episodes: int = bounded(2048, 1)
    """Most episodes played per later round (over the whole table)."""
    budget_per_matchup: int = bounded(600, 1)
    """Budget = this times the number of matchups (the fixed protocol's spend: the paper's 600)."""
    max_episodes: int = bounded(2000, 1)
    """No matchup gets more episodes than this."""
    target_half_width: float = bounded(0.05, 0, 0.5, low_open=True, high_open=True)
    """A matchup whose interval half-width is at most this needs no more episodes."""
    level: float = bounded(0.95, 0, 1, low_open=True, high_open=True)
    """Confidence level of the intervals."""
    decisions: tuple[str, ...] = choice(DECISIONS, *DECISIONS, nonempty=True)
    """Which decisions keep a matchup open (subset of ``DECISIONS``)."""
    max_rounds: int = bounded(1000, 1)
    """Safety limit on the number of rounds."""
    sequential_correction: bool = True
    """Widen the intervals for the repeated looks (Bonferroni over a matchup's possible rounds), so a
    decision stopped early is still wrong with probability at most ``1 - level``."""

    def __post_init__(self) -> None:
        """Check the declared ranges, then the episode cap against the first round."""
        super().__post_init__()
        if self.max_episodes < self.initial_episodes:
            raise ConfigError.at("max_episodes", f"{self.max_episodes} is below initial_episodes "
                                 f"({self.initial_episodes})", self.config_label)
        if not isinstance(self.sequential_correction, bool):
            raise ConfigError.at("sequential_correction", f"expected true or false, got "
                                 f"{self.sequential_correction!r}", self.config_label)
        object.__setattr__(self, "decisions", tuple(self.decisions))

    @property
    def decision_level(self) -> float:
        """The per-look confidence level: ``level``, Bonferroni-corrected over the looks if enabled."""
        if not self.sequential_correction:
            return float(self.level)
        looks = 1 + -(-(self.max_episodes - self.initial_episodes) // self.batch_episodes)
        return 1.0 - (1.0 - float(self.level)) / looks

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> AdaptiveEvaluationConfig:
        """Build from a TOML table, naming unknown keys."""
        known = {field.name for field in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"evaluation.adaptive: unknown keys {unknown}; "
                              f"known: {', '.join(sorted(known))}")
        return config_io.from_dict(cls, data, "evaluation.adaptive")


@dataclasses.dataclass(frozen=True)
class AdaptiveResult:
    """What an adaptive evaluation did: one row per round, the episodes spent and why it stopped."""

    rounds: pd.DataFrame  # round, matchups, episodes, total_episodes, open_matchups
    episodes: int  # episodes in the table's matchups at the end
    stopped: str  # "resolved", "budget", "max_rounds" or "max_episodes"


def _table(game: EmpiricalGame, rows: Sequence[str], cols: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Row-role wins and episodes of the ``rows`` x ``cols`` sub-table."""
    wins, episodes = game.win_count_array(game.roles[0])
    i = [game.names(game.roles[0]).index(name) for name in rows]
    j = [game.names(game.roles[1]).index(name) for name in cols]
    return wins[np.ix_(i, j)], episodes[np.ix_(i, j)]


def _overlapping_pairs(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """(k, k) boolean: intervals ``a`` and ``b`` of a 1-D list overlap (diagonal False)."""
    overlap = (low[:, None] <= high[None, :]) & (low[None, :] <= high[:, None])
    return overlap & ~np.eye(low.size, dtype=bool)


def _ranking_open(wins: np.ndarray, episodes: np.ndarray, z: float, axis: int) -> np.ndarray:
    """Cells in rows (axis 0: row members) or columns whose member's mean score is not yet ordered."""
    p = (wins + 0.5) / (episodes + 1.0)
    variance = p * (1.0 - p) / np.maximum(episodes, 1.0)
    other = 1 - axis
    count = wins.shape[other]
    score = p.mean(axis=other)
    half = z * np.sqrt(variance.sum(axis=other)) / count
    tied = _overlapping_pairs(score - half, score + half).any(axis=1)
    return np.expand_dims(tied, other) & np.ones_like(wins, dtype=bool)


def _best_response_open(low: np.ndarray, high: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """Cells still competing to be the best row against each column, or the best column against a row.

    Against column ``j`` the row role's best response is the highest cell; every cell whose upper bound
    reaches the leader's lower bound is a rival. Against row ``i`` the column role's is the lowest cell;
    rivals are cells whose lower bound reaches the leader's upper bound. Contested only with 2+ rivals.
    """
    best_row = np.argmax(rate, axis=0)[None, :]
    row_rivals = high >= np.take_along_axis(low, best_row, axis=0)
    best_col = np.argmin(rate, axis=1)[:, None]
    col_rivals = low <= np.take_along_axis(high, best_col, axis=1)
    return ((row_rivals & (row_rivals.sum(axis=0, keepdims=True) > 1))
            | (col_rivals & (col_rivals.sum(axis=1, keepdims=True) > 1)))


def open_matchups(game: EmpiricalGame, config: AdaptiveEvaluationConfig, rows: Sequence[str],
                  cols: Sequence[str]) -> np.ndarray:
    """Boolean (rows, cols): matchups in an open decision whose half-width is above the target."""
    wins, episodes = _table(game, rows, cols)
    low, high = wilson_interval(wins, episodes, config.decision_level)
    rate = wins / np.maximum(episodes, 1.0)
    z = float(stats.norm.ppf(0.5 + config.decision_level / 2.0))
    undecided = np.zeros(wins.shape, dtype=bool)
    if "threshold" in config.decisions:
        undecided |= (low <= 0.5) & (high >= 0.5)
    if "ranking" in config.decisions:
        undecided |= _ranking_open(wins, episodes, z, 0) | _ranking_open(wins, episodes, z, 1)
    if "best_response" in config.decisions:
        undecided |= _best_response_open(low, high, rate)
    nominal_low, nominal_high = wilson_interval(wins, episodes, config.level)
    wide = (nominal_high - nominal_low) / 2.0 > config.target_half_width
    return undecided & wide & (episodes < config.max_episodes)


def plan_round(game: EmpiricalGame, config: AdaptiveEvaluationConfig, rows: Sequence[str] | None = None,
               cols: Sequence[str] | None = None, budget_left: int | None = None) -> list[Matchup]:
    """Return the next round's matchup blocks: the first round's top-up, or the widest open matchups."""
    row_role, col_role = game.roles
    rows = list(game.names(row_role) if rows is None else rows)
    cols = list(game.names(col_role) if cols is None else cols)
    left = np.inf if budget_left is None else max(int(budget_left), 0)
    _, episodes = _table(game, rows, cols)
    plan: list[Matchup] = []
    if (episodes < config.initial_episodes).any():
        for (i, j), have in np.ndenumerate(episodes):
            need = int(min(config.initial_episodes - have, left))
            if need > 0:
                plan.append(Matchup(rows[i], cols[j], need, int(have)))
                left -= need
        return plan
    wins, _ = _table(game, rows, cols)
    low, high = wilson_interval(wins, episodes, config.level)
    candidates = np.argwhere(open_matchups(game, config, rows, cols))
    order = np.argsort(-(high - low)[candidates[:, 0], candidates[:, 1]], kind="stable")
    room = min(config.round_episodes, left)
    for i, j in candidates[order]:
        give = int(min(config.batch_episodes, config.max_episodes - episodes[i, j], room))
        if give <= 0:
            break
        plan.append(Matchup(rows[i], cols[j], give, int(episodes[i, j])))
        room -= give
    return plan


def evaluate_adaptive(game: EmpiricalGame, play: Player, config: AdaptiveEvaluationConfig | None = None,
                      rows: Sequence[str] | None = None, cols: Sequence[str] | None = None,
                      budget: int | None = None,
                      on_round: Callable[[EmpiricalGame, int], None] | None = None) -> AdaptiveResult:
    """Play rounds planned by ``plan_round`` into ``game`` until no matchup is open or the budget is spent.

    ``budget`` (default ``config.budget_per_matchup`` times the matchups) caps the episodes in the
    ``rows`` x ``cols`` table, those already recorded included, so calling it again on a saved game
    resumes. ``on_round(game, round)`` runs after each round (e.g. to save the game).
    """
    config = config or AdaptiveEvaluationConfig()
    row_role, col_role = game.roles
    rows = list(game.names(row_role) if rows is None else rows)
    cols = list(game.names(col_role) if cols is None else cols)
    budget = config.budget_per_matchup * len(rows) * len(cols) if budget is None else int(budget)
    log = []
    stopped = "max_rounds"
    for round_index in range(config.max_rounds):
        spent = int(_table(game, rows, cols)[1].sum())
        if spent >= budget:
            stopped = "budget"
            break
        plan = plan_round(game, config, rows, cols, budget - spent)
        if not plan:
            stopped = "resolved"
            break
        game.record_frame(play(plan))
        played = sum(m.episodes for m in plan)
        log.append({"round": round_index, "matchups": len(plan), "episodes": played,
                    "total_episodes": spent + played,
                    "open_matchups": int(open_matchups(game, config, rows, cols).sum())})
        if on_round is not None:
            on_round(game, round_index)
    episodes = int(_table(game, rows, cols)[1].sum())
    frame = pd.DataFrame(log, columns=["round", "matchups", "episodes", "total_episodes", "open_matchups"])
    return AdaptiveResult(frame, episodes, stopped)


def engine_player(player: MatchupPlayer, policies: Mapping[str, Any], *, seed: int = 0,
                  max_games: int = 16_384) -> Player:
    """Return a ``Player`` that runs ``player`` with ``policies`` in chunks of at most ``max_games`` games."""

    def play(matchups: Sequence[Matchup]) -> pd.DataFrame:
        frames = [player(policies, chunk, seed) for chunk in chunk_matchups(list(matchups), max_games)]
        return pd.concat(frames, ignore_index=True)

    return play


def grouped_player(evaluate_pairs: Callable[[list[tuple[str, str]], int, int], pd.DataFrame],
                   seed: int) -> Player:
    """Return a ``Player`` over an API that plays one episode count for many pairs with one seed.

    Matchup blocks are grouped by ``(episodes, first_episode)``; each group is one call
    ``evaluate_pairs(pairs, episodes, block_seed)`` whose seed mixes ``seed`` with ``first_episode`` (so a
    later round never replays earlier episodes, and a resumed run replays the same ones). The call must
    return outcome counts with the game's role and outcome columns, one row per pair.
    """

    def play(matchups: Sequence[Matchup]) -> pd.DataFrame:
        groups: dict[tuple[int, int], list[tuple[str, str]]] = {}
        for m in matchups:
            groups.setdefault((m.episodes, m.first_episode), []).append((m.pursuer, m.evader))
        frames = []
        for (episodes, first), pairs in groups.items():
            block_seed = int(np.random.SeedSequence([int(seed), int(first)]).generate_state(1)[0])
            frames.append(evaluate_pairs(pairs, episodes, block_seed))
        return pd.concat(frames, ignore_index=True)

    return play
