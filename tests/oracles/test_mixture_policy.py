"""MixturePolicy: one member per engagement and game slot, drawn with the mixture's probabilities."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.errors import ConfigError
from skyduel.oracles.mixture_policy import MixturePolicy
from skyduel.policy import Role


class _Constant:
    """A stateless policy whose every action is ``value`` (records the slots it was asked for)."""

    role = Role.PURSUER

    def __init__(self, value: float) -> None:
        self.name, self.value, self.slots = f"c{value}", value, []

    def act(self, obs, index=None):
        self.slots.append(None if index is None else np.asarray(index).copy())
        return np.full((obs.shape[0], 4), self.value, dtype=np.float32)

    def reset(self, mask=None, rng=None):
        pass


def test_each_slot_plays_one_member_drawn_with_the_mixture_probabilities() -> None:
    """4000 slots: the share of member 1 is 0.25 within 0.03 (~4.5 sd); a slot keeps its member between
    resets, and the rows reach their member with their own slot indices."""
    members = [_Constant(0.0), _Constant(1.0)]
    mixture = MixturePolicy(members, [0.75, 0.25], "agent", seed=3)
    mixture.reset(np.ones(4000, dtype=bool), np.random.default_rng(0))
    obs = np.zeros((4000, 24), dtype=np.float32)
    first = mixture.act(obs)[:, 0]
    assert abs(first.mean() - 0.25) < 0.03
    rows = np.array([5, 17, 3999])
    again = mixture.act(obs[rows], rows)[:, 0]
    assert np.array_equal(again, first[rows])
    asked = np.concatenate([slots for member in members for slots in member.slots[1:]])
    assert sorted(asked.tolist()) == sorted(rows.tolist())


def test_reset_redraws_only_the_masked_slots() -> None:
    """Slots outside the mask keep their member."""
    mixture = MixturePolicy([_Constant(0.0), _Constant(1.0)], [0.5, 0.5], "agent", seed=0)
    mixture.reset(np.ones(1000, dtype=bool), np.random.default_rng(1))
    before = mixture.assignment.copy()
    mask = np.zeros(1000, dtype=bool)
    mask[:500] = True
    mixture.reset(mask, np.random.default_rng(2))
    assert np.array_equal(mixture.assignment[500:], before[500:])
    assert not np.array_equal(mixture.assignment[:500], before[:500])


def test_bad_mixtures_are_refused() -> None:
    """No member, probabilities that do not add up, or members of two roles: one clear error each."""
    with pytest.raises(ConfigError, match="at least one"):
        MixturePolicy([], [], "agent")
    with pytest.raises(ConfigError, match="adding up"):
        MixturePolicy([_Constant(0.0)], [0.5], "agent")
    evader = _Constant(0.0)
    evader.role = Role.EVADER
    with pytest.raises(ConfigError, match="one role"):
        MixturePolicy([_Constant(0.0), evader], [0.5, 0.5], "agent")
