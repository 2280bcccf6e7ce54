"""A generic PSRO loop (OpenSpiel psro_v2's shape): evaluate, solve, train best responses, grow.

``PSRO`` talks to its game through ``PSROGame`` (measure the missing entries of an ``EmpiricalGame``) and
to one ``Oracle`` per role (return a best response to a mixture of opponents), so the same loop runs a
matrix game, an OpenSpiel game and the quadrotor game. Both roles' oracles train against the populations
of the previous generation (the paper's rule: neither sees a same-generation opponent).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.executor import Executor, LocalExecutor
from skyduel.egta.members import EmpiricalGameError, Member
from skyduel.meta_solvers import MetaSolver, check_probabilities, nash_conv

__all__ = ["PSRO", "Oracle", "PSROGame", "PSROIteration"]


@runtime_checkable
class Oracle(Protocol):
    """Returns a new policy for ``role`` that (approximately) best responds to the opponent mixture."""

    def best_response(self, role: str, opponents: Sequence[Any], probabilities: np.ndarray, *,
                      generation: int, previous: Any | None = None) -> Any:
        """Return a policy with a unique ``name``; ``previous`` is ``role``'s newest policy (warm start)."""
        ...


@runtime_checkable
class PSROGame(Protocol):
    """A two-player game the PSRO loop can measure."""

    @property
    def roles(self) -> tuple[str, str]:
        """The two roles, row role first."""
        ...

    def new_empirical_game(self) -> EmpiricalGame:
        """Return an empty empirical game with this game's roles and outcome scheme."""
        ...

    def evaluate(self, empirical: EmpiricalGame, policies: Mapping[str, Any], executor: Executor) -> None:
        """Measure every entry of ``empirical`` that has no episodes yet; ``policies`` maps name -> policy."""
        ...


@dataclasses.dataclass(frozen=True)
class PSROIteration:
    """What one PSRO iteration did."""

    generation: int  # generation of the members it added
    mixtures: dict[str, np.ndarray]  # role -> probabilities over the opposite population it trained against
    added: dict[str, str]  # role -> name of the new member
    empirical_nash_conv: float  # NashConv of the meta-strategy profile inside the empirical game


def _oracle_job(job: tuple[Oracle, str, list[Any], np.ndarray, int, Any]) -> Any:
    """Run one oracle call (module-level so process executors can pickle it)."""
    oracle, role, opponents, probabilities, generation, previous = job
    return oracle.best_response(role, opponents, probabilities, generation=generation, previous=previous)


class PSRO:
    """Policy-Space Response Oracles over a ``PSROGame`` with one oracle per role and a meta-solver."""

    def __init__(self, game: PSROGame, oracles: Mapping[str, Oracle], meta_solver: MetaSolver,
                 initial_policies: Mapping[str, Sequence[Any]], *, method: str = "psro",
                 executor: Executor | None = None, empirical: EmpiricalGame | None = None,
                 initial_kind: str = "learned") -> None:
        """Seed each role's population with ``initial_policies`` (generation 0) and evaluate nothing yet."""
        self.game = game
        self.roles = tuple(str(role) for role in game.roles)
        missing = [role for role in self.roles if role not in oracles or role not in initial_policies]
        if missing:
            raise EmpiricalGameError(f"PSRO needs an oracle and initial policies for every role; "
                                     f"missing for {', '.join(missing)}")
        self.oracles = {role: oracles[role] for role in self.roles}
        self.meta_solver = meta_solver
        self.method = method
        self.executor = executor if executor is not None else LocalExecutor()
        self.empirical = empirical if empirical is not None else game.new_empirical_game()
        self.policies: dict[str, Any] = {}
        self.history: list[PSROIteration] = []
        self._mixture_cache: tuple[int, dict[str, np.ndarray]] | None = None
        self.generation = 0
        for role in self.roles:
            if not initial_policies[role]:
                raise EmpiricalGameError(f"the initial {role} population is empty")
            for policy in initial_policies[role]:
                self._add(role, policy, generation=0, kind=initial_kind)

    def _add(self, role: str, policy: Any, *, generation: int, kind: str = "learned") -> str:
        """Add ``policy`` to ``role``'s population under its name."""
        name = getattr(policy, "name", None)
        if not isinstance(name, str) or not name:
            raise EmpiricalGameError(f"a {role} policy needs a non-empty string 'name', got {policy!r}")
        self.empirical.add_member(Member(name=name, role=role, generation=generation, method=self.method,
                                         kind=kind))
        self.policies[name] = policy
        return name

    def population(self, role: str) -> list[Any]:
        """Return ``role``'s policies in population order."""
        return [self.policies[name] for name in self.empirical.names(role)]

    def update_empirical_game(self) -> None:
        """Evaluate every matchup that has no episodes yet."""
        self.game.evaluate(self.empirical, self.policies, self.executor)

    def update_meta_strategies(self) -> dict[str, np.ndarray]:
        """Return, per role, the probabilities over the opposite population its oracle trains against."""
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

    def update_agents(self, mixtures: Mapping[str, np.ndarray]) -> dict[str, str]:
        """Train one best response per role against the previous populations and add them."""
        generation = self.generation + 1
        jobs = []
        for role in self.roles:
            opponents = self.population(self.empirical.other(role))
            previous = self.policies[self.empirical.latest(role).name]
            probabilities = np.asarray(mixtures[role])
            jobs.append((self.oracles[role], role, opponents, probabilities, generation, previous))
        responses = self.executor.map(_oracle_job, jobs)
        added = {role: self._add(role, policy, generation=generation)
                 for role, policy in zip(self.roles, responses, strict=True)}
        self.generation = generation
        return added

    def iteration(self) -> PSROIteration:
        """Run one PSRO iteration: evaluate, solve, train, grow (then evaluate the new entries)."""
        self.update_empirical_game()
        mixtures = self.update_meta_strategies()
        empirical_conv = self.empirical_nash_conv(mixtures)
        added = self.update_agents(mixtures)
        self.update_empirical_game()
        record = PSROIteration(self.generation, dict(mixtures), added, empirical_conv)
        self.history.append(record)
        return record

    def run(self, iterations: int, callback: Callable[[PSRO, PSROIteration], None] | None = None,
            ) -> list[PSROIteration]:
        """Run ``iterations`` iterations, calling ``callback(psro, record)`` after each."""
        if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 0:
            raise EmpiricalGameError(f"iterations must be a non-negative integer, got {iterations!r}")
        records = []
        for _ in range(iterations):
            record = self.iteration()
            records.append(record)
            if callback is not None:
                callback(self, record)
        return records
