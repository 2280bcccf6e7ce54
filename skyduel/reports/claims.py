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

Each metric's cells are built from the runs in ``skyduel.reports.claims_cells``; the statistics over
seeds (a hierarchical bootstrap over seeds, then games; differences with verdicts and the seeds that would
resolve them) are ``skyduel.reports.claims_statistics``, whose public names this module re-exports.

``RESULTS.md`` is rendered from a ``Claims`` by ``skyduel.reports.claims_markdown`` (``claims_markdown``,
re-exported here).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from skyduel.errors import ConfigError
from skyduel.oracles.heldout import HELDOUT_POOL
from skyduel.policy import Role
from skyduel.reports.claims_cells import (
    _PREFIX,
    CrossEvaluation,
    RunData,
    _agent_cells,
    _Collector,
    _cross_cells,
    _exploit_cells,
    _generation_cells,
    _opponent_cells,
    _profile_cells,
)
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


def _exploit_metric(role: Role, generation: int, kind: str, frames: int, seeds: str = "") -> str:
    """``P exploited, gen 2 agent (4M frames)``: the exploiters' win rate against that target; ``seeds``
    (``", seeds 2, 3, 4"``) when only some of the method's runs have the exploits cached."""
    budget = f"{frames / 1e6:g}M" if frames >= 1_000_000 else f"{frames:d}"
    return f"{_PREFIX[role]} exploited, gen {generation} {kind} ({budget} frames{seeds})"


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
    for method, method_runs in runs.items():
        generations = sorted({run.generations for run in method_runs})
        if len(generations) != 1:
            raise ConfigError(f"{method}: its runs have different generation counts {generations}")
        for role in (Role.PURSUER, Role.EVADER):
            differences += _generation_claims(collect, by_key, method, method_runs, role, generations[0])
        for role in (Role.PURSUER, Role.EVADER):
            _unseen_claims(collect, by_key, method, method_runs, role)
        if cross is not None:
            for metric in ("P vs learned", "E vs learned", "balanced"):
                _add(collect, by_key, method, metric, "ii", method_runs,
                     lambda run, metric=metric: _cross_cells(cross, run, metric))
        for role in (Role.PURSUER, Role.EVADER):
            _add(collect, by_key, method, f"{_PREFIX[role]} distinct held-out profiles", "iii", method_runs,
                 lambda run, role=role: _profile_cells(run, role, HELDOUT_POOL[role]), role)
    notes = collect.notes()
    if cross is None:
        notes.append("no cross-method evaluation (skyduel compare): P/E vs learned not measured")
    else:
        notes.extend(cross.notes)
    differences += _reference_differences(by_key, reference)
    claims_order = {"i": 0, "ii": 1, "iii": 2}
    metric_order: dict[str, int] = {}
    for _, metric in by_key:
        metric_order.setdefault(metric, len(metric_order))
    differences.sort(key=lambda d: (claims_order.get(d.claim, 3), metric_order.get(d.metric, len(by_key))))
    return Claims(estimates_frame(collect.estimates), tuple(differences), tuple(notes), methods,
                  {m: tuple(sorted(run.seed for run in r)) for m, r in runs.items()}, level)


def _add(collect: _Collector, by_key: dict[tuple[str, str], SeedEstimate], method: str, metric: str,
         claim: str, runs: Sequence[RunData], cells: Any, *context: Any) -> SeedEstimate | None:
    """``collect.add`` that also files the estimate under (method, metric); returns it (None: no cells)."""
    item = collect.add(method, metric, claim, runs, cells, *context)
    if item is not None:
        by_key[method, metric] = item
    return item


