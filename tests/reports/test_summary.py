"""The report's verdict sentences follow the tables; the two trajectory-evader rows become one."""

from __future__ import annotations

import pandas as pd

from skyduel.reports.summary import evader_verdict, generations_verdict, pursuer_verdict, verdict
from skyduel.reports.writer import _merged_scores


def test_pursuer_verdict_compares_with_the_best_reference_per_evader() -> None:
    table = pd.DataFrame({"hover": [1.0, 1.0, 0.9], "circle": [0.69, 1.0, 0.88], "mean": [0.85, 1.0, 0.89]},
                         index=["P-gen02", "frpn", "mpc_pursuer"])
    text = pursuer_verdict(table, "#2")
    assert "against 1 of 2 evaders" in text
    assert "hover 1.00 (frpn 1.00)" in text and "circle 0.69 (frpn 1.00)" in text
    assert pursuer_verdict(table.iloc[:1], "#2") is None  # no reference row: nothing to compare


def test_generations_verdict_counts_later_generation_wins() -> None:
    triangle = pd.DataFrame([[0.5, 0.0, 0.0], [1.0, 0.5, 0.0], [1.0, 1.0, 0.5]],
                            index=["Pre", "#1", "#2"], columns=["Pre", "#1", "#2"])
    assert generations_verdict(triangle).startswith("Do later generations beat earlier ones? yes: in 6 of 6")
    flat = pd.DataFrame([[0.5, 0.9], [0.1, 0.5]], index=["Pre", "#1"], columns=["Pre", "#1"])
    assert "no: in 0 of 2" in generations_verdict(flat)
    assert generations_verdict(flat.iloc[:1, :1]) is None


def test_verdict_skips_questions_without_data() -> None:
    expected = "Final evader #2 escapes FRPN in 11% of games (apf 0%)."
    assert evader_verdict(0.11, "#2", {"apf": 0.0}) == expected
    assert verdict(None, "#2", None, "#2", None, None) == []


def test_trajectory_rows_are_merged_into_one_pooled_row() -> None:
    scores = pd.DataFrame({"role": ["pursuer"] * 4 + ["evader"],
                           "opponent": ["trajectories", "hover", "circle", "traj.", "frpn"],
                           "win_rate": [0.8, 1.0, 0.82, 0.81, 0.11], "episodes": [256, 256, 256, 768, 256]})
    merged = _merged_scores(scores)
    assert list(merged["opponent"]) == ["hover", "circle", "trajectory evaders (hover, circle, trajectories)",
                                        "frpn"]
    assert merged.loc[merged["opponent"].str.startswith("trajectory"), "win_rate"].item() == 0.81
