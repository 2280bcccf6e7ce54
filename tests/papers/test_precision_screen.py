"""papers/amspbh/scripts/precision_screen.py: the written decision rule on constructed arm tables."""

from __future__ import annotations

import pandas as pd

from tests.papers import load_script
from tests.papers.screen_tables import arm_table

_COLUMNS = ("forgetting margin", "E vs frpn", "P vs hover", "P vs circle", "P vs lemniscate",
            "newest-opponent mean", "train seconds")


def _table(rows: dict[str, tuple[float, ...]]) -> pd.DataFrame:
    """An arm table (seeds, then min and mean) from per-seed values in ``_COLUMNS`` order."""
    return arm_table(_COLUMNS, rows)


_BASE = _table({"seed 0": (-0.30, 0.60, 1.0, 0.89, 0.99, 0.80, 1000.0),
                "seed 1": (-0.05, 0.95, 1.0, 0.97, 1.00, 0.85, 800.0)})
_GOOD = (("seed 0", (-0.20, 0.70, 1.0, 0.88, 0.98, 0.78, 800.0)),
         ("seed 1", (-0.10, 0.90, 0.99, 0.96, 0.97, 0.83, 650.0)))


def _variant(seed: str, column: str, value: float) -> pd.DataFrame:
    """The passing arm with one cell of one seed changed."""
    rows = {name: list(values) for name, values in _GOOD}
    rows[seed][_COLUMNS.index(column)] = value
    return _table({name: tuple(values) for name, values in rows.items()})


def test_an_arm_as_good_and_faster_passes() -> None:
    assert all(load_script("precision_screen").rule(_BASE, _table(dict(_GOOD))).values())


def test_each_condition_fails_on_its_own() -> None:
    rule = load_script("precision_screen").rule
    cases = {
        # circle: base min 0.89 is under its goal, so the floor is 0.87
        "P vs hover/circle/lemniscate min >= min(goal, base min) - 0.02": ("seed 0", "P vs circle", 0.86),
        # FRPN: base min 0.60 is under 0.80, so the floor is 0.55; mean floor 0.725
        "E vs FRPN mean >= base - 0.05, min >= min(0.80, base min) - 0.05": ("seed 0", "E vs frpn", 0.54),
        "forgetting margin mean >= base - 0.05": ("seed 1", "forgetting margin", -0.40),
        "newest-opponent mean >= base - 0.05": ("seed 1", "newest-opponent mean", 0.70),
        # each seed on its own: seed 1 at 0.90 of its baseline, though the mean ratio is under 0.85
        "train seconds <= 0.85 x base on every seed": ("seed 1", "train seconds", 720.0),
    }
    for condition, change in cases.items():
        verdict = rule(_BASE, _variant(*change))
        assert not verdict[condition], condition
        assert all(ok for name, ok in verdict.items() if name != condition), condition


def test_a_mean_drop_of_the_evader_fails_though_its_minimum_holds() -> None:
    arm = _table({"seed 0": (-0.20, 0.60, 1.0, 0.88, 0.98, 0.78, 800.0),
                  "seed 1": (-0.10, 0.80, 0.99, 0.96, 0.97, 0.83, 650.0)})   # mean 0.70 < 0.725
    verdict = load_script("precision_screen").rule(_BASE, arm)
    assert not verdict["E vs FRPN mean >= base - 0.05, min >= min(0.80, base min) - 0.05"]
