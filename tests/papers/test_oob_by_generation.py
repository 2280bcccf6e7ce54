"""papers/amspbh/scripts/oob_by_generation.py: win rates and own flights out per member (constructed)."""

from __future__ import annotations

import pandas as pd
import pytest

from skyduel.policy import Role
from tests.papers import load_script


def _script():
    """The script as a module."""
    return load_script("oob_by_generation")


def _row(pursuer: str, evader: str, capture: int, escape: int, pursuer_oob: int, evader_oob: int,
         condition: str = "evaluation") -> dict:
    return {"pursuer": pursuer, "evader": evader, "condition": condition, "capture": capture,
            "escape": escape, "pursuer_oob": pursuer_oob, "evader_oob": evader_oob,
            "episodes": capture + escape + pursuer_oob + evader_oob}


def test_each_member_gets_its_win_rate_and_its_own_flights_out() -> None:
    outcomes = pd.DataFrame([
        _row("P-gen00", "apf", 8, 0, 2, 0), _row("P-gen01", "apf", 1, 0, 9, 0),
        _row("frpn", "apf", 9, 1, 0, 0), _row("P-gen01", "E-gen00", 10, 0, 0, 0),
        _row("P-gen00", "apf", 0, 0, 10, 0, condition="training"),  # not the evaluation: ignored
        _row("frpn", "E-gen00", 3, 2, 0, 5),
    ])
    rates, exits = _script().member_tables(outcomes, Role.PURSUER)
    assert list(rates.columns) == ["apf"]  # learned evaders are not opponents here
    assert rates.loc["P-gen00", "apf"] == pytest.approx(0.8)
    assert exits.loc["P-gen01", "apf"] == pytest.approx(0.9)
    assert exits.loc["frpn", "apf"] == 0.0
    evader_rates, evader_exits = _script().member_tables(outcomes, Role.EVADER)
    # The evader's win counts escape and the pursuer's flight out; its own flight out is evader_oob.
    assert evader_rates.loc["E-gen00", "frpn"] == pytest.approx(0.2)
    assert evader_exits.loc["E-gen00", "frpn"] == pytest.approx(0.5)
