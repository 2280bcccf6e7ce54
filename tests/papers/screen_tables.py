"""Constructed arm tables for the screen scripts' rule tests (retention, precision)."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd


def arm_table(columns: Sequence[str], rows: dict[str, tuple[float, ...]]) -> pd.DataFrame:
    """An arm table as the screen scripts build it: one row per seed (values in ``columns`` order), then
    min and mean."""
    table = pd.DataFrame({seed: dict(zip(columns, values, strict=True)) for seed, values in rows.items()}).T
    seeds = len(rows)
    table.loc["min"] = table.iloc[:seeds].min()
    table.loc["mean"] = table.iloc[:seeds].mean()
    return table
