"""One request type and one result type between the PSRO loop and the oracles: the runner's ``TrainRequest``
is ``BestResponseRequest`` (its earlier field names still read), and a store installs a
``BestResponseResult`` or the member alone."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np

from skyduel.egta import BestResponseRequest, BestResponseResult
from skyduel.egta.oracle import MemoryStore
from skyduel.runner.world import TrainRequest


def test_train_request_is_the_loop_request_with_its_old_names() -> None:
    """Seven positional fields as before, the mixture as float64, ``probabilities`` and ``frames`` aliases."""
    request = TrainRequest("pursuer", ["a", "b"], [1, 3], 100, None, 7, None)
    assert TrainRequest is BestResponseRequest and request.opponents == ("a", "b")
    assert request.mixture.dtype == np.float64 and request.probabilities is request.mixture
    assert request.frames == request.budget == 100 and request.generation == 0 and request.oracle is None
    assert dataclasses.replace(request, oracle="ppo").oracle == "ppo"


def test_memory_store_installs_a_result_or_a_member() -> None:
    """The result's member and seconds, or a plain member with unknown seconds."""
    store = MemoryStore({"row": [], "column": []})
    member, other = SimpleNamespace(name="m1"), SimpleNamespace(name="m2")
    request = BestResponseRequest("row", (), [], None, None, 0, None, 1)
    assert store.install(request, BestResponseResult(member, [{"frames": 1}], 2.5)) == (member, 2.5)
    assert store.produced("row", 1) is member
    assert store.install(dataclasses.replace(request, generation=2), other) == (other, None)
    assert store.population("row", 2) == [member, other]
