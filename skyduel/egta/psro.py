"""The PSRO loop (OpenSpiel psro_v2's shape): evaluate, solve, train best responses, grow; resumable.

``PSRO`` talks to its game through ``PSROGame`` (measure matchups into an ``EmpiricalGame``), to one
``Oracle`` per role, to a registered meta-solver, to a ``PopulationStore`` (members and mixtures) and to a
``Journal`` (completed steps). The same loop runs a matrix game, an OpenSpiel game and the quadrotor
population run (``skyduel.runner``), whose AMSPBH / AMSPB / AMSDRL methods are configurations of it:

- ``opponents``: ``POPULATION`` trains both roles of generation k against the populations after k-1
  (jobs of one batch, parallel where the executor or oracle allows); ``LATEST_SEQUENTIAL`` (AMSDRL) trains
  the row role against the newest opponent, then the column role against that new member.
- ``pretrain``: the first generation trains against the initial (handcrafted) opponents uniformly.
- ``evaluation``: ``"full"`` measures every matchup each iteration (psro_v2); ``"needed"`` measures only
  what the meta-solver reads (the newest member's row for Hedge, uniform and latest: the paper's cost).
- ``anchor_weight``: a floor on the total probability of the initial opponents (the handcrafted anchors)
  in every later training mixture (``skyduel.egta.anchors``); 0 keeps the meta-solver's mixture as it is
  (the paper).

Every step has a stable id (``gen03/pursuer/mixture``, ``gen03/pursuer/train``) and is recorded in the
journal only after its results are in the store, so a loop killed at any moment resumes at its first
unrecorded step with the same seeds (``step_seed``).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from skyduel.egta.anchors import anchor_weights, with_anchor_floor
from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.executor import Executor, LocalExecutor
from skyduel.egta.members import EmpiricalGameError, Member
from skyduel.egta.oracle import (
    BatchOracle,
    BestResponseRequest,
    Journal,
    MemoryJournal,
    MemoryStore,
    OpponentMode,
    Oracle,
    PopulationStore,
    step_seed,
)
from skyduel.egta.subgame import SubGame, reads_newest_row
from skyduel.meta_solvers import MetaSolver, check_probabilities, nash_conv

__all__ = ["PSRO", "BatchOracle", "OpponentMode", "Oracle", "PSROGame", "PSROIteration", "PairsGame",
           "step_seed"]

EVALUATION_MODES = ("full", "needed")


@runtime_checkable
class PSROGame(Protocol):
    """A two-player game the PSRO loop can measure.

    ``evaluate`` fills every matchup of ``empirical`` without episodes. A game may also offer
    ``evaluate_pairs(empirical, pairs, seed)`` to measure only the given (row member, column member)
    pairs; the loop uses it in ``"needed"`` evaluation mode.
    """

    @property
    def roles(self) -> tuple[str, str]:
        """The two roles, row role first."""
        ...

    def new_empirical_game(self) -> EmpiricalGame:
        """Return an empty empirical game with this game's roles and outcome scheme."""
        ...

    def evaluate(self, empirical: EmpiricalGame, policies: Mapping[str, Any], executor: Executor) -> None:
        """Measure every entry of ``empirical`` that has no episodes yet; ``policies`` maps name -> member."""
        ...


@runtime_checkable
class PairsGame(PSROGame, Protocol):
    """A ``PSROGame`` that also measures given pairs only (used in ``"needed"`` evaluation mode)."""

    def evaluate_pairs(self, empirical: EmpiricalGame, pairs: Sequence[tuple[Any, Any]], seed: int) -> None:
        """Measure the (row member, column member) ``pairs`` into ``empirical``."""
        ...


@dataclasses.dataclass(frozen=True)
class PSROIteration:
    """What one PSRO iteration did."""

    generation: int  # generation of the members it added
    mixtures: dict[str, np.ndarray]  # role -> probabilities over the opponents it trained against
    added: dict[str, str]  # role -> name of the new member
    empirical_nash_conv: float  # NashConv of the meta-strategy profile (NaN: not measured)


def _role_name(role: Any) -> str:
    """A role as a plain string (``Role`` enums included)."""
    return str(getattr(role, "value", role))


