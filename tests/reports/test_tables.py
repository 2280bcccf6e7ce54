"""Report tables: win-rate matrices, generation labels, mixtures, baselines, cross-method summaries."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from skyduel.reports import (
    baseline_scores,
    cross_method_summary,
    generation_label,
    generation_matrix,
    mixture_matrix,
    triangularity,
    win_rate_matrix,
)


def _outcome_row(pursuer: str, evader: str, capture: int, escape: int, condition: str = "evaluation",
                 pursuer_oob: int = 0, evader_oob: int = 0) -> dict:
    episodes = capture + escape + pursuer_oob + evader_oob
    return {"pursuer": pursuer, "evader": evader, "condition": condition, "capture": capture,
            "escape": escape, "pursuer_oob": pursuer_oob, "evader_oob": evader_oob, "episodes": episodes}


def _build_triangle(size: int = 3) -> pd.DataFrame:
    """Outcomes where later generations of both sides always win."""
    rows = []
    for i in range(size):
        for j in range(size):
            capture = 9 if i > j else (1 if i < j else 5)
            rows.append(_outcome_row(f"P-gen{i:02d}", f"E-gen{j:02d}", capture, 10 - capture))
    rows.append(_outcome_row("P-gen02", "hover", 7, 1, evader_oob=2))
    rows.append(_outcome_row("P-gen02", "circle", 4, 6))
    rows.append(_outcome_row("frpn", "E-gen02", 2, 6, pursuer_oob=2))
    rows.append(_outcome_row("P-gen00", "E-gen00", 0, 10, condition="training"))
    return pd.DataFrame(rows)


def test_labels() -> None:
    labels = [generation_label(n) for n in ("P-gen00", "E-gen03", "gen12", "frpn")]
    assert labels == ["Pre", "#3", "#12", "frpn"]


def test_win_rate_matrix_counts_evader_out_of_bounds_as_pursuer_wins() -> None:
    matrix = win_rate_matrix(_build_triangle())
    assert matrix.loc["P-gen02", "hover"] == pytest.approx(0.9)
    assert matrix.loc["frpn", "E-gen02"] == pytest.approx(0.2)
    assert np.isnan(matrix.loc["frpn", "hover"])
    assert win_rate_matrix(_build_triangle(), "training").loc["P-gen00", "E-gen00"] == 0.0


def test_generation_matrix_is_ordered_and_triangular() -> None:
    matrix = generation_matrix(_build_triangle(3))
    assert list(matrix.index) == ["Pre", "#1", "#2"] and list(matrix.columns) == ["Pre", "#1", "#2"]
    assert matrix.loc["#2", "Pre"] == pytest.approx(0.9)
    assert triangularity(matrix) == 1.0
    assert triangularity(matrix.T) == 0.0  # the reversed pattern: earlier generations win
    assert np.isnan(triangularity(matrix.iloc[:1, :1]))


def test_mixture_matrix_keeps_first_seen_opponent_order() -> None:
    mixtures = pd.DataFrame({
        "generation": [0, 1, 1, 2, 2, 2], "role": ["pursuer"] * 6,
        "opponent": ["trajectories", "trajectories", "E-gen00", "trajectories", "E-gen00", "E-gen01"],
        "probability": [1.0, 0.4, 0.6, 0.2, 0.3, 0.5], "win_rate": np.nan, "episodes": 0})
    table = mixture_matrix(mixtures, "pursuer")
    assert list(table.columns) == ["trajectories", "Pre", "#1"]
    np.testing.assert_allclose(table.sum(axis=1), 1.0)
    assert table.loc[1, "#1"] == 0.0


def test_baseline_scores() -> None:
    scores = baseline_scores(_build_triangle(), "P-gen02", "E-gen02").set_index(["role", "opponent"])
    assert scores.loc[("pursuer", "hover"), "win_rate"] == pytest.approx(0.9)
    assert scores.loc[("pursuer", "traj."), "win_rate"] == pytest.approx((9 + 4) / 20)
    assert scores.loc[("evader", "frpn"), "win_rate"] == pytest.approx(0.8)
    assert scores.loc[("pursuer", "evader #2"), "win_rate"] == pytest.approx(0.5)


def test_cross_method_summary_balanced_is_the_per_seed_minimum() -> None:
    scores = pd.DataFrame([
        {"method": "a", "seed": 0, "metric": "P vs learned", "value": 0.8},
        {"method": "a", "seed": 0, "metric": "E vs learned", "value": 0.4},
        {"method": "a", "seed": 1, "metric": "P vs learned", "value": 0.3},
        {"method": "a", "seed": 1, "metric": "E vs learned", "value": 0.6},
    ])
    summary = cross_method_summary(scores).set_index("metric")
    assert summary.loc["balanced", "mean"] == pytest.approx(0.35)  # min per seed, then the mean
    assert summary.loc["P vs learned", "seeds"] == 2
