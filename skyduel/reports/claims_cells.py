"""The claims' cells: each claim metric's outcome counts read from one finished run.

``RunData`` is one finished run as the claims read it and ``CrossEvaluation`` a ``skyduel compare`` result;
the ``_*_cells`` builders turn them into the cells and the statistic that
``skyduel.reports.claims_statistics.estimate`` takes over seeds. ``skyduel.reports.claims`` measures the
claims from them and re-exports ``RunData`` and ``CrossEvaluation``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from skyduel.policy import Role, opposite
from skyduel.reports.claims_statistics import (
    OUTCOMES,
    SeedEstimate,
    Statistic,
    distinct_profiles,
    estimate,
    win_share,
)

__all__ = ["CrossEvaluation", "RunData"]

_PREFIX = {Role.PURSUER: "P", Role.EVADER: "E"}
_Built = tuple[np.ndarray, Statistic] | None  # a run's cells and their statistic, None when not played


@dataclasses.dataclass(frozen=True, eq=False)
class RunData:
    """One finished run as the claims read it."""

    method: str
    seed: int
    generations: int
    outcomes: pd.DataFrame
    """Final-evaluation counts: pursuer, evader and the ``OUTCOMES`` columns and ``episodes``."""
    exploits: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)
    """Cached exploits: role, generation, kind (member/agent), frames, exploiter, member, wins, games."""
    folder: str = ""
    agents: Mapping[str, Mapping[str, float]] = dataclasses.field(default_factory=dict)
    """The deployable agent of each role: member -> probability."""


@dataclasses.dataclass(frozen=True, eq=False)
class CrossEvaluation:
    """A ``skyduel compare`` result: its outcome counts and its runs (run, method, seed, pursuer, evader)."""

    outcomes: pd.DataFrame
    runs: pd.DataFrame
    notes: tuple[str, ...] = ()
    """What the reader found wrong with it (runs it does not cover), carried into the claims' notes."""


def _final(role: Role, run: RunData) -> str:
    """The name of ``run``'s final learned member of ``role``."""
    return f"{_PREFIX[role]}-gen{run.generations:02d}"


def _share_of(column: int, weights: Sequence[float]) -> Statistic:
    """Weighted mean over cells of the share of one count column (an exploiter's wins)."""
    weight = np.asarray(weights, dtype=np.float64)
    return lambda counts: (counts[..., column] / counts.sum(axis=-1)) @ weight



def _counts_by_pair(outcomes: pd.DataFrame) -> dict[tuple[str, str], np.ndarray]:
    """Outcome counts per (pursuer, evader), summed over repeated rows."""
    if outcomes.empty:
        return {}
    summed = outcomes.groupby(["pursuer", "evader"])[list(OUTCOMES)].sum()
    return {(str(p), str(e)): row.to_numpy(np.int64) for (p, e), row in summed.iterrows()}


def _cells(pairs: Mapping[tuple[str, str], np.ndarray],
           wanted: Sequence[tuple[str, str]]) -> np.ndarray | None:
    """The counts of ``wanted`` pairs in order; None when one was not played."""
    rows = [pairs.get(pair) for pair in wanted]
    if not rows or any(row is None or row.sum() == 0 for row in rows):
        return None
    return np.vstack(rows)


@dataclasses.dataclass
class _Collector:
    """Builds the estimates of one metric over a method's runs, noting what could not be measured."""

    draws: int
    level: float
    seed: int
    estimates: list[SeedEstimate] = dataclasses.field(default_factory=list)
    missing: dict[str, list[str]] = dataclasses.field(default_factory=dict)  # metric -> "method (seeds)"

    def notes(self) -> list[str]:
        """One sentence per metric that some method could not be measured on."""
        return [f"{metric!r} not measured for {'; '.join(where)}: the runs lack its games (or agent, "
                "or cached exploit)" for metric, where in self.missing.items()]

    def add(self, method: str, metric: str, claim: str, runs: Sequence[RunData],
            build: Callable[[RunData], _Built], role: Role | None = None,
            generation: int | None = None) -> SeedEstimate | None:
        """Estimate ``metric`` from ``build(run)`` per run; note the runs where it is missing."""
        cells, statistics, missing = {}, {}, []
        for run in runs:
            built = build(run)
            if built is None:
                missing.append(str(run.seed))
                continue
            cells[run.seed], statistics[run.seed] = built
        if missing:
            self.missing.setdefault(metric, []).append(f"{method} (seed{'s' * (len(missing) > 1)} "
                                                       f"{', '.join(missing)})")
            return None
        item = estimate(method, metric, cells, statistics, claim=claim, draws=self.draws, level=self.level,
                        seed=self.seed, role=role.value if role is not None else "", generation=generation)
        self.estimates.append(item)
        return item


