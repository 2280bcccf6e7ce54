"""Population members of an empirical game (the outcome scheme is ``skyduel.matchup.OutcomeScheme``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from skyduel.errors import SkyduelError
from skyduel.matchup import OutcomeScheme

__all__ = ["KINDS", "EmpiricalGameError", "Member", "OutcomeScheme"]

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
