"""Report figures are drawn from DataFrames, and the writer embeds them in report.md/html."""

from __future__ import annotations

import base64

import numpy as np
import pandas as pd

from skyduel.reports import (
    Report,
    ablation_figure,
    cross_method_figure,
    heatmap_figure,
    heatmaps_figure,
    markdown_table,
    mixture_figure,
    training_curves_figure,
    trajectories_figure,
    write_report,
)


def _matrix(size: int = 4) -> pd.DataFrame:
    labels = ["Pre", *[f"#{i}" for i in range(1, size)]]
    values = np.clip(0.5 + 0.15 * np.subtract.outer(np.arange(size), np.arange(size)), 0, 1)
    return pd.DataFrame(values, index=labels, columns=labels)


def test_every_figure_draws(tmp_path) -> None:
    summary = pd.DataFrame({"method": ["a", "a", "b", "b"], "metric": ["P vs APF", "balanced"] * 2,
                            "mean": [0.5, 0.4, 0.7, 0.2], "std": [0.1, np.nan, 0.0, 0.05], "seeds": 3})
    mixture = pd.DataFrame({"traj": [1.0, 0.5], "Pre": [0.0, 0.5]}, index=[0, 1])
    ablation = pd.DataFrame({"gamma": [0.5, 0.5, 0.7, 0.7], "eta": [1.0, 2.0, 1.0, 2.0],
                             "delta_vs_amspb": [0.02, -0.01, 0.03, 0.05],
                             "vs_baselines": [0.6, 0.7, 0.8, 0.9]})
    logs = pd.DataFrame({"role": ["pursuer"] * 4 + ["evader"] * 4, "generation": [0, 0, 1, 1] * 2,
                         "frames": [10, 20, 10, 20] * 2, "episode/win_rate": np.linspace(0, 1, 8)})
    steps = np.arange(5)
    rollouts = pd.DataFrame({"engagement": 0, "title": "P #1 vs E hover", "step": np.tile(steps, 2),
                             "role": ["pursuer"] * 5 + ["evader"] * 5, "x": np.r_[steps, steps * 0.5],
                             "y": np.r_[steps, -steps], "z": 1.0, "outcome": 1})
    figures = [heatmap_figure(_matrix()), heatmaps_figure({"amspbh": _matrix(), "amsdrl": _matrix(3)}),
               cross_method_figure(summary), mixture_figure({"pursuer": mixture, "evader": mixture}),
               ablation_figure(ablation), training_curves_figure(logs, "episode/win_rate"),
               trajectories_figure(rollouts)]
    for index, figure in enumerate(figures):
        path = tmp_path / f"{index}.png"
        figure.savefig(path)
        assert path.stat().st_size > 1000
    heatmap_axes = figures[1].axes
    assert [ax.get_title() for ax in heatmap_axes[:2]] == ["amspbh", "amsdrl"]


def test_generation_claim_figure_has_a_panel_per_role_and_quantity(tmp_path) -> None:
    from skyduel.reports.figures import generation_claim_figure

    rows = [{"method": method, "metric": f"{prefix} new vs earlier, gen {g}", "claim": "i", "role": role,
             "generation": g, "mean": 0.7, "low": 0.6, "high": 0.8}
            for method in ("amspbh", "amsdrl") for prefix, role in (("P", "pursuer"), ("E", "evader"))
            for g in (1, 2)]
    rows.append({"method": "amspbh", "metric": "P exploited, gen 2 agent (4M frames)", "claim": "i",
                 "role": "pursuer", "generation": 2, "mean": 0.3, "low": 0.2, "high": 0.4})
    rows.append({"method": "amspbh", "metric": "P vs APF", "claim": "ii", "role": "pursuer",
                 "generation": None, "mean": 0.5, "low": 0.4, "high": 0.6})  # not a generation: left out
    figure = generation_claim_figure(pd.DataFrame(rows))
    assert [ax.get_title() for ax in figure.axes] == ["pursuer: new member vs earlier members",
                                                      "evader: new member vs earlier members",
                                                      "pursuer: exploited (4M frames)"]
    figure.savefig(tmp_path / "generations.png")
    empty = generation_claim_figure(pd.DataFrame(rows[-1:]))
    assert [ax.get_title() for ax in empty.axes] == ["(no generations measured)"]


def test_report_writer_embeds_figures_and_tables(tmp_path) -> None:
    table = _matrix(3)
    table.attrs["name"] = "wins"
    report = Report("demo")
    report.section("Heatmap", "Some text.", ("heat", heatmap_figure(table)), table)
    write_report(report, tmp_path)
    markdown = (tmp_path / "report.md").read_text()
    html = (tmp_path / "report.html").read_text()
    assert "![heat](figures/heat.png)" in markdown and "| Pre |" in markdown
    png = (tmp_path / "figures" / "heat.png").read_bytes()
    assert base64.b64encode(png).decode() in html
    assert pd.read_csv(tmp_path / "tables" / "wins.csv", index_col=0).shape == (3, 3)


def test_markdown_table_formats_floats_and_nan() -> None:
    frame = pd.DataFrame({"a": [0.123, np.nan], "b": [1, 2]}, index=["x", "y"])
    text = markdown_table(frame)
    assert "| x | 0.12 | 1 |" in text and "| y |  | 2 |" in text
