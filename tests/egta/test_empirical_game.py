"""EmpiricalGame: growth, NaN for missing entries, exact merges, save/load round trip and bad files."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from skyduel.egta import EmpiricalGame, EmpiricalGameError, GameFileError, Member
from skyduel.egta.persistence import MANIFEST
from skyduel.game import PURSUIT_EVASION


def _build_game(pursuers: int = 2, evaders: int = 3) -> EmpiricalGame:
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for k in range(pursuers):
        game.add_member(name=f"P{k}", role="pursuer", generation=k, method="amspbh", seed=1,
                        checkpoint=f"members/pursuer/P{k}/policy.pt")
    for k in range(evaders):
        game.add_member(Member(name=f"E{k}", role="evader", generation=k, kind="handcrafted" if k == 0 else
                               "learned"))
    return game


def _outcomes(capture: int, escape: int, p_oob: int = 0, e_oob: int = 0) -> dict[str, int]:
    return {"capture": capture, "escape": escape, "pursuer_oob": p_oob, "evader_oob": e_oob}


def test_win_rates_payoffs_and_missing_entries_are_nan() -> None:
    game = _build_game()
    game.record("P0", "E1", episodes=10, outcomes=_outcomes(5, 2, 2, 1), stats={"length_s": 40.0})
    rates = game.win_rates()
    assert list(rates.index) == ["P0", "P1"] and list(rates.columns) == ["E0", "E1", "E2"]
    assert rates.loc["P0", "E1"] == pytest.approx(0.6)  # capture + evader_oob
    assert np.isnan(rates.loc["P0", "E0"]) and np.isnan(rates.loc["P1", "E1"])
    evader_rates = game.win_rates("evader")
    assert evader_rates.loc["E1", "P0"] == pytest.approx(0.4)  # escape + pursuer_oob
    assert game.payoffs().loc["P0", "E1"] == pytest.approx(0.2)
    assert game.payoffs("evader").loc["E1", "P0"] == pytest.approx(-0.2)
    assert game.outcome_rates("pursuer_oob").loc["P0", "E1"] == pytest.approx(0.2)
    assert game.stat_means("length_s").loc["P0", "E1"] == pytest.approx(4.0)
    assert game.episode_counts().loc["P0", "E1"] == 10 and game.episode_counts().loc["P1", "E2"] == 0
    assert len(game.missing()) == 5


def test_entries_refine_with_more_episodes() -> None:
    game = _build_game(1, 1)
    game.record("P0", "E0", episodes=4, outcomes=_outcomes(4, 0))
    game.record("P0", "E0", episodes=6, outcomes=_outcomes(0, 6))
    assert game.win_rates().loc["P0", "E0"] == pytest.approx(0.4)
    assert game.episodes_of("P0", "E0") == 10
    assert game.missing(episodes=12) == [("P0", "E0", 2)]


def test_incremental_growth_keeps_old_entries() -> None:
    game = _build_game(1, 1)
    game.record("P0", "E0", episodes=2, outcomes=_outcomes(1, 1))
    game.add_member(name="P1", role="pursuer", generation=1)
    game.add_member(name="E1", role="evader", generation=1)
    rates = game.win_rates()
    assert rates.shape == (2, 2)
    assert rates.loc["P0", "E0"] == pytest.approx(0.5)
    assert np.isnan(rates.values).sum() == 3
    assert game.latest("pursuer").name == "P1"
    assert [(row, col) for row, col, _ in game.missing()] == [("P0", "E1"), ("P1", "E0"), ("P1", "E1")]


def test_merge_of_two_partial_tables_is_exact() -> None:
    rng = np.random.default_rng(0)
    whole, left, right = _build_game(), _build_game(), _build_game()
    for row in ("P0", "P1"):
        for col in ("E0", "E1", "E2"):
            for part in (left, right):
                counts = rng.multinomial(7, [0.4, 0.3, 0.2, 0.1])
                outcomes = dict(zip(("capture", "escape", "pursuer_oob", "evader_oob"), counts.tolist(),
                                    strict=True))
                stats = {"length_s": float(rng.uniform(0, 70))}
                part.record(row, col, episodes=7, outcomes=outcomes, stats=stats)
                whole.record(row, col, episodes=7, outcomes=outcomes, stats=stats)
    left.merge(right)
    pd.testing.assert_frame_equal(left.entries(), whole.entries())
    pd.testing.assert_frame_equal(left.win_rates(), whole.win_rates())


def test_merge_adds_members_and_rejects_conflicts() -> None:
    first = _build_game(1, 1)
    second = _build_game(2, 1)
    second.record("P1", "E0", episodes=1, outcomes=_outcomes(1, 0))
    first.merge(second)
    assert first.names("pursuer") == ["P0", "P1"]
    assert first.win_rates().loc["P1", "E0"] == 1.0
    other = EmpiricalGame(scheme=PURSUIT_EVASION)
    other.add_member(name="P0", role="pursuer", generation=5)
    with pytest.raises(EmpiricalGameError, match="'P0' differs"):
        first.merge(other)


def test_bad_input_is_named() -> None:
    game = _build_game()
    with pytest.raises(EmpiricalGameError, match="'P0' is already in the game"):
        game.add_member(name="P0", role="pursuer")
    with pytest.raises(EmpiricalGameError, match="unknown role 'pilot'"):
        game.add_member(name="X", role="pilot")
    with pytest.raises(EmpiricalGameError, match="add up to 3, not to the 4 episodes"):
        game.record("P0", "E0", episodes=4, outcomes=_outcomes(1, 2))
    with pytest.raises(EmpiricalGameError, match="is a evader, expected a pursuer"):
        game.record("E0", "P0", episodes=1, outcomes=_outcomes(1, 0))
    with pytest.raises(EmpiricalGameError, match="no member named 'P9'"):
        game.record("P9", "E0", episodes=1, outcomes=_outcomes(1, 0))
    with pytest.raises(EmpiricalGameError, match="kind must be one of"):
        Member(name="Z", role="evader", kind="magic")


def test_save_load_round_trip(tmp_path) -> None:
    game = _build_game()
    game.record("P0", "E1", episodes=10, outcomes=_outcomes(5, 2, 2, 1), stats={"length_s": 40.0})
    game.record("P1", "E2", episodes=3, outcomes=_outcomes(0, 3), stats={"length_s": 30.0})
    game.save(tmp_path / "game")
    loaded = EmpiricalGame.load(tmp_path / "game")
    assert loaded.members("pursuer") == game.members("pursuer")
    assert loaded.members("evader") == game.members("evader")
    pd.testing.assert_frame_equal(loaded.entries(), game.entries())
    pd.testing.assert_frame_equal(loaded.win_rates(), game.win_rates())
    # Saving again after growth replaces the entries file and leaves exactly one.
    loaded.record("P1", "E0", episodes=1, outcomes=_outcomes(1, 0))
    loaded.save(tmp_path / "game")
    assert len(list((tmp_path / "game").glob("entries-*.parquet"))) == 1
    assert EmpiricalGame.load(tmp_path / "game").episodes_of("P1", "E0") == 1


def test_other_version_and_damaged_files_are_named(tmp_path) -> None:
    folder = tmp_path / "game"
    game = _build_game()
    game.record("P0", "E0", episodes=2, outcomes=_outcomes(1, 1))
    game.save(folder)
    manifest = json.loads((folder / MANIFEST).read_text())
    with pytest.raises(GameFileError, match=r"manifest\.json is missing"):
        EmpiricalGame.load(tmp_path / "nowhere")
    (folder / MANIFEST).write_text(json.dumps({**manifest, "version": 99}))
    with pytest.raises(GameFileError, match="format version 99; this skyduel reads version 1"):
        EmpiricalGame.load(folder)
    (folder / MANIFEST).write_text(json.dumps(manifest)[:-20])
    with pytest.raises(GameFileError, match="damaged \\(not valid JSON"):
        EmpiricalGame.load(folder)
    (folder / MANIFEST).write_text(json.dumps(manifest))
    entries = folder / manifest["entries_file"]
    data = bytearray(entries.read_bytes())
    data[len(data) // 2] ^= 0xFF
    entries.write_bytes(bytes(data))
    with pytest.raises(GameFileError, match="is damaged: its SHA-256 does not match"):
        EmpiricalGame.load(folder)


def test_generic_game_without_outcomes_uses_payoff_bounds() -> None:
    game = EmpiricalGame(roles=("row", "col"), scheme=None, payoff_bounds=(-2.0, 2.0))
    game.add_member(name="r", role="row")
    game.add_member(name="c", role="col")
    game.record("r", "c", episodes=1, payoff_sum=1.0)
    assert game.win_rate_array("row")[0, 0] == pytest.approx(0.75)
    assert game.win_rate_array("col")[0, 0] == pytest.approx(0.25)
    with pytest.raises(EmpiricalGameError, match="payoff_sum is required"):
        game.record("r", "c", episodes=1)


def test_meta_solvers_read_the_empirical_game() -> None:
    from skyduel.meta_solvers import MetaSolverError, get, hedge

    game = _build_game(2, 3)
    for row in ("P0", "P1"):
        for k, col in enumerate(("E0", "E1", "E2")):
            captures = 3 * k + (row == "P1")
            game.record(row, col, episodes=10, outcomes=_outcomes(captures, 10 - captures))
    probabilities = get("hedge", gamma=0.7, eta=2.0)(game, "pursuer")
    # Hedge uses the newest pursuer's (P1) win rates against each evader.
    np.testing.assert_allclose(probabilities, hedge(game.win_rates().loc["P1"].to_numpy(), 0.7, 2.0))
    assert get("hedge")(game, "evader").shape == (2,)
    assert get("nash")(game, "pursuer").sum() == pytest.approx(1.0)
    game.add_member(name="P2", role="pursuer")
    with pytest.raises(MetaSolverError, match="missing"):
        get("hedge")(game, "pursuer")
    with pytest.raises(MetaSolverError, match="missing"):
        get("nash")(game, "evader")
