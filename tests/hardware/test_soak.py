"""Soak of the simulated hardware path under random faults (tests/hardware/soak.py): every trial ends in
its documented safe state with a log. One trial per fault kind in the default suite; 1,000 as ``slow``."""

from __future__ import annotations

import pytest

from tests.hardware.soak import FAULTS, counts_by_fault, soak


def _assert_all_safe(results) -> None:
    unsafe = [trial for trial in results if not trial.safe and not trial.limitation]
    assert not unsafe, unsafe
    table = counts_by_fault(results)
    assert all(sum(table[fault].values()) > 0 for fault in FAULTS), table
    print({fault: dict(counts) for fault, counts in table.items()})


def test_one_trial_per_fault_kind_ends_safely() -> None:
    _assert_all_safe(soak(len(FAULTS), seed=0))


@pytest.mark.slow
def test_a_thousand_faulty_trials_end_safely() -> None:
    _assert_all_safe(soak(1000, seed=1))
