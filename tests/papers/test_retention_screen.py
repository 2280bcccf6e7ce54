"""papers/amspbh/scripts/retention_screen.py: the written decision rule on constructed arm tables."""

from __future__ import annotations

import pandas as pd

from tests.papers import load_script
from tests.papers.screen_tables import arm_table

_COLUMNS = ("forgetting margin", "E vs frpn", "P vs hover", "P vs circle", "P vs lemniscate",
            "newest-opponent mean")


def _table(rows: dict[str, tuple[float, ...]]) -> pd.DataFrame:
    """An arm table (seeds, then min and mean) from per-seed values in ``_COLUMNS`` order."""
    return arm_table(_COLUMNS, rows)


_BASE = _table({"seed 0": (-0.30, 0.60, 1.0, 0.98, 0.99, 0.80),
                "seed 1": (-0.05, 0.95, 1.0, 0.97, 1.00, 0.85)})


def test_an_arm_that_forgets_less_and_keeps_the_rest_passes() -> None:
    arm = _table({"seed 0": (-0.10, 0.85, 1.0, 0.97, 0.99, 0.78),
                  "seed 1": (-0.04, 0.94, 1.0, 0.98, 1.00, 0.83)})
    assert all(load_script("retention_screen").rule(_BASE, arm).values())


def test_each_condition_fails_on_its_own() -> None:
    rule = load_script("retention_screen").rule
    small_gain = _table({"seed 0": (-0.27, 0.62, 1.0, 0.98, 0.99, 0.80),   # min up 0.03 only
                         "seed 1": (-0.05, 0.95, 1.0, 0.97, 1.00, 0.85)})
    assert not rule(_BASE, small_gain)["forgetting min +0.05, mean not lower"]
    evader_worse = _table({"seed 0": (-0.10, 0.55, 1.0, 0.98, 0.99, 0.80),  # FRPN min 0.60 -> 0.55
                           "seed 1": (-0.04, 0.95, 1.0, 0.97, 1.00, 0.85)})
    assert not rule(_BASE, evader_worse)["E vs FRPN min and mean >= base - 0.02"]
    circle_worse = _table({"seed 0": (-0.10, 0.85, 1.0, 0.93, 0.99, 0.80),  # circle min 0.97 -> 0.93
                           "seed 1": (-0.04, 0.94, 1.0, 0.98, 1.00, 0.85)})
    assert not rule(_BASE, circle_worse)["P vs hover/circle/lemniscate min >= base - 0.02"]
    stuck = _table({"seed 0": (-0.10, 0.85, 1.0, 0.98, 0.99, 0.70),         # newest 0.825 -> 0.72
                    "seed 1": (-0.04, 0.94, 1.0, 0.98, 1.00, 0.74)})
    verdict = rule(_BASE, stuck)
    assert not verdict["newest-opponent mean >= base - 0.05"]
    assert verdict["forgetting min +0.05, mean not lower"]
