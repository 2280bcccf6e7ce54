"""The paper's three claims measured over seeds: each claim metric's cells from the runs, ``measure_claims``.

Input is plain data (``RunData`` per method and seed, a ``CrossEvaluation`` from ``skyduel compare``);
``skyduel.runner.results`` reads them from run directories. Every quantity is a statistic of one run's
outcome counts (its *cells*: matchups with counts per outcome), averaged over the method's seeds:

- claim (i), per generation ``g >= 1``: the new member's win rate against every earlier member of the
  other role (pursuer ``P-gen g`` against ``E-gen j``, ``j < g``; the evader alike), and the exploiter
  win rate against each generation's cached target (a member, or the final deployable agent);
- claim (ii), the final members and the deployable agents (the Nash mixture of ``RUN/agents``, scored
  as its members' games weighted by the mixture) against opponents they never trained with: APF
  (pursuer; under the paper's pretraining it is evaluation-only), the held-out pool
  (``skyduel.oracles.heldout.HELDOUT_POOL``) and the other methods' final members (``P vs learned``,
  ``E vs learned``, ``balanced``: as in ``skyduel.runner.cross_method.cross_method_scores``);
- claim (iii), behavioural diversity: the number of distinct outcome profiles among a role's learned
  members, a profile being the most frequent outcome (capture, escape, pursuer_oob, evader_oob) against
  each held-out opponent.

Each metric's cells are built here from the runs; the statistics over seeds (a hierarchical bootstrap over
seeds, then games; differences with verdicts and the seeds that would resolve them) are
``skyduel.reports.claims_statistics``, whose public names this module re-exports.

``RESULTS.md`` is rendered from a ``Claims`` by ``skyduel.reports.claims_markdown`` (``claims_markdown``,
re-exported here).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from skyduel.errors import ConfigError
from skyduel.oracles.heldout import HELDOUT_POOL
from skyduel.policy import Role, opposite
from skyduel.reports.claims_markdown import claims_markdown
from skyduel.reports.claims_statistics import (
    DRAWS,
    OUTCOMES,
    Difference,
    SeedEstimate,
    Statistic,
    difference,
    distinct_profiles,
    estimate,
    estimates_frame,
    lower_is_better,
    seeds_to_resolve,
    verdict,
    win_share,
)

__all__ = [
    "DRAWS",
    "OUTCOMES",
    "UNSEEN_HEADLINES",
    "Claims",
    "CrossEvaluation",
    "Difference",
    "RunData",
    "SeedEstimate",
    "Statistic",
    "claims_markdown",
    "difference",
    "distinct_profiles",
    "estimate",
    "estimates_frame",
    "lower_is_better",
    "measure_claims",
    "seeds_to_resolve",
    "verdict",
    "win_share",
]

UNSEEN_HEADLINES = ("P vs learned", "E vs learned", "balanced", "P vs APF", "P vs held-out", "E vs held-out",
                    "P agent vs APF", "P agent vs held-out", "E agent vs held-out")
"""The claim (ii) metrics compared between methods and drawn as bars (per held-out opponent: tables only)."""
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


@dataclasses.dataclass(frozen=True)
class Claims:
    """Everything ``RESULTS.md`` states: the estimates, the differences with verdicts, and notes."""

    estimates: pd.DataFrame  # estimates_frame rows
    differences: tuple[Difference, ...]
    notes: tuple[str, ...]
    methods: tuple[str, ...]
    seeds: Mapping[str, tuple[int, ...]]
    level: float = 0.95

    def differences_frame(self) -> pd.DataFrame:
        """One row per difference: claim, metric, comparison, point, low, high, verdict, seeds needed."""
        return pd.DataFrame([{"claim": d.claim, "metric": d.metric, "comparison": f"{d.first} - {d.second}",
                              "difference": d.point, "low": d.low, "high": d.high, "verdict": d.verdict,
                              "seeds needed": d.seeds_needed} for d in self.differences],
                            columns=["claim", "metric", "comparison", "difference", "low", "high", "verdict",
                                     "seeds needed"])


def _generation_metric(role: Role, generation: int | None) -> str:
    """``P new vs earlier, gen 2`` (or ``..., mean`` over every generation)."""
    return f"{_PREFIX[role]} new vs earlier, {'mean' if generation is None else f'gen {generation}'}"


def _exploit_metric(role: Role, generation: int, kind: str, frames: int) -> str:
    """``P exploited, gen 2 agent (4M frames)``: the exploiters' win rate against that target."""
    budget = f"{frames / 1e6:g}M" if frames >= 1_000_000 else f"{frames:d}"
    return f"{_PREFIX[role]} exploited, gen {generation} {kind} ({budget} frames)"


