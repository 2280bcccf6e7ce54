"""What a two-role game and the empirical game share: matchup blocks, their generator, outcome schemes.

A ``Matchup`` is a block of episodes of one row-role member against one column-role member (for the
quadrotor game: a pursuer against an evader); ``first_episode`` says how many episodes of that pair are
already recorded. ``matchup_rng`` is the one seeding scheme of matchup play: every block draws all its
randomness (spawns, domain-randomization multipliers, the policies' per-episode randomness) from one
generator that is a pure function of ``(seed, row name, column name, first_episode)``, so counts do not
depend on how blocks are batched, chunked or spread over workers. An ``OutcomeScheme`` names the episode
outcomes a game counts and which of them are a win for each role; an entries frame (what a matchup player
returns and ``EmpiricalGame.record_frame`` reads) has the two names, ``episodes``, one count column per
outcome, ``payoff_sum``, ``payoff_sq_sum`` and ``STAT_PREFIX``-named sums of episode statistics.

The module imports nothing else of skyduel but the errors, so the game (``skyduel.game``) and the
game-agnostic empirical game (``skyduel.egta``) can both import it.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Mapping
from typing import Any

import numpy as np

from skyduel.errors import ConfigError

__all__ = ["STAT_PREFIX", "Matchup", "OutcomeScheme", "matchup_rng"]

STAT_PREFIX = "stat."
"""Entries-frame column prefix of a summed per-episode statistic (``stat.length``, ...)."""


@dataclasses.dataclass(frozen=True)
class Matchup:
    """``episodes`` more episodes of ``pursuer`` vs ``evader``; ``first_episode`` are already recorded.

    ``pursuer`` and ``evader`` are the row and column members (the names of the quadrotor game's roles).
    """

    pursuer: str
    evader: str
    episodes: int
    first_episode: int = 0


def matchup_rng(seed: int, matchup: Matchup) -> np.random.Generator:
    """Return the generator of one matchup block, a pure function of seed, names and ``first_episode``."""
    key = f"{matchup.pursuer}\0{matchup.evader}\0{matchup.first_episode}".encode()
    words = np.frombuffer(hashlib.sha256(key).digest()[:16], dtype=np.uint32).tolist()
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), *words])))


@dataclasses.dataclass(frozen=True)
class OutcomeScheme:
    """The episode outcomes a game counts and which of them are a win for each role."""

    outcomes: tuple[str, ...]  # outcome names, one count column each
    wins: tuple[tuple[str, tuple[str, ...]], ...]  # (role, outcomes that are a win for it)

    def __post_init__(self) -> None:
        """Check that win outcomes are known and no outcome is a win for both roles."""
        seen: set[str] = set()
        for role, outcomes in self.wins:
            unknown = set(outcomes) - set(self.outcomes)
            if unknown:
                raise ConfigError(f"win outcomes {sorted(unknown)} of {role} are not among "
                                  f"the outcomes {self.outcomes}")
            if seen & set(outcomes):
                raise ConfigError(f"outcomes {sorted(seen & set(outcomes))} are a win for both roles")
            seen |= set(outcomes)

    def wins_for(self, role: str) -> tuple[str, ...]:
        """Return the outcomes that count as a win for ``role`` (empty when the scheme has none)."""
        return dict(self.wins).get(str(role), ())

    def to_dict(self) -> dict[str, Any]:
        """Return the scheme as JSON-ready data."""
        return {"outcomes": list(self.outcomes), "wins": {role: list(out) for role, out in self.wins}}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> OutcomeScheme:
        """Build a scheme from ``to_dict`` data."""
        return cls(tuple(data["outcomes"]), tuple((role, tuple(out)) for role, out in data["wins"].items()))
