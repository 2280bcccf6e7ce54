"""Fixed oracles: a handcrafted policy's ``best_response`` is the policy itself, whatever the mixture.

PSRO asks every oracle for a best response to a mixture of opponents; a handcrafted member answers with
its fixed policy, so learned and handcrafted members go through the same loop.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from skyduel.oracles.registry import make_policy, policy_entry
from skyduel.policy import Policy, Role

__all__ = ["FixedOracle", "fixed_oracle"]


class FixedOracle:
    """An oracle that always returns the same policy."""

    def __init__(self, policy: Policy) -> None:
        """Wrap ``policy``; its role is the only role this oracle answers for."""
        self.policy = policy
        self.role = Role(policy.role)
        self.name = policy.name

    def best_response(self, role: Role | str, opponents: Sequence[Any] = (),
                      probabilities: Sequence[float] = (), *args: Any, **kwargs: Any) -> Policy:
        """Return the fixed policy (the opponents and their probabilities are ignored)."""
        if Role(role) is not self.role:
            raise ValueError(f"fixed oracle {self.name!r} plays the {self.role.value}, "
                             f"not the {Role(role).value}")
        return self.policy

    def __repr__(self) -> str:
        """Name and role."""
        return f"FixedOracle({self.name!r}, role={self.role.value!r})"


def fixed_oracle(name: str, num_envs: int | None = None, config: Any | None = None,
                 seed: int | None = None, **kwargs: Any) -> FixedOracle:
    """Build the registered policy ``name`` and wrap it as a fixed oracle."""
    policy_entry(name)
    return FixedOracle(make_policy(name, num_envs, config, seed, **kwargs))
