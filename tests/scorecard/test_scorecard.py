"""The scorecard plays the evaluation protocol: fixed games shared by every row, CSV round trip, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skyduel.cli import main
from skyduel.errors import ConfigError
from skyduel.oracles import make_policy
from skyduel.scorecard import compare_scorecards, read_scorecard, scorecard

QUICK_PURSUER = "tests/hardware/data/quick_pursuer.pt"


def test_reference_rows_play_the_same_games() -> None:
    # A renamed FRPN scored beside the FRPN reference: same games, deterministic actors -> identical counts.
    twin = make_policy("frpn", 8, None, 0)
    twin.name = "frpn-twin"
    card = scorecard(twin, episodes=12, pool=("hover", "circle"), references=("frpn",))
    scored = card.results[card.results["kind"] == "scored"].reset_index(drop=True)
    reference = card.results[card.results["kind"] == "reference"].reset_index(drop=True)
    columns = ["opponent", "capture", "escape", "pursuer_oob", "evader_oob"]
    assert scored[columns].equals(reference[columns])
    assert list(card.table().index) == ["frpn-twin", "frpn"]
    # FRPN captures every hover and circle evader of the paper's spawn (1.0 over 12 games each, margin 0.1).
    assert (card.results["win_rate"] >= 0.9).all()


def test_evader_scorecard_against_frpn_and_csv_round_trip(tmp_path) -> None:
    card = scorecard("hover", episodes=8, pool=("frpn",), references=("apf",))
    assert card.role.value == "evader" and card.opponents == ["frpn"]
    rates = card.table()["frpn"]
    assert rates["hover"] <= 0.1  # FRPN captures a hovering evader
    assert rates["apf"] >= rates["hover"]
    path = tmp_path / "card.csv"
    card.write_csv(path)
    again = read_scorecard(path)
    assert again.subject == "hover" and again.role is card.role
    delta = compare_scorecards(card, again)
    assert np.allclose(delta["delta"], 0.0) and len(delta) == 2


def test_learned_member_scores_like_its_evaluation() -> None:
    # The quick run's final pursuer captured 100% of 256 hover evaders; 16 games, margin 0.15.
    card = scorecard(QUICK_PURSUER, episodes=16, pool=("hover",), references=())
    assert card.role.value == "pursuer"
    assert card.table()["hover"].iloc[0] >= 0.85


def test_bad_input_names_the_problem(tmp_path) -> None:
    with pytest.raises(ConfigError, match="plays the pursuer"):
        scorecard("frpn", "evader", episodes=2)
    with pytest.raises(ConfigError, match="not a scorecard"):
        (tmp_path / "x.csv").write_text("a,b\n1,2\n")
        read_scorecard(tmp_path / "x.csv")


def test_cli_json_and_csv(tmp_path, capsys) -> None:
    path = tmp_path / "frpn.csv"
    code = main(["scorecard", "frpn", "--episodes", "4", "--pool", "hover", "--references", "--json",
                 "--csv", str(path)])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["role"] == "pursuer" and summary["table"]["frpn"]["hover"] >= 0.75
    code = main(["scorecard", "frpn", "--episodes", "4", "--pool", "hover", "--references",
                 "--compare", str(path)])
    out = capsys.readouterr().out
    assert code == 0 and "change from" in out and "frpn" in out
    assert main(["scorecard", "no_such_policy", "--episodes", "2"]) == 2
    assert "neither a file nor a known policy" in capsys.readouterr().err
