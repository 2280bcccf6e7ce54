"""Shared fixtures for the dynamics tests."""

from __future__ import annotations

import pytest

from skyduel.dynamics import QuadrotorParams


@pytest.fixture
def params() -> QuadrotorParams:
    """The nominal Crazyflie 2.1 Brushless."""
    return QuadrotorParams.crazyflie_brushless()
