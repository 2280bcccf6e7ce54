"""How far each generation's populations are from an equilibrium: a PSRO run's NashConv per generation.

PSRO records the NashConv of its meta-strategy profile inside each iteration's empirical game
(``PSROIteration.empirical_nash_conv``). A run that measures only what its meta-solver reads (the quadrotor
runner's ``"needed"`` evaluation: Hedge reads the newest member's row) never holds that full table while it
trains, so its ``PSRO.history`` stays empty; its final evaluation does hold it (every population member
against every other). ``nash_conv_by_generation`` reads that table afterwards. For the populations after
each generation k (the members of generation <= k; members without a generation, such as the handcrafted
initial ones, are in every population) it gives:

- ``restricted_value``: the value (the row role's win rate) of the game restricted to those members;
- ``restricted_nash_vs_final``: NashConv, in the game over the final populations, of that restricted
  game's Nash equilibrium: how much the later members gain against it (0 at the last generation);
- ``meta_solver_vs_restricted``: NashConv, inside the restricted game, of the meta-solver's profile over
  those populations (the mixtures that generation k + 1 trained against): what iteration k + 1's
  ``PSROIteration.empirical_nash_conv`` would have recorded on these win rates (NaN when the profile puts
  weight outside the restricted game, as AMSDRL's evader mixture does, or when it was not recorded);
- ``meta_solver_vs_final``: the same profile's NashConv in the game over the final populations.

NashConv is in win-rate units: the win probability that a best response among the members gains over the
profile, summed over both roles (0 at an equilibrium, at most 2). In payoff units (wins minus losses) of a
game without draws it is twice that.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.members import EmpiricalGameError
from skyduel.meta_solvers import nash_conv, nash_zero_sum

__all__ = ["NASH_CONV_COLUMNS", "nash_conv_by_generation", "training_profile"]

NASH_CONV_COLUMNS = ("restricted_value", "restricted_nash_vs_final", "meta_solver_vs_restricted",
                     "meta_solver_vs_final")
"""The NashConv table's value columns (besides each role's member count)."""


def _win_rate_table(game: EmpiricalGame, rows: Sequence[str], columns: Sequence[str]) -> np.ndarray:
    """The row role's win rates over ``rows`` x ``columns``; an unknown member or an unplayed matchup is an
    error naming it."""
    unknown = [name for name in (*rows, *columns) if name not in game]
    if unknown:
        raise EmpiricalGameError(f"NashConv by generation: {', '.join(unknown)} not in the empirical game")
    rates = game.win_rates(game.roles[0]).loc[list(rows), list(columns)].to_numpy(dtype=np.float64)
    if np.isnan(rates).any():
        row, column = np.argwhere(np.isnan(rates))[0]
        raise EmpiricalGameError(f"NashConv by generation: matchup {rows[row]} vs {columns[column]} has no "
                                 "games")
    return rates


def training_profile(mixtures: pd.DataFrame, generation: int, roles: tuple[str, str],
                     populations: Mapping[str, Sequence[str]]) -> dict[str, np.ndarray] | None:
    """Each role's own mixture over its population that ``generation``'s opponents trained against (the
    meta-strategy profile; the row role's comes from the column role's training mixture and vice versa),
    None when either mixture is not recorded. ``mixtures``: columns ``generation, role, opponent,
    probability`` (``role``: the trainee), as in a run's ``mixtures.parquet``."""
    profile = {}
    chosen = mixtures[mixtures["generation"] == generation] if not mixtures.empty else mixtures
    for role, trainee in ((roles[0], roles[1]), (roles[1], roles[0])):
        rows = chosen[chosen["role"] == trainee] if not chosen.empty else chosen
        if rows.empty:
            return None
        index = {name: i for i, name in enumerate(populations[role])}
        unknown = sorted(set(map(str, rows["opponent"])) - set(index))
        if unknown:
            raise EmpiricalGameError(f"the {trainee} mixture of generation {generation} names "
                                     f"{', '.join(unknown)}, not in the {role} population")
        weights = np.zeros(len(index))
        np.add.at(weights, [index[str(name)] for name in rows["opponent"]],
                  rows["probability"].to_numpy(dtype=np.float64))
        total = weights.sum()
        if not total > 0:
            raise EmpiricalGameError(f"the {trainee} mixture of generation {generation} has no weight")
        profile[role] = weights / total
    return profile


def nash_conv_by_generation(game: EmpiricalGame, populations: Mapping[str, Sequence[str]],
                            generations: Mapping[str, int],
                            mixtures: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per generation k (index ``generation``): each role's member count after k and the ``NASH_CONV_COLUMNS``
    (module docstring), from ``game``'s win rates over the final ``populations`` (role -> names in
    population order). ``generations`` gives each learned member's generation (others are initial);
    ``mixtures`` the training mixtures (``training_profile``; None: the meta-solver columns are NaN)."""
    row_role, column_role = game.roles
    final = {role: list(populations[role]) for role in game.roles}
    if not final[row_role] or not final[column_role]:
        raise EmpiricalGameError("NashConv by generation: both populations need a member")
    rates = _win_rate_table(game, final[row_role], final[column_role])

    def included(role: str, generation: int) -> np.ndarray:
        return np.array([generations.get(name, generation) <= generation for name in final[role]], dtype=bool)

    learned = sorted({generations[name] for role in game.roles for name in final[role]
                      if name in generations})
    records = []
    for generation in learned:
        rows, columns = included(row_role, generation), included(column_role, generation)
        if not rows.any() or not columns.any():
            continue
        restricted = rates[np.ix_(rows, columns)]
        x, y, value = nash_zero_sum(restricted)
        full_x, full_y = np.zeros(rows.size), np.zeros(columns.size)
        full_x[rows], full_y[columns] = x, y
        record = {f"{row_role}_members": int(rows.sum()), f"{column_role}_members": int(columns.sum()),
                  "generation": generation, "restricted_value": float(value),
                  "restricted_nash_vs_final": float(nash_conv(rates, full_x, full_y)),
                  "meta_solver_vs_restricted": np.nan, "meta_solver_vs_final": np.nan}
        profile = (training_profile(mixtures, generation + 1, game.roles, final)
                   if mixtures is not None else None)
        if profile is not None:
            meta_x, meta_y = profile[row_role], profile[column_role]
            record["meta_solver_vs_final"] = float(nash_conv(rates, meta_x, meta_y))
            if not meta_x[~rows].any() and not meta_y[~columns].any():
                record["meta_solver_vs_restricted"] = float(nash_conv(restricted, meta_x[rows],
                                                                      meta_y[columns]))
        records.append(record)
    header = ["generation", f"{row_role}_members", f"{column_role}_members", *NASH_CONV_COLUMNS]
    return pd.DataFrame(records, columns=header).set_index("generation")
