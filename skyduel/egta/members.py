"""Population members and the outcome scheme that turns episode outcomes into win rates and payoffs."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from skyduel.errors import SkyduelError

__all__ = ["KINDS", "PURSUIT_EVASION", "EmpiricalGameError", "Member", "OutcomeScheme"]

KINDS = ("learned", "handcrafted")


class EmpiricalGameError(SkyduelError, ValueError):
    """An empirical game was used wrongly: a duplicate member, an unknown name, inconsistent tables."""


@dataclasses.dataclass(frozen=True)
class Member:
    """One policy in a population, with where it came from."""

    name: str  # unique across both populations
    role: str  # one of the game's roles
    generation: int = 0  # PSRO generation that produced it (0: seed / handcrafted)
    method: str = ""  # training method or meta-solver that produced it, e.g. "amspbh"
    seed: int | None = None  # training seed
    kind: str = "learned"  # "learned" or "handcrafted"
    checkpoint: str | None = None  # where its weights live, relative to the run directory if possible

    def __post_init__(self) -> None:
        """Validate the name, generation and kind."""
        if not isinstance(self.name, str) or not self.name.strip():
            raise EmpiricalGameError(f"a member needs a non-empty string name, got {self.name!r}")
        if isinstance(self.generation, bool) or not isinstance(self.generation, int) or self.generation < 0:
            raise EmpiricalGameError(f"member {self.name!r}: generation must be an integer >= 0, "
                                     f"got {self.generation!r}")
        if self.kind not in KINDS:
            raise EmpiricalGameError(f"member {self.name!r}: kind must be one of {', '.join(KINDS)}, "
                                     f"got {self.kind!r}")
        object.__setattr__(self, "role", str(self.role))

    def to_dict(self) -> dict[str, Any]:
        """Return the member as JSON-ready data."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Member:
        """Build a member from ``to_dict`` data."""
        return cls(**dict(data))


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
                raise EmpiricalGameError(f"win outcomes {sorted(unknown)} of {role} are not among "
                                         f"the outcomes {self.outcomes}")
            if seen & set(outcomes):
                raise EmpiricalGameError(f"outcomes {sorted(seen & set(outcomes))} are a win for both roles")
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


# The paper: pursuer wins by capture or evader out-of-bounds; evader by escape or pursuer out-of-bounds.
PURSUIT_EVASION = OutcomeScheme(
    outcomes=("capture", "escape", "pursuer_oob", "evader_oob"),
    wins=(("pursuer", ("capture", "evader_oob")), ("evader", ("escape", "pursuer_oob"))),
)
