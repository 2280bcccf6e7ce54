"""Population metrics read from an ``EmpiricalGame``: NashConv of a meta-strategy profile, relative
population performance between two methods, the paper's balanced score and generation triangularity."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.members import EmpiricalGameError
from skyduel.meta_solvers import balanced_score, nash_conv, nash_zero_sum, triangularity_index

__all__ = [
    "game_nash_conv",
    "generation_win_rates",
    "population_balanced_score",
    "population_value",
    "relative_population_performance_between",
    "triangularity",
]


def _sub_table(frame: pd.DataFrame, rows: Sequence[str], cols: Sequence[str]) -> np.ndarray:
    """Return ``frame.loc[rows, cols]`` as an array, naming unknown members."""
    unknown = sorted(set(rows) - set(frame.index) | set(cols) - set(frame.columns))
    if unknown:
        raise EmpiricalGameError(f"members {unknown} are not in the right populations of the game")
    return frame.loc[list(rows), list(cols)].to_numpy()


def game_nash_conv(game: EmpiricalGame, profile: Mapping[str, np.ndarray]) -> float:
    """Return NashConv, inside the empirical game, of ``profile`` (role -> mixture over its population)."""
    row, col = game.roles
    return nash_conv(game.payoff_array(row), profile[row], profile[col])


def population_value(game: EmpiricalGame, pursuers: Sequence[str], evaders: Sequence[str]) -> float:
    """Return the zero-sum value (row payoff) of the sub-game ``pursuers`` x ``evaders``."""
    _, _, value = nash_zero_sum(_sub_table(game.payoffs(), pursuers, evaders))
    return value


def relative_population_performance_between(game: EmpiricalGame, first: Mapping[str, Sequence[str]],
                                            second: Mapping[str, Sequence[str]]) -> float:
    """Return the relative population performance of method ``first`` over ``second`` (Balduzzi et al.).

    Each method is a pair of populations (role -> member names). The asymmetric game is symmetrized by
    letting each method play both roles: ``(v(first_P, second_E) - v(second_P, first_E)) / 2`` in row
    payoff units, where ``v`` is the Nash value of the cross table; positive means ``first`` is stronger.
    """
    row, col = game.roles
    return 0.5 * (population_value(game, first[row], second[col]) - population_value(game, second[row],
                                                                                     first[col]))


def population_balanced_score(game: EmpiricalGame, pursuers: Sequence[str], evaders: Sequence[str],
                              opponent_pursuers: Sequence[str], opponent_evaders: Sequence[str]) -> float:
    """Return the paper's balanced score: min of the pursuers' and the evaders' mean win rates.

    The pursuer score is the mean win rate of ``pursuers`` against ``opponent_evaders``; the evader score
    that of ``evaders`` against ``opponent_pursuers`` (the paper: against the other methods' learned
    policies). Missing entries raise.
    """
    row, col = game.roles
    pursuer_rates = _sub_table(game.win_rates(row), pursuers, opponent_evaders)
    evader_rates = _sub_table(game.win_rates(col), evaders, opponent_pursuers)
    if np.isnan(pursuer_rates).any() or np.isnan(evader_rates).any():
        raise EmpiricalGameError("balanced score: some of the matchups are not evaluated yet")
    return float(balanced_score(pursuer_rates.mean(), evader_rates.mean()))


def generation_win_rates(game: EmpiricalGame, method: str | None = None) -> pd.DataFrame:
    """Return the pursuer win-rate matrix of one method's members ordered by generation (both roles)."""
    row, col = game.roles
    picked = {}
    for role in (row, col):
        members = [m for m in game.members(role) if method is None or m.method == method]
        by_generation = sorted(members, key=lambda member: member.generation)
        generations = [member.generation for member in by_generation]
        if len(set(generations)) != len(generations):
            raise EmpiricalGameError(f"{role} members of method {method!r} share generations {generations}; "
                                     "pick one method (and seed)")
        picked[role] = [member.name for member in by_generation]
    return game.win_rates(row).loc[picked[row], picked[col]]


def triangularity(game: EmpiricalGame, method: str | None = None) -> float:
    """Return the triangularity index of ``method``'s generation-by-generation pursuer win rates."""
    return triangularity_index(generation_win_rates(game, method).to_numpy())
