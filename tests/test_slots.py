"""Per-slot state of the stateful policies, through the public ``Policy`` API (``act`` / ``reset``).

Each stateful policy keeps its state with ``skyduel.slots.SlotState``: the cascade's velocity integral
(``frpn`` has no other state), the trajectory evader's sampled path and clock, the MPC's warm start. A slot's
actions depend only on its own history since its last reset and on the generator that reset it, so the
same games played in another batch layout, or by a fresh policy, give the same actions.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from skyduel.dynamics import QuadrotorState
from skyduel.game import observe
from skyduel.oracles import make_policy
from skyduel.policy import Policy
from skyduel.slots import SlotState

STATEFUL = ("frpn", "trajectories", "mpc_pursuer", "jink", "sidestep", "wall_runner")
STEPS = 3


def _policy(name: str, seed: int = 0, num_envs: int | None = None) -> Policy:
    """A handcrafted policy by name (``trajectories`` samples hover, circle and lemniscate paths)."""
    return make_policy(name, num_envs, None, seed)


def _observations(count: int, seed: int) -> Iterator[np.ndarray]:
    """``STEPS`` batches (count, 24) of drones at random places, a new batch each step."""
    rng = np.random.default_rng(seed)
    for _ in range(STEPS):
        own, opponent = (QuadrotorState.at_rest(rng.uniform([-1.5, -2.0, 0.3], [1.5, 2.0, 1.7], (count, 3)))
                         for _ in range(2))
        yield np.asarray(observe(own, opponent), dtype=np.float32)


def _play(policy: Policy, observations: list[np.ndarray], index: np.ndarray | None = None) -> np.ndarray:
    """Actions (steps, M, 4) of ``policy`` acting on each batch in turn."""
    return np.stack([policy.act(obs, index) for obs in observations])


def _fresh(name: str, observations: list[np.ndarray], rng_seed: int) -> np.ndarray:
    """Actions of a new policy whose games all start from ``default_rng(rng_seed)``."""
    policy = _policy(name, seed=99)
    policy.reset(None)
    policy.reset(np.ones(observations[0].shape[0], dtype=bool), np.random.default_rng(rng_seed))
    return _play(policy, observations)


@pytest.mark.parametrize("name", STATEFUL)
def test_matchup_blocks_play_as_they_would_alone(name: str) -> None:
    # The evaluation engine's pattern: reset(None), then one mask per matchup block with the block's own
    # generator, then act on the block's rows by index; each pass may have another total size.
    policy = _policy(name)
    for total, block, rng_seed in ((7, slice(4, 7), 5), (3, slice(0, 2), 3), (5, slice(1, 5), 9)):
        policy.reset(None)
        mask = np.zeros(total, dtype=bool)
        mask[block] = True
        policy.reset(mask, np.random.default_rng(rng_seed))
        rows = np.flatnonzero(mask)
        observations = list(_observations(rows.size, seed=total))
        np.testing.assert_allclose(_play(policy, observations, rows), _fresh(name, observations, rng_seed),
                                   atol=1e-6)


@pytest.mark.parametrize("name", STATEFUL)
def test_a_shorter_mask_restarts_only_its_true_slots(name: str) -> None:
    before, after = list(_observations(4, seed=1)), list(_observations(4, seed=2))
    reset, untouched = _policy(name), _policy(name)
    _play(reset, before), _play(untouched, before)
    reset.reset(np.array([False, True]), np.random.default_rng(4))  # shorter than the 4 slots
    actions, kept = _play(reset, after), _play(untouched, after)
    others = [0, 2, 3]
    np.testing.assert_allclose(actions[:, others], kept[:, others], atol=1e-6)
    np.testing.assert_allclose(actions[:, [1]], _fresh(name, [obs[[1]] for obs in after], 4), atol=1e-6)
    assert not np.allclose(actions[:, 1], kept[:, 1]), "the reset slot kept its state"


@pytest.mark.parametrize("name", STATEFUL)
def test_a_longer_mask_grows_the_slots_and_keeps_the_old_ones(name: str) -> None:
    before, after = list(_observations(2, seed=1)), list(_observations(5, seed=2))
    grown, untouched = _policy(name, num_envs=2), _policy(name, num_envs=2)
    _play(grown, before), _play(untouched, before)
    grown.reset(np.array([False, False, True, False, True]), np.random.default_rng(6))
    actions = _play(grown, after)
    np.testing.assert_allclose(actions[:, :2], _play(untouched, [obs[:2] for obs in after]), atol=1e-6)
    np.testing.assert_allclose(actions[:, [2, 4]], _fresh(name, [obs[[2, 4]] for obs in after], 6), atol=1e-6)


@pytest.mark.parametrize("name", STATEFUL)
def test_reset_none_forgets_every_slot(name: str) -> None:
    used = _policy(name)
    _play(used, list(_observations(6, seed=1)))
    used.reset(None, np.random.default_rng(8))
    new = _policy(name, seed=99)
    new.reset(None, np.random.default_rng(8))
    observations = list(_observations(3, seed=2))  # another size than before
    np.testing.assert_allclose(_play(used, observations), _play(new, observations), atol=1e-6)


class _Counter(SlotState):
    """Smallest stateful user: one step counter per slot, new slots start at ``start``."""

    def __init__(self, size: int = 0, start: int = 0) -> None:
        self.start = start
        self._define_slots({"steps": ((), np.int64), "last": ((2,), np.float32)}, size=size)

    def _start_slots(self, rows: np.ndarray, rng: np.random.Generator | None) -> None:
        self._steps[rows] = self.start if rng is None else int(rng.integers(100, 200))

    def tick(self, index: np.ndarray | None, count: int) -> np.ndarray:
        rows = self._slot_rows(count, index)
        self._steps[rows] += 1
        return self._steps[rows].copy()


def test_slot_state_grows_by_use_and_starts_new_slots() -> None:
    counter = _Counter(size=2, start=10)
    np.testing.assert_array_equal(counter.tick(None, 2), [11, 11])
    np.testing.assert_array_equal(counter.tick(np.array([3]), 1), [11])  # slot 2 created too, not ticked
    assert counter._size == 4 and counter._last.shape == (4, 2)
    np.testing.assert_array_equal(counter._steps, [11, 11, 10, 11])
    counter._reset_slots(np.array([True]), np.random.default_rng(0))
    assert 100 <= counter._steps[0] < 200 and list(counter._steps[1:]) == [11, 10, 11]
    counter._reset_slots(None)
    assert counter._size == 0 and counter._steps.shape == (0,)
