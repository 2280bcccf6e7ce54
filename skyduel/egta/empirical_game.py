"""``EmpiricalGame``: two growing populations and the summed outcomes of every matchup between them.

Entries hold sums (episode count, outcome counts, payoff sums, summed episode statistics), never means,
so they refine with more episodes and merge exactly from several workers. Rates and payoffs are derived
as DataFrames labelled by member name; a matchup never evaluated is NaN, never 0. The table is two-player
zero-sum: the column role's payoff is minus the row role's.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from skyduel.egta.members import EmpiricalGameError, Member, OutcomeScheme
from skyduel.matchup import STAT_PREFIX

__all__ = ["STAT_PREFIX", "EmpiricalGame"]



class EmpiricalGame:
    """Populations of two roles and the outcome sums of their matchups (row role = ``roles[0]``)."""

    def __init__(self, roles: Sequence[str] = ("pursuer", "evader"), *, scheme: OutcomeScheme | None,
                 payoff_bounds: tuple[float, float] = (-1.0, 1.0)) -> None:
        """Create an empty game counting ``scheme``'s outcomes (the quadrotor game's is
        ``skyduel.game.PURSUIT_EVASION``); with ``scheme=None`` entries hold payoffs only and
        ``payoff_bounds`` map payoffs to win rates."""
        self._roles = tuple(str(role) for role in roles)
        if len(self._roles) != 2 or self._roles[0] == self._roles[1]:
            raise EmpiricalGameError(f"an empirical game needs two distinct roles, got {self._roles}")
        self._scheme = scheme if scheme is not None else OutcomeScheme((), ())
        low, high = (float(bound) for bound in payoff_bounds)
        if not low < high:
            raise EmpiricalGameError(f"payoff_bounds must be (low, high) with low < high, "
                                     f"got {payoff_bounds}")
        self._bounds = (low, high)
        self._members: dict[str, Member] = {}
        self._order: dict[str, list[str]] = {role: [] for role in self._roles}
        self._columns: list[str] = ["episodes", *self._scheme.outcomes, "payoff_sum", "payoff_sq_sum"]
        self._entries: dict[tuple[str, str], np.ndarray] = {}
        self._revision = 0

    # ----- populations -------------------------------------------------------------------------------
    @property
    def revision(self) -> int:
        """A counter that changes whenever a member or an entry is added (for caching derived results)."""
        return self._revision

    @property
    def roles(self) -> tuple[str, str]:
        """The two roles, row role first."""
        return self._roles  # type: ignore[return-value]

    @property
    def scheme(self) -> OutcomeScheme:
        """The outcomes counted per entry and which are wins."""
        return self._scheme

    @property
    def payoff_bounds(self) -> tuple[float, float]:
        """The range of one episode's payoff to the row role."""
        return self._bounds

    def _role(self, role: str) -> str:
        """Return ``role`` as a plain string, or raise naming the known roles."""
        role = str(role)
        if role not in self._order:
            raise EmpiricalGameError(f"unknown role {role!r}; the game's roles are {', '.join(self._roles)}")
        return role

    def other(self, role: str) -> str:
        """Return the role opposite to ``role``."""
        role = self._role(role)
        return self._roles[1] if role == self._roles[0] else self._roles[0]

    def add_member(self, member: Member | None = None, **fields: Any) -> Member:
        """Append a member (a ``Member`` or its fields) to its role's population; names must be unique."""
        if member is None:
            member = Member(**fields)
        elif fields:
            raise EmpiricalGameError("pass either a Member or its fields, not both")
        self._role(member.role)
        if member.name in self._members:
            raise EmpiricalGameError(f"member {member.name!r} is already in the game (as a "
                                     f"{self._members[member.name].role}); names must be unique")
        self._members[member.name] = member
        self._order[member.role].append(member.name)
        self._revision += 1
        return member

    def members(self, role: str) -> tuple[Member, ...]:
        """Return ``role``'s members in the order they were added (newest last)."""
        return tuple(self._members[name] for name in self._order[self._role(role)])

    def names(self, role: str) -> list[str]:
        """Return the names of ``role``'s members in population order."""
        return list(self._order[self._role(role)])

    def member(self, name: str) -> Member:
        """Return the member called ``name``."""
        try:
            return self._members[name]
        except KeyError:
            raise EmpiricalGameError(f"no member named {name!r} in the game") from None

    def __contains__(self, name: object) -> bool:
        """Return whether a member called ``name`` exists."""
        return name in self._members

    def population_size(self, role: str) -> int:
        """Return the number of members of ``role``."""
        return len(self._order[self._role(role)])

    def latest(self, role: str) -> Member:
        """Return ``role``'s newest member."""
        names = self._order[self._role(role)]
        if not names:
            raise EmpiricalGameError(f"the {role} population is empty")
        return self._members[names[-1]]

    # ----- recording ---------------------------------------------------------------------------------
    def _key(self, row: str, col: str) -> tuple[str, str]:
        """Check that ``row``/``col`` are members of the row and column roles."""
        for name, role in ((row, self._roles[0]), (col, self._roles[1])):
            if self.member(name).role != role:
                raise EmpiricalGameError(f"member {name!r} is a {self._members[name].role}, "
                                         f"expected a {role}")
        return row, col

    def _column(self, name: str) -> int:
        """Return the index of entries column ``name``, adding it (NaN for earlier episodes) if new."""
        if name not in self._columns:
            self._columns.append(name)
            for key, values in self._entries.items():
                self._entries[key] = np.append(values, np.nan if values[0] > 0 else 0.0)
        return self._columns.index(name)

    def record(self, row: str, col: str, *, episodes: int, outcomes: Mapping[str, int] | None = None,
               payoff_sum: float | None = None, payoff_sq_sum: float | None = None,
               stats: Mapping[str, float] | None = None) -> None:
        """Add ``episodes`` episodes of ``row`` (row role) against ``col`` to their entry.

        ``outcomes`` counts each outcome of the scheme (they must add up to ``episodes``); ``payoff_sum``
        is the row role's summed payoff (derived as wins minus losses when omitted and the scheme has
        wins); ``stats`` are per-episode statistics summed over these episodes.
        """
        key = self._key(row, col)
        if isinstance(episodes, bool) or not isinstance(episodes, int | np.integer) or episodes < 0:
            raise EmpiricalGameError(f"episodes must be a non-negative integer, got {episodes!r}")
        values = {"episodes": float(episodes)}
        counts = dict(outcomes or {})
        unknown = sorted(set(counts) - set(self._scheme.outcomes))
        if unknown:
            raise EmpiricalGameError(f"unknown outcomes {unknown}; the game counts "
                                     f"{list(self._scheme.outcomes)}")
        if self._scheme.outcomes:
            if sum(counts.values()) != episodes:
                raise EmpiricalGameError(f"{row} vs {col}: outcome counts add up to {sum(counts.values())}, "
                                         f"not to the {episodes} episodes")
            values.update({name: float(counts.get(name, 0)) for name in self._scheme.outcomes})
        if payoff_sum is None:
            row_wins = sum(counts.get(name, 0) for name in self._scheme.wins_for(self._roles[0]))
            col_wins = sum(counts.get(name, 0) for name in self._scheme.wins_for(self._roles[1]))
            if episodes and not self._scheme.wins:
                raise EmpiricalGameError("payoff_sum is required when the outcome scheme defines no wins")
            payoff_sum, payoff_sq_sum = float(row_wins - col_wins), float(row_wins + col_wins)
        values["payoff_sum"] = float(payoff_sum)
        values["payoff_sq_sum"] = np.nan if payoff_sq_sum is None else float(payoff_sq_sum)
        for name, total in (stats or {}).items():
            values[STAT_PREFIX + name] = float(total)
        self._add(key, values)

    def _add(self, key: tuple[str, str], values: Mapping[str, float]) -> None:
        """Add named sums to an entry; columns absent from ``values`` become NaN if episodes were added."""
        indices = {name: self._column(name) for name in values}
        increment = np.full(len(self._columns), np.nan if values.get("episodes", 0.0) > 0 else 0.0)
        for name, index in indices.items():
            increment[index] = values[name]
        increment[0] = values.get("episodes", 0.0)
        current = self._entries.get(key)
        self._entries[key] = increment if current is None else current + increment
        self._revision += 1

    def record_frame(self, frame: pd.DataFrame) -> None:
        """Add every row of an entries-shaped frame (columns as in ``entries()``) to the table."""
        row_role, col_role = self._roles
        missing = {row_role, col_role, "episodes"} - set(frame.columns)
        if missing:
            raise EmpiricalGameError(f"entries frame lacks columns {sorted(missing)}")
        value_columns = [column for column in frame.columns if column not in (row_role, col_role)]
        for record in frame.to_dict("records"):
            key = self._key(record[row_role], record[col_role])
            self._add(key, {column: float(record[column]) for column in value_columns})

    def merge(self, other: EmpiricalGame) -> None:
        """Add ``other``'s members (identical metadata required) and entry sums into this game."""
        if other.roles != self.roles or other.scheme != self.scheme:
            raise EmpiricalGameError(f"cannot merge games with roles/outcomes {other.roles}/"
                                     f"{other.scheme.outcomes} into {self.roles}/{self.scheme.outcomes}")
        for role in other.roles:
            for member in other.members(role):
                if member.name in self._members:
                    if self._members[member.name] != member:
                        raise EmpiricalGameError(f"member {member.name!r} differs between the two games: "
                                                 f"{self._members[member.name]} vs {member}")
                else:
                    self.add_member(member)
        self.record_frame(other.entries())

    def copy(self) -> EmpiricalGame:
        """Return an independent copy."""
        return copy.deepcopy(self)

    # ----- views -------------------------------------------------------------------------------------
    def entries(self) -> pd.DataFrame:
        """Return one row per evaluated matchup: the two names, episodes, outcome counts and sums."""
        row_role, col_role = self._roles
        keys = list(self._entries)
        data = np.array([self._entries[key] for key in keys]).reshape(len(keys), len(self._columns))
        frame = pd.DataFrame(data, columns=self._columns)
        frame.insert(0, col_role, [key[1] for key in keys])
        frame.insert(0, row_role, [key[0] for key in keys])
        for column in ["episodes", *self._scheme.outcomes]:
            frame[column] = frame[column].astype(np.int64)
        return frame

    def stat_names(self) -> list[str]:
        """Return the names of the summed episode statistics recorded so far."""
        return [column[len(STAT_PREFIX):] for column in self._columns if column.startswith(STAT_PREFIX)]

    def _sums(self, column: str | None) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(sums of column, episodes)``, each a (row members, col members) array (0 if missing)."""
        rows, cols = self._order[self._roles[0]], self._order[self._roles[1]]
        sums = np.zeros((len(rows), len(cols)))
        episodes = np.zeros((len(rows), len(cols)))
        row_index = {name: i for i, name in enumerate(rows)}
        col_index = {name: j for j, name in enumerate(cols)}
        at = self._columns.index(column) if column is not None else 0
        for (row, col), values in self._entries.items():
            i, j = row_index[row], col_index[col]
            episodes[i, j] = values[0]
            sums[i, j] = values[at]
        return sums, episodes

    def _matrix(self, column: str | None, role: str | None = None) -> np.ndarray:
        """Return a (row members, col members) array of one column's sum divided by episodes (NaN if 0)."""
        sums, episodes = self._sums(column)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(episodes > 0, sums / np.where(episodes > 0, episodes, 1.0), np.nan)

    def outcome_count_array(self) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(counts, episodes)``: counts shaped (row members, col members, outcomes), row role rows.

        Outcomes follow ``scheme.outcomes``; a matchup never evaluated has episodes 0 and counts 0.
        """
        if not self._scheme.outcomes:
            raise EmpiricalGameError("this game counts no outcomes (payoff-only scheme); binomial intervals "
                                     "and the outcome bootstrap need outcome counts")
        arrays = [self._sums(name) for name in self._scheme.outcomes]
        return np.stack([sums for sums, _ in arrays], axis=-1), arrays[0][1]

    def win_count_array(self, role: str) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(wins, episodes)`` of ``role`` per matchup, shape (its members, opponents)."""
        role = self._role(role)
        wins = self._scheme.wins_for(role)
        if not wins:
            raise EmpiricalGameError(f"the outcome scheme defines no wins for {role}; binomial win-rate "
                                     "intervals need win counts")
        total = sum(self._sums(name)[0] for name in wins)
        episodes = self._sums(None)[1]
        return (total, episodes) if role == self._roles[0] else (total.T, episodes.T)

    def win_rate_interval(self, role: str | None = None, level: float = 0.95,
                          method: str = "wilson") -> tuple[pd.DataFrame, pd.DataFrame]:
        """Return ``(low, high)`` frames: ``method`` binomial interval of ``role``'s win rate at ``level``.

        Computed from the summed win and episode counts, so merged games give exactly the interval of
        the pooled episodes; a matchup never evaluated is NaN. ``method`` is "wilson" or "jeffreys".
        """
        from skyduel.egta.intervals import binomial_interval

        role = self._roles[0] if role is None else self._role(role)
        low, high = binomial_interval(*self.win_count_array(role), level, method)
        return self._frame(low, role), self._frame(high, role)

    def outcome_interval(self, outcome: str, level: float = 0.95,
                         method: str = "wilson") -> tuple[pd.DataFrame, pd.DataFrame]:
        """Return ``(low, high)`` frames of the binomial interval of ``outcome``'s share (row role rows)."""
        from skyduel.egta.intervals import binomial_interval

        if outcome not in self._scheme.outcomes:
            raise EmpiricalGameError(f"unknown outcome {outcome!r}; "
                                     f"known: {', '.join(self._scheme.outcomes)}")
        counts, episodes = self._sums(outcome)
        low, high = binomial_interval(counts, episodes, level, method)
        return self._frame(low, self._roles[0]), self._frame(high, self._roles[0])

    def intervals(self, level: float = 0.95, method: str = "wilson") -> pd.DataFrame:
        """Return one row per evaluated matchup and quantity: rate with its binomial interval
        (``skyduel.egta.intervals.matchup_intervals``)."""
        from skyduel.egta.intervals import matchup_intervals

        return matchup_intervals(self, level, method)

    def _frame(self, array: np.ndarray, role: str) -> pd.DataFrame:
        """Label an array oriented for ``role`` (its members as rows)."""
        other = self.other(role)
        return pd.DataFrame(array, index=pd.Index(self._order[role], name=role),
                            columns=pd.Index(self._order[other], name=other))

    def episode_counts(self) -> pd.DataFrame:
        """Return the number of episodes per matchup (row role rows), 0 where never evaluated."""
        rows, cols = self._order[self._roles[0]], self._order[self._roles[1]]
        counts = np.zeros((len(rows), len(cols)))
        index = {name: i for i, name in enumerate(rows)}, {name: j for j, name in enumerate(cols)}
        for (row, col), values in self._entries.items():
            counts[index[0][row], index[1][col]] = values[0]
        return self._frame(counts.astype(np.int64), self._roles[0])

    def payoff_array(self, role: str) -> np.ndarray:
        """Return ``role``'s mean payoff per matchup, shape (its members, opponents); NaN if missing."""
        payoff = self._matrix("payoff_sum")
        return payoff if self._role(role) == self._roles[0] else -payoff.T

    def win_rate_array(self, role: str) -> np.ndarray:
        """Return ``role``'s win rate per matchup, shape (its members, opponents); NaN if missing."""
        role = self._role(role)
        wins = self._scheme.wins_for(role)
        if wins:
            rates = sum(self._matrix(name) for name in wins)
            return rates if role == self._roles[0] else rates.T
        low, high = self._bounds
        return (self.payoff_array(role) - (-high if role == self._roles[1] else low)) / (high - low)

    def payoffs(self, role: str | None = None) -> pd.DataFrame:
        """Return ``role``'s (default: row role) mean payoff per matchup as a labelled frame."""
        role = self._roles[0] if role is None else self._role(role)
        return self._frame(self.payoff_array(role), role)

    def win_rates(self, role: str | None = None) -> pd.DataFrame:
        """Return ``role``'s (default: row role) win rate per matchup as a labelled frame."""
        role = self._roles[0] if role is None else self._role(role)
        return self._frame(self.win_rate_array(role), role)

    def outcome_rates(self, outcome: str) -> pd.DataFrame:
        """Return the frequency of ``outcome`` per matchup (row role rows)."""
        if outcome not in self._scheme.outcomes:
            raise EmpiricalGameError(f"unknown outcome {outcome!r}; "
                                     f"known: {', '.join(self._scheme.outcomes)}")
        return self._frame(self._matrix(outcome), self._roles[0])

    def stat_means(self, stat: str) -> pd.DataFrame:
        """Return the per-episode mean of summed statistic ``stat`` per matchup (row role rows)."""
        if STAT_PREFIX + stat not in self._columns:
            raise EmpiricalGameError(f"no statistic {stat!r} recorded; known: {', '.join(self.stat_names())}")
        return self._frame(self._matrix(STAT_PREFIX + stat), self._roles[0])

    def missing(self, episodes: int = 1, rows: Iterable[str] | None = None,
                cols: Iterable[str] | None = None) -> list[tuple[str, str, int]]:
        """Return ``(row, col, episodes still needed)`` for matchups with fewer than ``episodes`` episodes."""
        row_names = self._order[self._roles[0]] if rows is None else list(rows)
        col_names = self._order[self._roles[1]] if cols is None else list(cols)
        result = []
        for row in row_names:
            for col in col_names:
                key = self._key(row, col)
                have = int(self._entries[key][0]) if key in self._entries else 0
                if have < episodes:
                    result.append((row, col, episodes - have))
        return result

    def episodes_of(self, row: str, col: str) -> int:
        """Return how many episodes the matchup ``row`` vs ``col`` has."""
        key = self._key(row, col)
        return int(self._entries[key][0]) if key in self._entries else 0

    # ----- persistence -------------------------------------------------------------------------------
    def save(self, path: str | Path, interval_level: float = 0.95) -> None:
        """Save to folder ``path`` (parquet entries, intervals at ``interval_level``, JSON manifest)."""
        from skyduel.egta.persistence import save_game

        save_game(self, path, interval_level)

    @classmethod
    def load(cls, path: str | Path) -> EmpiricalGame:
        """Load a game saved by ``save``; another format version or a damaged file raises an error."""
        from skyduel.egta.persistence import load_game

        return load_game(path)

    def __repr__(self) -> str:
        """Summarize the populations and the evaluated entries."""
        sizes = ", ".join(f"{role}={len(self._order[role])}" for role in self._roles)
        return f"EmpiricalGame({sizes}, entries={len(self._entries)})"
