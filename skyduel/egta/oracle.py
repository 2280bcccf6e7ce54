"""What the PSRO loop asks of its oracles and of where it keeps its state.

- ``Oracle``: ``best_response(role, opponents, mixture, *, budget, warm_start, seed, folder, generation)``
  returns a new member of ``role`` that (approximately) best responds to the opponents played with the
  ``mixture`` probabilities. A PPO learner trains, an imitation learner clones, a frozen oracle returns
  its fixed policy, an exact oracle computes the best pure strategy. An oracle that can train several
  requests at once (in parallel workers) also offers ``best_responses(requests)``.
- ``Journal``: the steps a loop has completed (``gen03/pursuer/train``), so a killed loop resumes at the
  first unrecorded step. ``MemoryJournal`` keeps them in memory; the population runner's one is
  ``progress.json``.
- ``PopulationStore``: the populations, the members each generation's oracles produced and the mixtures
  they trained against. ``MemoryStore`` keeps policies in memory (matrix games, OpenSpiel); the runner's
  store keeps member folders and ``mixtures.parquet`` in a run directory.
"""

from __future__ import annotations

import dataclasses
import enum
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["BatchOracle", "BestResponseRequest", "BestResponseResult", "Journal", "LoggingOracle",
           "MemoryJournal", "MemoryStore", "OpponentMode", "Oracle", "PopulationStore", "step_seed"]


class OpponentMode(str, enum.Enum):
    """Which opponents a role's oracle trains against at generation k."""

    POPULATION = "population"
    """Every member of the opposite population after generation k-1, both roles at once (the paper's
    asynchronous multi-stage order: neither role sees a same-generation opponent)."""
    LATEST_SEQUENTIAL = "latest_sequential"
    """AMSDRL: the row role against the newest opponent, then the column role against that new member."""


def step_seed(seed: int, step: str) -> int:
    """Seed of one named step of a loop: stable across processes, machines and resumes."""
    return int(np.random.SeedSequence([int(seed), zlib.crc32(step.encode("utf-8"))]).generate_state(1)[0])


@dataclasses.dataclass(frozen=True)
class BestResponseRequest:
    """The arguments of one ``Oracle.best_response`` call: the one request type from the PSRO loop through
    the runner's worlds and executors (``skyduel.runner.TrainRequest`` is this class) to the oracle."""

    role: str
    opponents: tuple[Any, ...]  # the opposite population's members it trains against
    mixture: np.ndarray  # one probability per opponent
    budget: int | None  # the oracle's own unit (PPO: environment frames); None: the oracle's default
    warm_start: Any | None  # ``role``'s newest member made by this loop, None before the first
    seed: int
    folder: Path | None  # where the new member is written (its name is ``folder.name``); None: in memory
    generation: int = 0
    oracle: str | None = None
    """The registered oracle spec that answers it where a world builds oracles by name (``ppo``,
    ``imitation:frpn``, a plugin's); None: whatever oracle object the loop holds (the runner: ``ppo``)."""

    def __post_init__(self) -> None:
        """Hold the opponents as a tuple and the mixture as float64 probabilities."""
        object.__setattr__(self, "opponents", tuple(self.opponents))
        object.__setattr__(self, "mixture", np.asarray(self.mixture, dtype=np.float64))

    @property
    def probabilities(self) -> np.ndarray:
        """``mixture`` under the name ``TrainRequest`` gave it."""
        return self.mixture

    @property
    def frames(self) -> int | None:
        """``budget`` under the name ``TrainRequest`` gave it (environment frames in the runner)."""
        return self.budget

    def call(self, oracle: Oracle) -> Any:
        """Run this request on ``oracle``."""
        return oracle.best_response(self.role, list(self.opponents), self.mixture, budget=self.budget,
                                    warm_start=self.warm_start, seed=self.seed, folder=self.folder,
                                    generation=self.generation)


@dataclasses.dataclass(frozen=True)
class BestResponseResult:
    """What one request produced, as a loop's store installs it (an oracle may return the member alone)."""

    member: Any | None = None
    """The new member; None where the oracle wrote it into ``request.folder`` (the runner's worlds)."""
    log: Any | None = None
    """Its training log: a pandas ``DataFrame`` (or rows) with a ``frames`` column; None: no log."""
    seconds: float | None = None
    """Its own training seconds (None: unknown)."""


@runtime_checkable
class Oracle(Protocol):
    """Returns a new member of ``role`` that best responds to the opponents' mixture."""

    def best_response(self, role: str, opponents: Sequence[Any], mixture: np.ndarray, *,
                      budget: int | None = None, warm_start: Any | None = None, seed: int = 0,
                      folder: Path | None = None, generation: int = 0) -> Any:
        """Return the new member (a policy with a unique ``name``, or what the loop's store installs)."""
        ...


