"""Shared small games for the meta-solver tests."""

from __future__ import annotations

import numpy as np
import pytest

RPS = np.array([[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]])
# Biased RPS as in PSRO papers (Lanctot et al. 2017): unique Nash (1/16, 10/16, 5/16), value 0.
BIASED_RPS = np.array([[0.0, -0.5, 1.0], [0.5, 0.0, -0.1], [-1.0, 0.1, 0.0]])
MATCHING_PENNIES = np.array([[1.0, -1.0], [-1.0, 1.0]])


@pytest.fixture()
def rps() -> np.ndarray:
    """Rock-paper-scissors, row utility."""
    return RPS.copy()


@pytest.fixture()
def biased_rps() -> np.ndarray:
    """Biased rock-paper-scissors, row utility."""
    return BIASED_RPS.copy()
