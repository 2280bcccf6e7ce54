"""The run's empirical game on disk: outcome counts per matchup and the opponent mixtures per generation.

``game/outcomes.parquet`` holds one row per (pursuer, evader, condition) with the counts of each episode
outcome; ``game/members.parquet`` lists the members of both populations. ``mixtures.parquet`` holds the
mixture each role trained against at each generation. Every write is atomic. A file that cannot be read
back (truncated, garbage, missing columns) raises ``DamagedFileError`` with what to do. ``game/training/`` and
``game/evaluation/`` hold the same counts as ``skyduel.egta.EmpiricalGame`` folders for the egta tools.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from skyduel.game.outcome import OUTCOME_NAMES, WINNING_OUTCOMES
from skyduel.io import DamagedFileError, atomic_write_with
from skyduel.policy import Role

if TYPE_CHECKING:
    from skyduel.egta import EmpiricalGame

__all__ = ["COUNT_COLUMNS", "EVALUATIONS_FIX", "MIXTURE_COLUMNS", "OUTCOME_COLUMNS", "MixtureTable",
           "OutcomeStore",
           "export_empirical_games", "pursuer_win_rate", "record_rows"]

COUNT_COLUMNS = tuple(OUTCOME_NAMES.values())  # capture, escape, pursuer_oob, evader_oob
"""Outcome counts per matchup (``skyduel.game.Outcome`` 1..4, in that order)."""
OUTCOME_COLUMNS = ("pursuer", "evader", "condition", *COUNT_COLUMNS, "episodes")
MIXTURE_COLUMNS = ("generation", "role", "opponent", "probability", "win_rate", "episodes")


EVALUATIONS_FIX = ("restore it from a copy, or delete it together with progress.json and resume: every "
                   "matchup is evaluated again (same seeds, same counts) and the trained members are reused")


def _read_parquet(path: Path, columns: tuple[str, ...]) -> pd.DataFrame:
    """Read a run table, raising ``DamagedFileError`` if it is unreadable or lacks ``columns``."""
    try:
        frame = pd.read_parquet(path)
    except Exception as error:  # pyarrow raises several types (ArrowInvalid, OSError, ...) for bad files
        raise DamagedFileError(path, f"{type(error).__name__}: {error}", EVALUATIONS_FIX) from error
    missing = [column for column in columns if column not in frame.columns]
    if missing:
        raise DamagedFileError(path, f"columns {missing} are missing", EVALUATIONS_FIX)
    return frame


def _write_parquet(frame: pd.DataFrame, path: Path) -> None:
    """Write ``frame`` to ``path`` as parquet atomically."""
    atomic_write_with(path, lambda temporary: frame.to_parquet(temporary, index=False))


def pursuer_win_rate(frame: pd.DataFrame) -> pd.Series:
    """Pursuer win rate of outcome rows: its winning outcomes (``skyduel.game.outcome``) / episodes."""
    wins = sum(frame[outcome.name.lower()] for outcome in WINNING_OUTCOMES[Role.PURSUER])
    return wins / frame["episodes"].clip(lower=1)


class OutcomeStore:
    """Outcome counts per (pursuer, evader, condition); a matchup is evaluated at most once per condition."""

    def __init__(self, path: Path) -> None:
        """Load ``path`` (parquet) if it exists."""
        self.path = Path(path)
        if self.path.is_file():
            self.frame = _read_parquet(self.path, OUTCOME_COLUMNS)
        else:
            self.frame = pd.DataFrame({column: pd.Series(dtype="int64" if column in COUNT_COLUMNS
                                                          or column == "episodes" else "object")
                                       for column in OUTCOME_COLUMNS})

    def has(self, pursuer: str, evader: str, condition: str) -> bool:
        """True when the matchup has counts under ``condition``."""
        frame = self.frame
        return bool(((frame["pursuer"] == pursuer) & (frame["evader"] == evader)
                     & (frame["condition"] == condition)).any())

    def missing(self, pairs: list[tuple[str, str]], condition: str) -> list[tuple[str, str]]:
        """Return the (pursuer, evader) pairs without counts under ``condition``, in order."""
        have = set(zip(self.frame["pursuer"][self.frame["condition"] == condition],
                       self.frame["evader"][self.frame["condition"] == condition], strict=True))
        return [pair for pair in pairs if pair not in have]

    def add(self, rows: pd.DataFrame) -> None:
        """Add outcome rows (columns ``OUTCOME_COLUMNS``), replacing existing rows of the same matchups."""
        rows = rows.loc[:, list(OUTCOME_COLUMNS)]
        key = ["pursuer", "evader", "condition"]
        merged = pd.concat([self.frame, rows], ignore_index=True).drop_duplicates(key, keep="last")
        self.frame = merged.reset_index(drop=True)
        _write_parquet(self.frame, self.path)

    def win_rates(self, condition: str) -> pd.DataFrame:
        """Pursuer win-rate matrix (rows pursuers, columns evaders) under ``condition``; NaN where unknown."""
        frame = self.frame[self.frame["condition"] == condition]
        table = frame.assign(win_rate=pursuer_win_rate(frame))
        return table.pivot(index="pursuer", columns="evader", values="win_rate")

    def lookup(self, pursuer: str, evader: str, condition: str) -> pd.Series:
        """Return the counts row of one matchup (KeyError when it is missing)."""
        frame = self.frame
        rows = frame[(frame["pursuer"] == pursuer) & (frame["evader"] == evader)
                     & (frame["condition"] == condition)]
        if rows.empty:
            raise KeyError(f"no outcomes for {pursuer} vs {evader} under {condition}")
        return rows.iloc[-1]


class MixtureTable:
    """The opponent mixture each role trained against at each generation (``mixtures.parquet``)."""

    def __init__(self, path: Path) -> None:
        """Load ``path`` if it exists."""
        self.path = Path(path)
        if self.path.is_file():
            self.frame = _read_parquet(self.path, MIXTURE_COLUMNS)
        else:
            self.frame = pd.DataFrame({"generation": pd.Series(dtype="int64"),
                                       "role": pd.Series(dtype="object"),
                                       "opponent": pd.Series(dtype="object"),
                                       "probability": pd.Series(dtype="float64"),
                                       "win_rate": pd.Series(dtype="float64"),
                                       "episodes": pd.Series(dtype="int64")})

    def set(self, generation: int, role: str, opponents: list[str], probabilities: np.ndarray,
            win_rates: np.ndarray, episodes: np.ndarray) -> None:
        """Store (replacing) the mixture of ``role`` at ``generation`` and save atomically."""
        keep = ~((self.frame["generation"] == generation) & (self.frame["role"] == role))
        rows = pd.DataFrame({"generation": generation, "role": role, "opponent": opponents,
                             "probability": np.asarray(probabilities, dtype=np.float64),
                             "win_rate": np.asarray(win_rates, dtype=np.float64),
                             "episodes": np.asarray(episodes, dtype=np.int64)})
        self.frame = pd.concat([self.frame[keep], rows], ignore_index=True)
        _write_parquet(self.frame, self.path)

    def get(self, generation: int, role: str) -> pd.DataFrame:
        """Return the mixture rows of ``role`` at ``generation`` (empty if not yet stored)."""
        frame = self.frame
        return frame[(frame["generation"] == generation) & (frame["role"] == role)].reset_index(drop=True)


def export_empirical_games(outcomes: pd.DataFrame, members: list, folder: Path, method: str,
                           seed: int) -> None:
    """Save the outcomes as ``skyduel.egta.EmpiricalGame`` folders, one per condition (``folder/<cond>``).

    ``members`` are ``skyduel.runner.members.Member`` records (both roles, population order); every name
    in ``outcomes`` must be among them. The run's ``outcomes.parquet`` stays the record that resumes use.
    """
    from skyduel.egta import EmpiricalGame
    from skyduel.egta import Member as GameMember
    from skyduel.game import PURSUIT_EVASION

    for condition, frame in outcomes.groupby("condition"):
        game = EmpiricalGame(scheme=PURSUIT_EVASION)
        for member in members:
            game.add_member(GameMember(name=member.name, role=member.role.value,
                                       generation=max(member.generation, 0), method=method if member.learned
                                       else "", seed=seed if member.learned else None, kind=member.kind,
                                       checkpoint=f"members/{member.role.value}/{member.name}"
                                       if member.learned else None))
        record_rows(game, frame)
        game.save(folder / str(condition))


def record_rows(empirical: EmpiricalGame, rows: pd.DataFrame, top_up: bool = False) -> None:
    """Add outcome rows (``OUTCOME_COLUMNS``) of members ``empirical`` holds to it; with ``top_up`` the rows
    are totals and only what ``empirical`` does not hold yet is added."""
    held: dict[tuple[str, str], np.ndarray] = {}
    if top_up and empirical.revision:
        entries = empirical.entries()
        columns = ["episodes", *COUNT_COLUMNS]
        held = {(p, e): values for p, e, values in zip(entries["pursuer"], entries["evader"],
                                                       entries[columns].to_numpy(np.int64), strict=True)}
    for row in rows.itertuples(index=False):
        if row.pursuer not in empirical or row.evader not in empirical:
            continue
        totals = np.array([row.episodes, *(getattr(row, name) for name in COUNT_COLUMNS)], dtype=np.int64)
        delta = totals - held.get((row.pursuer, row.evader), np.zeros_like(totals))
        if delta[0] > 0:
            empirical.record(row.pursuer, row.evader, episodes=int(delta[0]),
                             outcomes={name: int(count) for name, count in zip(COUNT_COLUMNS, delta[1:],
                                                                                  strict=True)})