def measure_claims(runs: Mapping[str, Sequence[RunData]], cross: CrossEvaluation | None = None, *,
                   reference: str | None = None, draws: int = DRAWS, level: float = 0.95,
                   seed: int = 0) -> Claims:
    """Measure the three claims for each method's runs; differences are ``reference`` (default: the first
    method) minus each other method, and, per method, first against last cached exploit."""
    if isinstance(draws, bool) or not isinstance(draws, int | np.integer) or draws < 1:
        raise ConfigError(f"draws (--draws): the bootstrap needs at least 1 draw per estimate, got {draws!r}")
    methods = tuple(runs)
    if not methods or any(not runs[m] for m in methods):
        raise ConfigError("measure_claims needs at least one run of every method")
    reference = reference or methods[0]
    if reference not in runs:
        raise ConfigError(f"reference method {reference!r} has no runs; methods: {', '.join(methods)}")
    collect = _Collector(draws, level, seed)
    by_key: dict[tuple[str, str], SeedEstimate] = {}
    differences: list[Difference] = []
    heldout = {role: tuple(HELDOUT_POOL[role]) for role in (Role.PURSUER, Role.EVADER)}
    for method, method_runs in runs.items():
        generations = sorted({run.generations for run in method_runs})
        if len(generations) != 1:
            raise ConfigError(f"{method}: its runs have different generation counts {generations}")
        count = generations[0]
        for role in (Role.PURSUER, Role.EVADER):
            for g in range(1, count + 1):
                metric = _generation_metric(role, g)
                item = collect.add(method, metric, "i", method_runs,
                                   lambda run, role=role, g=g: _generation_cells(run, role, [g]), role, g)
                if item is not None:
                    by_key[method, metric] = item
            if count >= 1:
                metric = _generation_metric(role, None)
                item = collect.add(method, metric, "i", method_runs,
                                   lambda run, role=role: _generation_cells(
                                       run, role, range(1, run.generations + 1)), role)
                if item is not None:
                    by_key[method, metric] = item
                    differences.append(difference(item, 0.5))
            exploit_keys = _exploit_keys(method_runs, role)
            for generation, kind, frames in exploit_keys:
                metric = _exploit_metric(role, generation, kind, frames)
                item = collect.add(method, metric, "i", method_runs,
                                   lambda run, a=(role, generation, kind, frames): _exploit_cells(run, *a),
                                   role, generation)
                if item is not None:
                    by_key[method, metric] = item
            for frames in sorted({key[2] for key in exploit_keys}):
                cached = [key for key in exploit_keys if key[2] == frames]
                if len(cached) >= 2:
                    first, last = cached[0], cached[-1]
                    a = by_key.get((method, _exploit_metric(role, *last)))
                    b = by_key.get((method, _exploit_metric(role, *first)))
                    if a is not None and b is not None:
                        differences.append(dataclasses.replace(
                            difference(a, b, paired=True, metric=f"{_PREFIX[role]} exploited: gen {last[0]} "
                                       f"{last[1]} - gen {first[0]} {first[1]} ({a.metric.split('(')[-1]}"),
                            first=f"{method} gen {last[0]}", second=f"{method} gen {first[0]}"))
        for role in (Role.PURSUER, Role.EVADER):
            names = heldout[role]
            for name in (("apf",) if role is Role.PURSUER else ()) + names:
                metric = f"{_PREFIX[role]} vs {'APF' if name == 'apf' else name}"
                item = collect.add(method, metric, "ii", method_runs,
                                   lambda run, role=role, name=name: _opponent_cells(run, role, [name]), role)
                if item is not None:
                    by_key[method, metric] = item
            metric = f"{_PREFIX[role]} vs held-out"
            item = collect.add(method, metric, "ii", method_runs,
                               lambda run, role=role, names=names: _opponent_cells(run, role, names), role)
            if item is not None:
                by_key[method, metric] = item
            agent_pools = {"APF": ("apf",)} if role is Role.PURSUER else {}
            agent_pools["held-out"] = names
            for label, opponents in agent_pools.items():
                metric = f"{_PREFIX[role]} agent vs {label}"
                item = collect.add(method, metric, "ii", method_runs,
                                   lambda run, role=role, o=opponents: _agent_cells(run, role, o), role)
                if item is not None:
                    by_key[method, metric] = item
        if cross is not None:
            for metric in ("P vs learned", "E vs learned", "balanced"):
                item = collect.add(method, metric, "ii", method_runs,
                                   lambda run, metric=metric: _cross_cells(cross, run, metric))
                if item is not None:
                    by_key[method, metric] = item
        for role in (Role.PURSUER, Role.EVADER):
            metric = f"{_PREFIX[role]} distinct held-out profiles"
            item = collect.add(method, metric, "iii", method_runs,
                               lambda run, role=role: _profile_cells(run, role, heldout[role]), role)
            if item is not None:
                by_key[method, metric] = item
    notes = collect.notes()
    if cross is None:
        notes.append("no cross-method evaluation (skyduel compare): P/E vs learned not measured")
    else:
        notes.extend(cross.notes)
    for (method, metric), item in list(by_key.items()):
        per_generation = "new vs earlier" in metric and not metric.endswith(", mean")
        if method == reference or per_generation or (item.claim == "ii" and metric not in UNSEEN_HEADLINES):
            continue
        base = by_key.get((reference, metric))
        if base is not None:
            differences.append(difference(base, item))
    claims_order = {"i": 0, "ii": 1, "iii": 2}
    metric_order: dict[str, int] = {}
    for _, metric in by_key:
        metric_order.setdefault(metric, len(metric_order))
    differences.sort(key=lambda d: (claims_order.get(d.claim, 3), metric_order.get(d.metric, len(by_key))))
    return Claims(estimates_frame(collect.estimates), tuple(differences), tuple(notes), methods,
                  {m: tuple(sorted(run.seed for run in r)) for m, r in runs.items()}, level)


def _exploit_keys(runs: Sequence[RunData], role: Role) -> list[tuple[int, str, int]]:
    """(generation, kind, frames) of the exploits cached for ``role`` in every one of ``runs``, by
    generation (a member before the agent of the same generation)."""
    sets = []
    for run in runs:
        frame = run.exploits
        if frame.empty:
            return []
        rows = frame[frame["role"] == role.value]
        sets.append({(int(g), str(k), int(f)) for g, k, f in zip(rows["generation"], rows["kind"],
                                                                  rows["frames"], strict=True)})
    common = set.intersection(*sets) if sets else set()
    return sorted(common, key=lambda key: (key[2], key[0], key[1] != "member"))

