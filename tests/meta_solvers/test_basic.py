"""Hedge against eq. (sampling) computed by hand, and the uniform / latest rules."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.errors import ConfigError
from skyduel.meta_solvers import MetaSolverError, hedge, latest, uniform


def test_hedge_hand_computed() -> None:
    # w = (0.2, 0.5, 1.0) -> c = (0.8, 0.5, 0.0); eta = 2 -> c^2 = (0.64, 0.25, 0) / 0.89.
    p = hedge([0.2, 0.5, 1.0], gamma=0.7, eta=2.0)
    expected = 0.7 / 3 + 0.3 * np.array([0.64, 0.25, 0.0]) / 0.89
    np.testing.assert_allclose(p, expected, rtol=1e-12)
    assert p.sum() == pytest.approx(1.0)


def test_hedge_eta_one() -> None:
    p = hedge([0.0, 0.75], gamma=0.5, eta=1.0)  # c = (1, 0.25), normalized (0.8, 0.2)
    np.testing.assert_allclose(p, [0.25 + 0.5 * 0.8, 0.25 + 0.5 * 0.2])


def test_hedge_all_zero_challenge_falls_back_to_uniform() -> None:
    np.testing.assert_allclose(hedge([1.0, 1.0, 1.0, 1.0], gamma=0.3, eta=2.0), np.full(4, 0.25))


def test_hedge_gamma_one_is_uniform_and_gamma_zero_is_pure_challenge() -> None:
    rates = [0.1, 0.4, 0.9]
    np.testing.assert_allclose(hedge(rates, gamma=1.0, eta=5.0), np.full(3, 1 / 3))
    c = np.array([0.9, 0.6, 0.1])
    np.testing.assert_allclose(hedge(rates, gamma=0.0, eta=3.0), c**3 / (c**3).sum())


def test_hedge_eta_zero_is_uniform_even_with_zero_challenges() -> None:
    # The paper: uniform sampling is the eta = 0 special case (AMSPB); 0**0 = 1.
    np.testing.assert_allclose(hedge([1.0, 0.2, 0.5], gamma=0.0, eta=0.0), np.full(3, 1 / 3))


def test_hedge_large_eta_does_not_underflow() -> None:
    p = hedge([0.99, 0.999], gamma=0.0, eta=400.0)  # 0.01**400 underflows to 0 in float64
    assert np.all(np.isfinite(p)) and p.sum() == pytest.approx(1.0)
    assert p[0] == pytest.approx(1.0)


@pytest.mark.parametrize(("gamma", "eta"), [(-0.1, 1.0), (1.5, 1.0), (0.5, -1.0), (0.5, float("nan"))])
def test_hedge_rejects_bad_parameters(gamma: float, eta: float) -> None:
    with pytest.raises(ConfigError, match=r"gamma|eta"):
        hedge([0.5, 0.5], gamma=gamma, eta=eta)


def test_hedge_rejects_missing_and_out_of_range_rates() -> None:
    with pytest.raises(MetaSolverError, match=r"positions \[1\] are missing"):
        hedge([0.5, np.nan], gamma=0.5, eta=1.0)
    with pytest.raises(MetaSolverError, match=r"\[0, 1\]"):
        hedge([0.5, 1.2], gamma=0.5, eta=1.0)


def test_uniform_and_latest() -> None:
    np.testing.assert_allclose(uniform(4), np.full(4, 0.25))
    np.testing.assert_array_equal(latest(3), [0.0, 0.0, 1.0])
    with pytest.raises(MetaSolverError, match="at least one member"):
        uniform(0)