class PSRO:
    """Policy-Space Response Oracles: one oracle per role, a meta-solver, a store and a journal."""

    def __init__(self, game: PSROGame, oracles: Mapping[str, Oracle], meta_solver: MetaSolver,
                 initial_policies: Mapping[str, Sequence[Any]] | None = None, *, method: str = "psro",
                 executor: Executor | None = None, empirical: EmpiricalGame | None = None,
                 initial_kind: str = "learned", opponents: OpponentMode = OpponentMode.POPULATION,
                 pretrain: bool = False, evaluation: str = "full",
                 budgets: Callable[[str, int], int | None] | None = None, seed: int = 0,
                 store: PopulationStore | None = None, journal: Journal | None = None,
                 first_generation: int | None = None,
                 anchor_weight: float | Mapping[str, float] = 0.0) -> None:
        """Bind the parts; ``initial_policies`` seed a ``MemoryStore`` when no ``store`` is given.

        ``anchor_weight`` (one value or one per role) is the least total probability the initial opponents
        keep in a mixture a role trains against after the first generation.

        The first trained generation is 0 with ``pretrain`` (the initial members are opponents only) and
        1 otherwise (the initial members are generation 0), unless ``first_generation`` says otherwise.
        """
        self.game = game
        self.roles = tuple(_role_name(role) for role in game.roles)
        if evaluation not in EVALUATION_MODES:
            raise EmpiricalGameError(f"evaluation must be one of {', '.join(EVALUATION_MODES)}, "
                                     f"got {evaluation!r}")
        if store is None:
            if initial_policies is None:
                raise EmpiricalGameError("PSRO needs initial policies or a store")
            missing = [role for role in self.roles if role not in initial_policies]
            if missing:
                raise EmpiricalGameError(f"PSRO needs initial policies for every role; missing for "
                                         f"{', '.join(missing)}")
            store = MemoryStore({role: initial_policies[role] for role in self.roles})
        missing = [role for role in self.roles if role not in oracles]
        if missing:
            raise EmpiricalGameError(f"PSRO needs an oracle for every role; missing for {', '.join(missing)}")
        self.oracles = {role: oracles[role] for role in self.roles}
        self.meta_solver = meta_solver
        self.method = method
        self.executor = executor if executor is not None else LocalExecutor()
        self.store = store
        self.journal = journal if journal is not None else MemoryJournal()
        self.opponent_mode = OpponentMode(opponents)
        self.pretrain = pretrain
        self.evaluation = evaluation
        self.budgets = budgets
        self.seed = int(seed)
        self.initial_kind = initial_kind
        self.anchor_weight = anchor_weights(anchor_weight, self.roles)
        self.first_generation = (0 if pretrain else 1) if first_generation is None else first_generation
        self.empirical = empirical if empirical is not None else game.new_empirical_game()
        self.history: list[PSROIteration] = []
        self._mixture_cache: tuple[int, dict[str, np.ndarray]] | None = None
        self._synced: set[tuple[str, int]] = set()
        for role in self.roles:
            if not self.store.population(role, self.first_generation - 1):
                raise EmpiricalGameError(f"the initial {role} population is empty")
        self._sync_members(10**9)
        self.generation = self._last_trained()

    # ----- populations ---------------------------------------------------------------------------

    def _sync_members(self, generation: int) -> None:
        """Add the store's members up to ``generation`` that the empirical game does not hold yet."""
        initial = self.first_generation - 1
        for role in self.roles:
            entries = [(0, member, None) for member in self.store.population(role, initial)]
            number = self.first_generation
            while number <= generation and (member := self.store.produced(role, number)) is not None:
                entries.append((max(number, 0), member, "learned"))
                number += 1
            for index, (produced, member, kind) in enumerate(entries):
                if (role, index) in self._synced:
                    continue
                name = getattr(member, "name", None)
                if not isinstance(name, str) or not name:
                    raise EmpiricalGameError(f"a {role} policy needs a non-empty string 'name', "
                                             f"got {member!r}")
                if kind is None:
                    kind = getattr(member, "kind", None)
                    kind = kind if kind in ("learned", "handcrafted") else self.initial_kind
                self.empirical.add_member(Member(name=name, role=role, generation=produced,
                                                 method=self.method if kind == "learned" else "", kind=kind))
                self._synced.add((role, index))

    def _last_trained(self) -> int:
        """The newest generation whose members are all in the store (``first_generation - 1``: none)."""
        generation = self.first_generation - 1
        while all(self.store.produced(role, generation + 1) is not None for role in self.roles):
            generation += 1
        return generation

    def population(self, role: str, generation: int | None = None) -> list[Any]:
        """``role``'s members after ``generation`` (default: all so far), in population order."""
        return self.store.population(role, self.generation if generation is None else generation)

    @property
    def policies(self) -> dict[str, Any]:
        """Every member of both populations by name."""
        return {member.name: member for role in self.roles for member in self.store.population(role, 10**9)}

    def opponents(self, generation: int, role: str) -> list[Any]:
        """The opponents ``role``'s oracle trains against at ``generation``."""
        other = self.empirical.other(role)
        if generation == self.first_generation or self.opponent_mode is OpponentMode.POPULATION:
            return self.store.population(other, generation - 1)
        newest = generation if role == self.roles[1] else generation - 1  # column role meets the new row
        return [self.store.produced(other, newest)]

    # ----- evaluation and mixtures ----------------------------------------------------------------

    def update_empirical_game(self) -> None:
        """Evaluate every matchup that has no episodes yet."""
        self.game.evaluate(self.empirical, self.policies, self.executor)

    def _evaluate(self, pairs: list[tuple[Any, Any]], seed: int) -> None:
        """Measure ``pairs`` (row member, column member): only them when the game can, else all missing."""
        if self.evaluation == "needed" and isinstance(self.game, PairsGame):
            self.game.evaluate_pairs(self.empirical, pairs, seed)
        else:
            self.update_empirical_game()

    def _solve(self, generation: int, role: str, opponents: list[Any]) -> None:
        """Measure what the meta-solver reads and store the mixture ``role`` trains against."""
        step = f"gen{generation:02d}/{role}"
        count = len(opponents)
        if generation == self.first_generation and self.pretrain:
            self.store.set_mixture(generation, role, opponents, np.full(count, 1.0 / count),
                                   np.full(count, np.nan), np.zeros(count, dtype=np.int64))
            return
        trainees = self.store.population(role, generation - 1)
        if reads_newest_row(self.meta_solver):
            trainees = trainees[-1:]
        pairs = [(t, o) if role == self.roles[0] else (o, t) for t in trainees for o in opponents]
        self._evaluate(pairs, step_seed(self.seed, f"{step}/evaluate"))
        table = SubGame(self.empirical, role, [t.name for t in trainees], [o.name for o in opponents])
        probabilities = check_probabilities(self.meta_solver(table, role), count,
                                            f"{self.meta_solver.name} mixture for {role}")
        probabilities = np.clip(np.asarray(probabilities, dtype=np.float64), 0.0, None)
        probabilities /= probabilities.sum()
        initial = {member.name for member in self.store.population(self.empirical.other(role),
                                                                   self.first_generation - 1)}
        anchored = np.array([opponent.name in initial for opponent in opponents], dtype=bool)
        probabilities = with_anchor_floor(probabilities, anchored, self.anchor_weight[role])
        episodes = np.array([self.empirical.episodes_of(*((trainees[-1].name, o.name) if role == self.roles[0]
                                                          else (o.name, trainees[-1].name)))
                             for o in opponents], dtype=np.int64)
        self.store.set_mixture(generation, role, opponents, probabilities, table.win_rate_array(role)[-1],
                               episodes)

    def update_meta_strategies(self) -> dict[str, np.ndarray]:
        """Return, per role, the meta-solver's probabilities over the whole opposite population."""
        if self._mixture_cache is not None and self._mixture_cache[0] == self.empirical.revision:
            return dict(self._mixture_cache[1])
        mixtures = {}
        for role in self.roles:
            other = self.empirical.other(role)
            mixtures[role] = check_probabilities(self.meta_solver(self.empirical, role),
                                                 self.empirical.population_size(other),
                                                 f"{self.meta_solver.name} mixture for {role}")
        self._mixture_cache = (self.empirical.revision, dict(mixtures))
        return mixtures

    def meta_strategy_profile(self, mixtures: Mapping[str, np.ndarray] | None = None,
                              ) -> dict[str, np.ndarray]:
        """Return each population's own mixture (what the other role trains against)."""
        mixtures = self.update_meta_strategies() if mixtures is None else mixtures
        return {role: np.asarray(mixtures[self.empirical.other(role)]) for role in self.roles}

    def empirical_nash_conv(self, mixtures: Mapping[str, np.ndarray] | None = None) -> float:
        """Return NashConv of the meta-strategy profile inside the (zero-sum) empirical game."""
        profile = self.meta_strategy_profile(mixtures)
        row, col = self.roles
        return nash_conv(self.empirical.payoff_array(row), profile[row], profile[col])

    # ----- training --------------------------------------------------------------------------------

    def _request(self, generation: int, role: str) -> BestResponseRequest | None:
        """The oracle call of ``role`` at ``generation`` (None: its member is already in the store)."""
        if self.store.produced(role, generation) is not None:
            return None  # installed before a kill, not yet recorded
        opponents = self.opponents(generation, role)
        stored = self.store.mixture(generation, role)
        if stored is None or list(stored[0]) != [member.name for member in opponents]:
            raise EmpiricalGameError(f"gen{generation:02d}/{role}/train: the stored mixture does not match "
                                     "the opponents")
        budget = self.budgets(role, generation) if self.budgets is not None else None
        warm_start = self.store.produced(role, generation - 1) if generation > self.first_generation else None
        return BestResponseRequest(role, tuple(opponents), np.asarray(stored[1], dtype=np.float64), budget,
                                   warm_start, step_seed(self.seed, f"gen{generation:02d}/{role}/train"),
                                   self.store.folder(role, generation), generation)

    def _respond(self, requests: list[BestResponseRequest]) -> list[Any]:
        """Run the oracle calls: in one ``best_responses`` call per oracle that batches, else as jobs."""
        results: list[Any] = [None] * len(requests)
        groups: dict[int, list[int]] = {}
        for index, request in enumerate(requests):
            groups.setdefault(id(self.oracles[request.role]), []).append(index)
        for indices in groups.values():
            oracle = self.oracles[requests[indices[0]].role]
            if isinstance(oracle, BatchOracle):  # a declared capability (skyduel.egta.oracle)
                answers = oracle.best_responses([requests[i] for i in indices])
            else:
                answers = self.executor.map(_oracle_job, [(oracle, requests[i]) for i in indices])
            for index, answer in zip(indices, answers, strict=True):
                results[index] = answer
        return results

    def _train(self, generation: int, roles: list[str]) -> dict[str, str]:
        """Train the unrecorded ``roles`` of ``generation`` together, install and record them."""
        steps = {role: f"gen{generation:02d}/{role}/train" for role in roles}
        todo = [role for role in roles if not self.journal.done(steps[role])]
        start = time.perf_counter()
        requests = [request for role in todo if (request := self._request(generation, role)) is not None]
        own: dict[str, float | None] = {}
        for request, result in zip(requests, self._respond(requests), strict=True):
            _, own[request.role] = self.store.install(request, result)
        self._sync_members(generation)
        elapsed = time.perf_counter() - start
        for role in todo:
            seconds = own.get(role)
            self.journal.complete(steps[role], elapsed if seconds is None else seconds)
        return {role: self.store.produced(role, generation).name for role in roles}

    # ----- the loop ----------------------------------------------------------------------------------

    def step(self, step: str, action: Callable[[], None]) -> None:
        """Run ``action`` unless ``step`` is recorded in the journal, then record it with its time (the
        steps a caller adds around the generations, such as a final evaluation, resume like the loop's)."""
        if self.journal.done(step):
            return
        start = time.perf_counter()
        action()
        self.journal.complete(step, time.perf_counter() - start)

    def generation_steps(self, generation: int) -> dict[str, str]:
        """Run (or finish) the steps of one generation; return role -> the new member's name."""
        parallel = self.opponent_mode is OpponentMode.POPULATION
        added: dict[str, str] = {}
        for role in self.roles:
            prefix = f"gen{generation:02d}/{role}"
            opponents = self.opponents(generation, role)
            self.step(f"{prefix}/mixture", lambda role=role, opponents=opponents:
                       self._solve(generation, role, opponents))
            if not parallel:
                added.update(self._train(generation, [role]))
        if parallel:
            added.update(self._train(generation, list(self.roles)))
        self.generation = generation
        return added

    def iteration(self) -> PSROIteration:
        """Run one PSRO iteration: evaluate, solve, train, grow (then, in ``full`` mode, evaluate again)."""
        generation = self.generation + 1
        conv = float("nan")
        if self.evaluation == "full":
            self.update_empirical_game()
            conv = self.empirical_nash_conv()
        added = self.generation_steps(generation)
        if self.evaluation == "full":
            self.update_empirical_game()
        mixtures = {role: stored[1] for role in self.roles
                    if (stored := self.store.mixture(generation, role)) is not None}
        record = PSROIteration(generation, mixtures, added, conv)
        self.history.append(record)
        return record

    def run(self, iterations: int, callback: Callable[[PSRO, PSROIteration], None] | None = None,
            ) -> list[PSROIteration]:
        """Run ``iterations`` more iterations, calling ``callback(psro, record)`` after each."""
        if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 0:
            raise EmpiricalGameError(f"iterations must be a non-negative integer, got {iterations!r}")
        records = []
        for _ in range(iterations):
            record = self.iteration()
            records.append(record)
            if callback is not None:
                callback(self, record)
        return records

    def run_until(self, generation: int) -> None:
        """Run (or resume) every step up to and including ``generation``."""
        for number in range(self.first_generation, generation + 1):
            self.generation_steps(number)


def _oracle_job(job: tuple[Oracle, BestResponseRequest]) -> Any:
    """Run one oracle call (module-level so process executors can pickle it)."""
    oracle, request = job
    return request.call(oracle)