def _generation_claims(collect: _Collector, by_key: dict[tuple[str, str], SeedEstimate], method: str,
                       runs: Sequence[RunData], role: Role, count: int) -> list[Difference]:
    """Claim (i) for one method and role: each generation's new member against the earlier ones, their
    mean against 0.5, the cached exploits and, per budget, the last cached exploit minus the first."""
    differences = []
    for g in range(1, count + 1):
        _add(collect, by_key, method, _generation_metric(role, g), "i", runs,
             lambda run, g=g: _generation_cells(run, role, [g]), role, g)
    if count >= 1:
        item = _add(collect, by_key, method, _generation_metric(role, None), "i", runs,
                    lambda run: _generation_cells(run, role, range(1, run.generations + 1)), role)
        if item is not None:
            differences.append(difference(item, 0.5))
    exploit_runs = _exploit_runs(runs, role)
    exploit_keys = _exploit_keys(exploit_runs, role)
    seeds = "" if len(exploit_runs) == len(runs) else \
        f", seeds {', '.join(str(run.seed) for run in exploit_runs)}"
    for generation, kind, frames in exploit_keys:
        metric = _exploit_metric(role, generation, kind, frames, seeds)
        _add(collect, by_key, method, metric, "i", exploit_runs,
             lambda run, a=(role, generation, kind, frames): _exploit_cells(run, *a), role, generation)
    for frames in sorted({key[2] for key in exploit_keys}):
        cached = [key for key in exploit_keys if key[2] == frames]
        if len(cached) < 2:
            continue
        first, last = cached[0], cached[-1]
        a = by_key.get((method, _exploit_metric(role, *last, seeds)))
        b = by_key.get((method, _exploit_metric(role, *first, seeds)))
        if a is not None and b is not None:
            differences.append(dataclasses.replace(
                difference(a, b, paired=True, metric=f"{_PREFIX[role]} exploited: gen {last[0]} "
                           f"{last[1]} - gen {first[0]} {first[1]} ({a.metric.split('(')[-1]}"),
                first=f"{method} gen {last[0]}", second=f"{method} gen {first[0]}"))
    return differences


def _unseen_claims(collect: _Collector, by_key: dict[tuple[str, str], SeedEstimate], method: str,
                   runs: Sequence[RunData], role: Role) -> None:
    """Claim (ii) for one method and role: the final member against APF (pursuers) and each held-out
    opponent, against the held-out pool, and the deployable agent against both."""
    names = tuple(HELDOUT_POOL[role])
    for name in (("apf",) if role is Role.PURSUER else ()) + names:
        _add(collect, by_key, method, f"{_PREFIX[role]} vs {'APF' if name == 'apf' else name}", "ii", runs,
             lambda run, name=name: _opponent_cells(run, role, [name]), role)
    _add(collect, by_key, method, f"{_PREFIX[role]} vs held-out", "ii", runs,
         lambda run: _opponent_cells(run, role, names), role)
    agent_pools = {"APF": ("apf",)} if role is Role.PURSUER else {}
    agent_pools["held-out"] = names
    for label, opponents in agent_pools.items():
        _add(collect, by_key, method, f"{_PREFIX[role]} agent vs {label}", "ii", runs,
             lambda run, o=opponents: _agent_cells(run, role, o), role)


def _reference_differences(by_key: Mapping[tuple[str, str], SeedEstimate],
                           reference: str) -> list[Difference]:
    """The reference method minus each other method, for every metric but the per-generation rows and the
    claim (ii) rows outside ``UNSEEN_HEADLINES``."""
    differences = []
    for (method, metric), item in by_key.items():
        per_generation = "new vs earlier" in metric and not metric.endswith(", mean")
        if method == reference or per_generation or (item.claim == "ii" and metric not in UNSEEN_HEADLINES):
            continue
        base = by_key.get((reference, metric))
        if base is not None:
            differences.append(difference(base, item))
    return differences


def _exploit_runs(runs: Sequence[RunData], role: Role) -> list[RunData]:
    """The runs whose cached exploits of ``role`` the claims read: all of them when every run caches every
    exploit any of them has; else, when at least two do, those (the generations' exploits compared on one
    set of seeds); else all of them (only the exploits every run caches are read)."""
    sets = [_cached_keys(run, role) for run in runs]
    every = set().union(*sets) if sets else set()
    complete = [run for run, keys in zip(runs, sets, strict=True) if keys == every]
    return complete if len(complete) >= 2 and every else list(runs)


def _cached_keys(run: RunData, role: Role) -> set[tuple[int, str, int]]:
    """(generation, kind, frames) of the exploits of ``role`` cached in ``run``."""
    frame = run.exploits
    if frame.empty:
        return set()
    rows = frame[frame["role"] == role.value]
    return {(int(g), str(k), int(f)) for g, k, f in zip(rows["generation"], rows["kind"], rows["frames"],
                                                         strict=True)}


def _exploit_keys(runs: Sequence[RunData], role: Role) -> list[tuple[int, str, int]]:
    """(generation, kind, frames) of the exploits cached for ``role`` in every one of ``runs``, by
    generation (a member before the agent of the same generation)."""
    sets = [_cached_keys(run, role) for run in runs]
    common = set.intersection(*sets) if sets else set()
    return sorted(common, key=lambda key: (key[2], key[0], key[1] != "member"))