@runtime_checkable
class BatchOracle(Oracle, Protocol):
    """An ``Oracle`` that also answers several requests at once (both roles of a generation, in workers)."""

    def best_responses(self, requests: Sequence[BestResponseRequest]) -> list[Any]:
        """Answer every request, in order (what ``best_response`` would return for each)."""
        ...


@runtime_checkable
class LoggingOracle(Protocol):
    """An oracle that keeps the rows of its last training (each with a ``frames`` column) in ``log``."""

    log: list[dict[str, Any]]


@runtime_checkable
class Journal(Protocol):
    """The completed steps of a loop."""

    def done(self, step: str) -> bool:
        """True when ``step`` has completed."""
        ...

    def complete(self, step: str, seconds: float) -> None:
        """Record ``step`` as completed after ``seconds`` of work."""
        ...


class MemoryJournal:
    """A ``Journal`` in memory (a loop that is not resumed)."""

    def __init__(self) -> None:
        """Start with no completed step."""
        self.times: dict[str, float] = {}

    def done(self, step: str) -> bool:
        """True when ``step`` has completed."""
        return step in self.times

    def complete(self, step: str, seconds: float) -> None:
        """Record ``step``."""
        self.times.setdefault(step, float(seconds))


@runtime_checkable
class PopulationStore(Protocol):
    """Where a loop keeps its populations and the mixtures its oracles trained against."""

    def population(self, role: str, generation: int) -> list[Any]:
        """``role``'s members after ``generation`` (initial members first, then by generation)."""
        ...

    def produced(self, role: str, generation: int) -> Any | None:
        """The member ``role``'s oracle produced at ``generation`` (None while it has not been installed)."""
        ...

    def folder(self, role: str, generation: int) -> Path | None:
        """An empty folder for the oracle of ``role`` at ``generation`` (None: members live in memory)."""
        ...

    def install(self, request: BestResponseRequest, result: Any) -> tuple[Any, float | None]:
        """Add what the oracle returned (a ``BestResponseResult`` or the member); return the member and its
        own training seconds (None: unknown)."""
        ...

    def set_mixture(self, generation: int, role: str, opponents: Sequence[Any], probabilities: np.ndarray,
                    win_rates: np.ndarray, episodes: np.ndarray) -> None:
        """Keep the mixture ``role`` trains against at ``generation``."""
        ...

    def mixture(self, generation: int, role: str) -> tuple[list[str], np.ndarray] | None:
        """The stored mixture (opponent names, probabilities), None when not stored."""
        ...


class MemoryStore:
    """A ``PopulationStore`` whose members are the policies the oracles return, kept in memory."""

    def __init__(self, initial: dict[str, Sequence[Any]]) -> None:
        """Start each role's population with its ``initial`` members."""
        self.initial = {role: list(members) for role, members in initial.items()}
        self.members: dict[tuple[str, int], Any] = {}
        self.mixtures: dict[tuple[int, str], tuple[list[str], np.ndarray]] = {}

    def population(self, role: str, generation: int) -> list[Any]:
        """Initial members, then those produced up to ``generation``."""
        produced = sorted((g, m) for (r, g), m in self.members.items() if r == role and g <= generation)
        return [*self.initial[role], *(member for _, member in produced)]

    def produced(self, role: str, generation: int) -> Any | None:
        """The member produced at ``generation``."""
        return self.members.get((role, generation))

    def folder(self, role: str, generation: int) -> Path | None:
        """Members live in memory."""
        return None

    def install(self, request: BestResponseRequest, result: Any) -> tuple[Any, float | None]:
        """Keep the returned policy (a ``BestResponseResult``'s member)."""
        if isinstance(result, BestResponseResult):
            self.members[(request.role, request.generation)] = result.member
            return result.member, result.seconds
        self.members[(request.role, request.generation)] = result
        return result, None

    def set_mixture(self, generation: int, role: str, opponents: Sequence[Any], probabilities: np.ndarray,
                    win_rates: np.ndarray, episodes: np.ndarray) -> None:
        """Keep the mixture."""
        self.mixtures[(generation, role)] = ([member.name for member in opponents],
                                             np.asarray(probabilities, dtype=np.float64))

    def mixture(self, generation: int, role: str) -> tuple[list[str], np.ndarray] | None:
        """The stored mixture."""
        return self.mixtures.get((generation, role))
