"""NashConv by generation (skyduel.egta.convergence) on constructed games whose answers are known."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from skyduel.egta import EmpiricalGame, EmpiricalGameError
from skyduel.egta.convergence import nash_conv_by_generation, training_profile
from skyduel.egta.matrix_game import biased_rps
from skyduel.egta.psro import PSRO
from skyduel.game.outcome import PURSUIT_EVASION
from skyduel.meta_solvers import get

# Rock-paper-scissors in pursuer win rates: P_i ties E_i, beats E_{i-1} and loses to E_{i+1}.
RPS = np.array([[0.5, 0.0, 1.0], [1.0, 0.5, 0.0], [0.0, 1.0, 0.5]])
PURSUERS, EVADERS = ["P0", "P1", "P2"], ["E0", "E1", "E2"]
GENERATIONS = {name: int(name[1]) for name in (*PURSUERS, *EVADERS)}


def _game(rates: np.ndarray, pursuers: list[str], evaders: list[str], episodes: int = 100) -> EmpiricalGame:
    """A pursuit-evasion game whose pursuer wins are captures and losses escapes."""
    game = EmpiricalGame(("pursuer", "evader"), scheme=PURSUIT_EVASION)
    for role, names in (("pursuer", pursuers), ("evader", evaders)):
        for name in names:
            game.add_member(name=name, role=role, kind="learned")
    for i, pursuer in enumerate(pursuers):
        for j, evader in enumerate(evaders):
            wins = round(float(rates[i, j]) * episodes)
            game.record(pursuer, evader, episodes=episodes,
                        outcomes={"capture": wins, "escape": episodes - wins})
    return game


def _mixtures(*rows: tuple[int, str, str, float]) -> pd.DataFrame:
    """A mixtures table (generation, trainee role, opponent, probability)."""
    return pd.DataFrame(rows, columns=["generation", "role", "opponent", "probability"])


def test_rock_paper_scissors_by_generation() -> None:
    """Members up to generation 0 (rock vs rock): their Nash is pure and each role's best response among the
    final members gains 0.5 (NashConv 1.0); up to 1, paper dominates rock on both sides and is again
    exploited by scissors (1.0); with all three the Nash is uniform (0). The meta-solver's profiles: pure
    rock (NashConv 0 inside the one-member game, 1.0 against the final members), then half rock, half paper
    (0.5 both ways); the last generation has no next mixtures (NaN)."""
    mixtures = _mixtures((1, "pursuer", "E0", 1.0), (1, "evader", "P0", 1.0),
                         (2, "pursuer", "E0", 0.5), (2, "pursuer", "E1", 0.5),
                         (2, "evader", "P0", 0.5), (2, "evader", "P1", 0.5))
    table = nash_conv_by_generation(_game(RPS, PURSUERS, EVADERS), {"pursuer": PURSUERS, "evader": EVADERS},
                                    GENERATIONS, mixtures)
    assert list(table.index) == [0, 1, 2]
    assert list(table["pursuer_members"]) == [1, 2, 3] and list(table["evader_members"]) == [1, 2, 3]
    np.testing.assert_allclose(table["restricted_value"], [0.5, 0.5, 0.5], atol=1e-9)
    np.testing.assert_allclose(table["restricted_nash_vs_final"], [1.0, 1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(table["meta_solver_vs_restricted"].iloc[:2], [0.0, 0.5], atol=1e-9)
    np.testing.assert_allclose(table["meta_solver_vs_final"].iloc[:2], [1.0, 0.5], atol=1e-9)
    assert table[["meta_solver_vs_restricted", "meta_solver_vs_final"]].iloc[2].isna().all()


def test_initial_members_are_in_every_generation_and_outside_weight_is_not_restricted() -> None:
    """A member without a generation (a handcrafted initial one) is in every row; a profile with weight on
    a member added later (AMSDRL's evader trains against the new pursuer) has no restricted NashConv but
    its NashConv against the final populations is still measured."""
    pursuers, evaders = ["frpn", "P0", "P1"], ["E0", "E1", "E2"]
    generations = {"P0": 0, "P1": 1, "E0": 0, "E1": 1, "E2": 2}
    mixtures = _mixtures((1, "pursuer", "E0", 1.0), (1, "evader", "P1", 1.0))
    table = nash_conv_by_generation(_game(RPS, pursuers, evaders), {"pursuer": pursuers, "evader": evaders},
                                    generations, mixtures)
    assert list(table["pursuer_members"]) == [2, 3, 3] and list(table["evader_members"]) == [1, 2, 3]
    assert np.isnan(table.loc[0, "meta_solver_vs_restricted"])
    x, y = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    expected = (RPS @ y).max() - x @ RPS @ y + x @ RPS @ y - (x @ RPS).min()
    assert table.loc[0, "meta_solver_vs_final"] == pytest.approx(expected)
    assert table.loc[2, "restricted_nash_vs_final"] == pytest.approx(0.0, abs=1e-9)


def test_missing_matchups_and_unknown_mixture_members_are_named() -> None:
    """An unplayed matchup of the populations and a mixture naming a non-member are errors naming them."""
    game = _game(RPS[:2, :2], PURSUERS[:2], EVADERS[:2])
    game.add_member(name="E9", role="evader", kind="learned")
    with pytest.raises(EmpiricalGameError, match="P0 vs E9 has no games"):
        nash_conv_by_generation(game, {"pursuer": PURSUERS[:2], "evader": [*EVADERS[:2], "E9"]}, GENERATIONS)
    with pytest.raises(EmpiricalGameError, match="names ghost"):
        training_profile(_mixtures((1, "pursuer", "ghost", 1.0), (1, "evader", "P0", 1.0)), 1,
                         ("pursuer", "evader"), {"pursuer": PURSUERS, "evader": EVADERS})
    assert training_profile(_mixtures((1, "pursuer", "E0", 1.0)), 1, ("pursuer", "evader"),
                            {"pursuer": PURSUERS, "evader": EVADERS}) is None


def test_the_meta_solver_column_is_psros_empirical_nash_conv() -> None:
    """On a matrix game evaluated in full, row k's NashConv of the meta-solver's profile inside the
    restricted game is what PSRO recorded for iteration k + 1 (``PSROIteration.empirical_nash_conv``, in
    payoff units: twice the win-rate units for payoffs in [-1, 1])."""
    game = biased_rps()
    psro = PSRO(game, dict.fromkeys(game.roles, game.oracle()), get("nash"),
                {role: [game.strategy(role, 0)] for role in game.roles}, method="nash")
    history = psro.run(4)
    empirical = psro.empirical
    generations = {member.name: member.generation for role in game.roles
                   for member in empirical.members(role)}
    mixtures = pd.DataFrame([(generation, role, name, probability)
                             for (generation, role), (names, probabilities) in psro.store.mixtures.items()
                             for name, probability in zip(names, probabilities, strict=True)],
                            columns=["generation", "role", "opponent", "probability"])
    table = nash_conv_by_generation(empirical, {role: empirical.names(role) for role in game.roles},
                                    generations, mixtures)
    low, high = empirical.payoff_bounds
    recorded = [record.empirical_nash_conv / (high - low) for record in history]
    np.testing.assert_allclose(table["meta_solver_vs_restricted"].iloc[:len(recorded)], recorded, atol=1e-7)
    assert table["restricted_nash_vs_final"].iloc[-1] == pytest.approx(0.0, abs=1e-7)
