"""The MetaSolver interface and the registry; the core imports no torch and no quadrotor code."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from skyduel.errors import ConfigError, UnknownNameError
from skyduel.meta_solvers import Hedge, MetaSolver, get, hedge, meta_strategy_profile, names
from tests.meta_solvers.conftest import BIASED_RPS


class _TableGame:
    """A minimal MetaGame over a fixed zero-sum table (rows: 'row' role)."""

    roles = ("row", "col")

    def __init__(self, payoffs: np.ndarray) -> None:
        self.payoffs = payoffs

    def population_size(self, role: str) -> int:
        return self.payoffs.shape[0 if role == "row" else 1]

    def payoff_array(self, role: str) -> np.ndarray:
        return self.payoffs if role == "row" else -self.payoffs.T

    def win_rate_array(self, role: str) -> np.ndarray:
        return (1.0 + self.payoff_array(role)) / 2.0


def test_every_solver_returns_a_distribution_over_the_opponents() -> None:
    game = _TableGame(BIASED_RPS[:, :2])  # 3 row members, 2 column members
    for name in names():
        params = {"iterations": 2000} if name in ("prd", "rm") else {}
        solver = get(name, **params)
        assert isinstance(solver, MetaSolver)
        for role, size in (("row", 2), ("col", 3)):
            p = solver(game, role)
            assert p.shape == (size,), name
            assert p.sum() == pytest.approx(1.0) and (p >= 0).all(), name


def test_hedge_solver_uses_latest_member_win_rates() -> None:
    game = _TableGame(BIASED_RPS)
    expected = hedge(game.win_rate_array("row")[-1], gamma=0.5, eta=3.0)
    np.testing.assert_allclose(get("hedge", gamma=0.5, eta=3.0)(game, "row"), expected)


def test_nash_solver_gives_opponent_equilibrium() -> None:
    game = _TableGame(BIASED_RPS)
    np.testing.assert_allclose(get("nash")(game, "row"), np.array([1, 10, 5]) / 16, atol=1e-8)
    profile = meta_strategy_profile(get("nash"), game)
    np.testing.assert_allclose(profile["row"], np.array([1, 10, 5]) / 16, atol=1e-8)


def test_latest_and_unknown_role() -> None:
    game = _TableGame(BIASED_RPS[:, :2])
    np.testing.assert_array_equal(get("latest")(game, "col"), [0, 0, 1])
    with pytest.raises(ValueError, match="unknown role 'pilot'"):
        get("uniform")(game, "pilot")


def test_registry_errors_name_the_problem() -> None:
    with pytest.raises(UnknownNameError, match=r"unknown meta-solver 'nah'.*hedge.*nash"):
        get("nah")
    with pytest.raises(ConfigError, match=r"no parameter beta; accepted: gamma, eta"):
        get("hedge", beta=1.0)
    with pytest.raises(ConfigError, match=r"gamma: must be >= 0\.0 and <= 1\.0"):
        get("hedge", gamma=2.0)
    with pytest.raises(ConfigError, match="eta"):
        Hedge(eta=-1.0)
    with pytest.raises(ConfigError, match="iterations"):
        get("rm", iterations=0)


def test_nan_in_table_is_reported() -> None:
    payoffs = BIASED_RPS.copy()
    payoffs[0, 1] = np.nan
    with pytest.raises(ValueError, match="missing"):
        get("nash")(_TableGame(payoffs), "row")


def test_core_imports_no_torch_or_quadrotor_code() -> None:
    code = ("import sys, skyduel.meta_solvers, skyduel.egta; "
            "bad = [m for m in sys.modules if m == 'torch' or m.startswith(('torch.', 'skyduel.dynamics', "
            "'skyduel.game', 'skyduel.oracles'))]; print(bad); sys.exit(1 if bad else 0)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr


def test_a_user_meta_solver_registers_by_name_and_keeps_its_declared_ranges() -> None:
    import dataclasses

    from skyduel.config import Checked, bounded, from_dict
    from skyduel.meta_solvers import meta_solver_class, register_meta_solver
    from skyduel.meta_solvers.solvers import _REGISTRY

    @dataclasses.dataclass(frozen=True)
    class FirstOpponent(Checked):
        weight: float = bounded(1.0, 0.0, 1.0)

        def __call__(self, game, role):
            size = game.population_size(next(r for r in game.roles if r != role))
            probabilities = np.full(size, (1.0 - self.weight) / size)
            probabilities[0] += self.weight
            return probabilities

    try:
        assert register_meta_solver("first_opponent", FirstOpponent) is FirstOpponent
        assert "first_opponent" in names() and meta_solver_class("first_opponent") is FirstOpponent
        assert FirstOpponent.name == "first_opponent"
        assert isinstance(get("first_opponent", weight=0.5), MetaSolver)
        np.testing.assert_allclose(get("first_opponent")(_TableGame(BIASED_RPS), "row"), [1, 0, 0])
        with pytest.raises(ConfigError, match=r"weight: must be >= 0\.0 and <= 1\.0, got 2"):
            get("first_opponent", weight=2)
        with pytest.raises(ConfigError, match=r"method\.meta_solver\.weight: must be"):
            from_dict(FirstOpponent, {"weight": -1.0}, "method.meta_solver")
        register_meta_solver("first_opponent", FirstOpponent)  # the same class again is fine
        with pytest.raises(ConfigError, match="already registered"):
            register_meta_solver("first_opponent", Hedge)
        with pytest.raises(ConfigError, match="expected a dataclass"):
            register_meta_solver("function", lambda game, role: None)
    finally:
        _REGISTRY.pop("first_opponent", None)
