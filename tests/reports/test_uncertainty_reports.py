"""Reports carry intervals: table cells "0.82 [0.77, 0.86]", hatched unresolved cells, error bars."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.container import ErrorbarContainer
from matplotlib.patches import Rectangle

from skyduel.egta.intervals import wilson_interval
from skyduel.reports import (
    Report,
    baseline_scores,
    cross_method_figure,
    cross_method_summary,
    generation_matrix,
    heatmap_figure,
    heatmaps_figure,
    write_report,
)
from skyduel.reports.tables import (
    format_interval,
    generation_intervals,
    interval_display,
    resolved_summary,
)


def _row(pursuer: str, evader: str, capture: int, escape: int) -> dict:
    return {"pursuer": pursuer, "evader": evader, "condition": "evaluation", "capture": capture,
            "escape": escape, "pursuer_oob": 0, "evader_oob": 0, "episodes": capture + escape}


def _outcomes() -> pd.DataFrame:
    """Two generations; P-gen01 vs E-gen01 is a near coin flip over 20 games (unresolved)."""
    return pd.DataFrame([_row("P-gen00", "E-gen00", 10, 90), _row("P-gen00", "E-gen01", 2, 98),
                         _row("P-gen01", "E-gen00", 95, 5), _row("P-gen01", "E-gen01", 11, 9),
                         _row("P-gen01", "hover", 82, 18), _row("frpn", "E-gen01", 30, 70)])


def test_baseline_scores_carry_wilson_bounds_and_the_resolved_sentence_names_them() -> None:
    """final_scores rows get low/high from their counts; the summary splits resolved from open ones."""
    scores = baseline_scores(_outcomes(), "P-gen01", "E-gen01")
    hover = scores[scores["opponent"] == "hover"].iloc[0]
    assert (hover["low"], hover["high"]) == pytest.approx(tuple(map(float, wilson_interval(82, 100))))
    assert format_interval(hover["win_rate"], hover["low"], hover["high"]) == "0.82 [0.73, 0.88]"
    labels = [f"{r} vs {o}" for r, o in zip(scores["role"], scores["opponent"], strict=True)]
    text = resolved_summary(*(pd.Series(scores[c].to_numpy(), index=labels) for c in ("win_rate", "low",
                                                                                       "high")))
    assert "entirely above): pursuer vs hover, pursuer vs traj., evader vs frpn." in text
    assert text.endswith("tell): pursuer vs evader #1.")


def test_generation_heatmap_hatches_cells_whose_interval_crosses_one_half() -> None:
    """Exactly the coin-flip cell is hatched; without bounds nothing is."""
    outcomes = _outcomes()
    matrix = generation_matrix(outcomes)
    low, high = generation_intervals(outcomes)
    display = interval_display(matrix, low, high)
    assert display.loc["#1", "#1"] == format_interval(0.55, *map(float, wilson_interval(11, 20)))

    def hatched(figure) -> int:
        return sum(isinstance(p, Rectangle) and p.get_hatch() == "///" for ax in figure.axes
                   for p in ax.patches)

    assert hatched(heatmap_figure(matrix, "t", low, high)) == 1
    assert hatched(heatmap_figure(matrix)) == 0
    assert hatched(heatmaps_figure({"a": matrix, "b": matrix}, {"a": (low, high)})) == 1


def test_cross_method_summary_bootstraps_over_seeds_and_the_bars_show_it() -> None:
    """mean, min and a seeded interval over seeds; one seed gives no interval; bars use the interval."""
    scores = pd.DataFrame({"method": ["a"] * 6 + ["b"] * 2, "seed": [0, 0, 1, 1, 2, 2, 0, 0],
                           "metric": ["P vs learned", "E vs learned"] * 4,
                           "value": [0.6, 0.4, 0.7, 0.5, 0.8, 0.3, 0.9, 0.2]})
    summary = cross_method_summary(scores, seed=1).set_index(["method", "metric"])
    row = summary.loc[("a", "P vs learned")]
    assert (row["mean"], row["min"], row["seeds"]) == pytest.approx((0.7, 0.6, 3))
    assert 0.6 - 1e-9 <= row["low"] < 0.7 < row["high"] <= 0.8 + 1e-9
    assert summary.loc[("a", "balanced"), "mean"] == pytest.approx(0.4)
    assert np.isnan(summary.loc[("b", "P vs learned"), "low"])
    assert cross_method_summary(scores, seed=1).equals(cross_method_summary(scores, seed=1))
    figure = cross_method_figure(summary.reset_index())
    errorbars = [c for c in figure.axes[0].containers if isinstance(c, ErrorbarContainer)]
    lower, upper = errorbars[0].lines[2][0].get_segments()[0][:, 1]  # method "a", first metric
    assert (lower, upper) == pytest.approx((row["low"], row["high"]))


def test_writer_renders_the_display_frame_and_keeps_numbers_in_the_csv(tmp_path) -> None:
    """A table with a display frame shows "p [lo, hi]" in md/html; its CSV keeps numeric bounds."""
    scores = baseline_scores(_outcomes(), "P-gen01", "E-gen01").set_index(["role", "opponent"])
    scores.attrs["name"] = "final_scores"
    scores.attrs["display"] = pd.DataFrame({"win rate": ["0.82 [0.73, 0.88]"] * len(scores)},
                                           index=scores.index)
    report = Report("t")
    report.section("Final", scores)
    write_report(report, tmp_path)
    csv = pd.read_csv(tmp_path / "tables" / "final_scores.csv")
    assert {"low", "high"} <= set(csv.columns) and (csv["low"] <= csv["win_rate"]).all()
    assert "0.82 [0.73, 0.88]" in (tmp_path / "report.md").read_text()
    assert "0.82 [0.73, 0.88]" in (tmp_path / "report.html").read_text()


def test_summary_with_intervals_formats_mean_and_bootstrap_bounds() -> None:
    """The compare table prints "mean [low, high]", and the mean alone for a single seed."""
    from skyduel.reports.tables import summary_with_intervals

    scores = pd.DataFrame({"method": ["a", "a", "b"], "seed": [0, 1, 0], "metric": "P vs APF",
                           "value": [0.5, 0.7, 0.9]})
    table = summary_with_intervals(cross_method_summary(scores, seed=0))
    assert table.loc["a", "P vs APF"].startswith("0.600 [0.500, 0.70")
    assert table.loc["b", "P vs APF"] == "0.900"