def _generation_cells(run: RunData, role: Role, generations: Sequence[int]) -> _Built:
    """Cells of the new members of ``generations`` against every earlier member of the other role; the
    statistic is the mean over those generations of each one's mean win rate."""
    pairs = _counts_by_pair(run.outcomes)
    wanted, weights = [], []
    for g in generations:
        for j in range(g):
            new, old = f"{_PREFIX[role]}-gen{g:02d}", f"{_PREFIX[opposite(role)]}-gen{j:02d}"
            wanted.append((new, old) if role is Role.PURSUER else (old, new))
            weights.append(1.0 / (g * len(generations)))
    cells = _cells(pairs, wanted)
    return None if cells is None else (cells, win_share(role, weights))


def _opponent_cells(run: RunData, role: Role, opponents: Sequence[str]) -> _Built:
    """The final member of ``role`` against each of ``opponents``; their mean win rate."""
    final = _final(role, run)
    wanted = [(final, name) if role is Role.PURSUER else (name, final) for name in opponents]
    cells = _cells(_counts_by_pair(run.outcomes), wanted)
    return None if cells is None else (cells, win_share(role, np.full(len(opponents), 1.0 / len(opponents))))


def _agent_cells(run: RunData, role: Role, opponents: Sequence[str]) -> _Built:
    """The deployable agent of ``role`` against ``opponents``: its members' games weighted by the agent's
    mixture (its expected win rate, as ``skyduel.egta.deployable.agent_win_rates`` defines it)."""
    mixture = {name: float(p) for name, p in run.agents.get(role.value, {}).items() if p > 0}
    if not mixture:
        return None
    total = sum(mixture.values())
    wanted, weights = [], []
    for member, probability in mixture.items():
        for name in opponents:
            wanted.append((member, name) if role is Role.PURSUER else (name, member))
            weights.append(probability / total / len(opponents))
    cells = _cells(_counts_by_pair(run.outcomes), wanted)
    return None if cells is None else (cells, win_share(role, weights))


def _profile_cells(run: RunData, role: Role, opponents: Sequence[str]) -> _Built:
    """Every learned member of ``role`` against each held-out opponent; distinct outcome profiles."""
    members = [f"{_PREFIX[role]}-gen{g:02d}" for g in range(run.generations + 1)]
    wanted = [(m, o) if role is Role.PURSUER else (o, m) for m in members for o in opponents]
    cells = _cells(_counts_by_pair(run.outcomes), wanted)
    return None if cells is None else (cells, distinct_profiles(len(members), len(opponents)))


def _exploit_cells(run: RunData, role: Role, generation: int, kind: str, frames: int) -> _Built:
    """Each exploiter's games against the target members; the mean over exploiters of their win rate."""
    frame = run.exploits
    if frame.empty:
        return None
    rows = frame[(frame["role"] == role.value) & (frame["generation"] == generation) & (frame["kind"] == kind)
                 & (frame["frames"] == frames) & (frame["games"] > 0)]
    if rows.empty:
        return None
    totals = rows.groupby("exploiter")["games"].transform("sum").to_numpy(np.float64)
    weights = rows["games"].to_numpy(np.float64) / totals / rows["exploiter"].nunique()
    counts = np.column_stack([rows["wins"], rows["games"] - rows["wins"]]).astype(np.int64)
    return counts, _share_of(0, weights)


def _cross_cells(cross: CrossEvaluation, run: RunData, metric: str) -> _Built:
    """``P vs learned`` / ``E vs learned`` / ``balanced`` of one run from the compare outcomes (learned
    opponents: the final members of the other methods' runs, as ``cross_method_scores`` defines them)."""
    table = cross.runs
    me = table[(table["method"] == run.method) & (table["seed"] == run.seed)]
    if me.empty:
        return None
    me = me.iloc[0]
    single_method = table["method"].nunique() == 1
    others = table[(table["run"] != me["run"]) if single_method else (table["method"] != run.method)]
    if others.empty:
        return None
    pairs = _counts_by_pair(cross.outcomes)
    pursuer = [(me["pursuer"], evader) for evader in others["evader"]]
    evader = [(pursuer_name, me["evader"]) for pursuer_name in others["pursuer"]]
    count = len(others)
    if metric == "P vs learned":
        cells = _cells(pairs, pursuer)
        return None if cells is None else (cells, win_share(Role.PURSUER, np.full(count, 1.0 / count)))
    if metric == "E vs learned":
        cells = _cells(pairs, evader)
        return None if cells is None else (cells, win_share(Role.EVADER, np.full(count, 1.0 / count)))
    cells = _cells(pairs, pursuer + evader)
    if cells is None:
        return None
    p_stat = win_share(Role.PURSUER, np.r_[np.full(count, 1.0 / count), np.zeros(count)])
    e_stat = win_share(Role.EVADER, np.r_[np.zeros(count), np.full(count, 1.0 / count)])
    return cells, lambda counts: np.minimum(p_stat(counts), e_stat(counts))
