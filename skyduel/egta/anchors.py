"""Anchoring a training mixture: a floor on the total probability of some opponents (the initial ones).

The PSRO loop's ``anchor_weight`` keeps the initial (handcrafted) opponents at a least total weight in every
later mixture a role trains against, like the lower bound of projected replicator dynamics (Lanctot et al.
2017, "A Unified Game-Theoretic Approach to Multiagent Reinforcement Learning").
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from skyduel.egta.members import EmpiricalGameError

__all__ = ["anchor_weights", "with_anchor_floor"]


def with_anchor_floor(probabilities: np.ndarray, anchored: np.ndarray, weight: float) -> np.ndarray:
    """Raise the total probability of the ``anchored`` entries (a boolean mask) to at least ``weight``.

    Below the floor, the anchors' probabilities are scaled up to sum to ``weight`` (uniform over them if
    they are all 0) and the others scaled down to ``1 - weight``, keeping the proportions within each part;
    a mixture already at or above the floor, one without anchors or one over anchors only, is returned
    unchanged.
    """
    probabilities = np.asarray(probabilities, dtype=np.float64)
    anchored = np.asarray(anchored, dtype=bool)
    if anchored.shape != probabilities.shape:
        raise EmpiricalGameError(f"anchor mask of shape {anchored.shape} for {probabilities.shape[0]} "
                                 "probabilities")
    held, rest = probabilities[anchored].sum(), probabilities[~anchored].sum()
    if weight <= 0.0 or not anchored.any() or held >= weight or rest <= 0.0:
        return probabilities
    floored = probabilities * ((1.0 - weight) / rest)
    floored[anchored] = probabilities[anchored] * (weight / held) if held > 0 else weight / anchored.sum()
    return floored


def anchor_weights(weight: float | Mapping[str, float], roles: tuple[str, ...]) -> dict[str, float]:
    """One anchor weight per role from a single value or a role mapping; each in [0, 1]."""
    if isinstance(weight, Mapping):
        unknown = set(weight) - set(roles)
        if unknown:
            raise EmpiricalGameError(f"anchor_weight: unknown roles {', '.join(sorted(map(str, unknown)))} "
                                     f"(roles: {', '.join(roles)})")
        weights = {role: weight.get(role, 0.0) for role in roles}
    else:
        weights = dict.fromkeys(roles, weight)
    for role, value in weights.items():
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not 0.0 <= float(value) <= 1.0:
            raise EmpiricalGameError(f"anchor_weight for {role} must be a number in [0, 1], got {value!r}")
    return {role: float(value) for role, value in weights.items()}
