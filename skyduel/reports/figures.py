"""Report figures as functions of DataFrames; each returns a ``matplotlib.figure.Figure`` (no pyplot state).

Heatmaps of pursuer win rate over generations (one run, or several methods side by side), cross-method
bars, the per-generation claim curves over seeds (``generation_claim_figure``), Hedge opponent-mixture
stacked bars per generation, the (gamma_h, eta_h) ablation grid relative to AMSPB, training curves, and
top-view trajectories of representative engagements.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

__all__ = [
    "PAPER_METRICS",
    "ablation_figure",
    "cross_method_figure",
    "crosses",
    "generation_claim_figure",
    "heatmap_figure",
    "heatmaps_figure",
    "mixture_figure",
    "training_curves_figure",
    "trajectories_figure",
]

PAPER_METRICS = ("P vs learned", "E vs learned", "balanced", "P vs traj.", "P vs APF", "E vs FRPN")
"""Bar order of the paper's cross-method figure: learned opponents, balanced, then handcrafted."""
_OUTCOME_NAMES = {1: "capture", 2: "escape", 3: "pursuer OOB", 4: "evader OOB"}
_OUTCOME_COLORS = {1: "tab:green", 2: "tab:gray", 3: "tab:orange", 4: "tab:purple"}


def _draw_heatmap(ax: Any, matrix: pd.DataFrame, title: str, annotate: bool = True,
                  unresolved: np.ndarray | None = None) -> Any:
    """Draw one win-rate matrix on ``ax`` and return the image; hatch the ``unresolved`` cells."""
    values = matrix.to_numpy(dtype=np.float64)
    image = ax.imshow(values, vmin=0.0, vmax=1.0, cmap="RdBu_r", origin="upper", aspect="auto")
    ax.set_xticks(range(values.shape[1]), [str(c) for c in matrix.columns], rotation=45)
    ax.set_yticks(range(values.shape[0]), [str(i) for i in matrix.index])
    ax.set_xlabel("evader generation")
    ax.set_ylabel("pursuer generation")
    ax.set_title(title)
    if unresolved is not None:
        from matplotlib.patches import Rectangle

        for row, column in np.argwhere(unresolved):
            ax.add_patch(Rectangle((column - 0.5, row - 0.5), 1.0, 1.0, fill=False, hatch="///",
                                   edgecolor="0.35", linewidth=0.0))
    if annotate and values.size <= 225:
        for (row, column), value in np.ndenumerate(values):
            if not np.isnan(value):
                ax.text(column, row, f"{value:.2f}", ha="center", va="center", fontsize=7,
                        color="white" if abs(value - 0.5) > 0.3 else "black")
    return image


def crosses(matrix: pd.DataFrame, low: pd.DataFrame | None, high: pd.DataFrame | None,
            threshold: float = 0.5) -> np.ndarray | None:
    """Boolean array of the cells whose interval ``[low, high]`` contains ``threshold`` (None: no bounds)."""
    if low is None or high is None:
        return None
    low_values = low.reindex_like(matrix).to_numpy(dtype=np.float64)
    high_values = high.reindex_like(matrix).to_numpy(dtype=np.float64)
    return (low_values <= threshold) & (high_values >= threshold)


_HATCH_NOTE = "hatched: 95% interval crosses 0.5"


def heatmap_figure(matrix: pd.DataFrame, title: str = "Pursuer win rate", low: pd.DataFrame | None = None,
                   high: pd.DataFrame | None = None) -> Figure:
    """Pursuer win-rate heatmap: cell (i, j) is pursuer generation i vs evader generation j.

    With interval bounds ``low``/``high`` (same labels), cells whose interval crosses 0.5 are hatched:
    their winner is not resolved by the episodes played.
    """
    figure = Figure(figsize=(1.0 + 0.5 * max(matrix.shape[1], 4), 0.8 + 0.45 * max(matrix.shape[0], 4)),
                    layout="constrained")
    ax = figure.add_subplot()
    unresolved = crosses(matrix, low, high)
    image = _draw_heatmap(ax, matrix, title, unresolved=unresolved)
    figure.colorbar(image, ax=ax, label="pursuer win rate")
    if unresolved is not None:
        figure.supxlabel(_HATCH_NOTE, fontsize=7)
    return figure


def heatmaps_figure(matrices: Mapping[str, pd.DataFrame],
                    intervals: Mapping[str, tuple[pd.DataFrame, pd.DataFrame]] | None = None) -> Figure:
    """Heatmaps of several methods side by side (the paper's Fig. heatmaps, one panel per method).

    ``intervals`` (name -> (low, high)) hatches each panel's cells whose interval crosses 0.5.
    """
    count = max(len(matrices), 1)
    size = max((max(m.shape) for m in matrices.values()), default=4)
    figure = Figure(figsize=(count * (1.0 + 0.45 * size), 1.0 + 0.45 * size), layout="constrained")
    axes = figure.subplots(1, count, squeeze=False)[0]
    image = None
    intervals = intervals or {}
    for ax, (name, matrix) in zip(axes, matrices.items(), strict=False):
        low, high = intervals.get(name, (None, None))
        image = _draw_heatmap(ax, matrix, name, unresolved=crosses(matrix, low, high))
    if image is not None:
        figure.colorbar(image, ax=list(axes), label="pursuer win rate")
    if intervals:
        figure.supxlabel(_HATCH_NOTE, fontsize=7)
    return figure


def cross_method_figure(summary: pd.DataFrame, metrics: Sequence[str] | None = None) -> Figure:
    """Grouped bars of win rate per metric and method (``cross_method_summary`` rows) with error bars.

    Error bars span the ``low``/``high`` interval (bootstrap over seeds) where the summary has one, else
    one standard deviation; a dot marks each method's minimum over seeds.
    """
    present = list(dict.fromkeys(summary["metric"]))
    ordered = [m for m in PAPER_METRICS if m in present] + [m for m in present if m not in PAPER_METRICS]
    metrics = list(metrics or ordered)
    methods = list(dict.fromkeys(summary["method"]))
    figure = Figure(figsize=(1.5 + 1.2 * len(metrics), 3.2), layout="constrained")
    ax = figure.add_subplot()
    width = 0.8 / max(len(methods), 1)
    for index, method in enumerate(methods):
        rows = summary[summary["method"] == method].set_index("metric").reindex(metrics)
        positions = np.arange(len(metrics)) + (index - (len(methods) - 1) / 2) * width
        mean = rows["mean"].to_numpy(dtype=np.float64)
        spread = rows["std"].to_numpy(dtype=np.float64) if "std" in rows else np.zeros(len(metrics))
        errors = np.vstack([spread, spread])
        if {"low", "high"} <= set(rows.columns):
            bootstrap = np.vstack([mean - rows["low"].to_numpy(dtype=np.float64),
                                   rows["high"].to_numpy(dtype=np.float64) - mean])
            errors = np.where(np.isfinite(bootstrap), np.clip(bootstrap, 0.0, None), errors)
        bars = ax.bar(positions, np.nan_to_num(mean), width, yerr=np.nan_to_num(errors), label=method,
                      capsize=2)
        if "min" in rows and rows["seeds"].fillna(0).max() > 1:
            ax.plot(positions, rows["min"].to_numpy(dtype=np.float64), "o", markersize=3,
                    color=bars.patches[0].get_facecolor() if bars.patches else "black",
                    markeredgecolor="black", markeredgewidth=0.5)
    ax.set_xticks(range(len(metrics)), metrics, rotation=20)
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel("win rate")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return figure


def mixture_figure(tables: Mapping[str, pd.DataFrame]) -> Figure:
    """Stacked bars of the opponent mixture per generation, one panel per role (``mixture_matrix`` output)."""
    count = max(len(tables), 1)
    figure = Figure(figsize=(5.0 * count, 3.4), layout="constrained")
    axes = figure.subplots(1, count, squeeze=False)[0]
    colormap = _colormap_for(max((t.shape[1] for t in tables.values()), default=1))
    for ax, (title, table) in zip(axes, tables.items(), strict=False):
        bottom = np.zeros(len(table))
        for index, column in enumerate(table.columns):
            values = table[column].to_numpy(dtype=np.float64)
            ax.bar([str(g) for g in table.index], values, bottom=bottom, label=str(column),
                   color=colormap[index])
            bottom += values
        ax.set_title(title)
        ax.set_xlabel("generation")
        ax.set_ylabel("opponent probability")
        ax.set_ylim(0.0, 1.0)
        ax.legend(fontsize=7, ncol=2, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return figure


def _colormap_for(count: int) -> list[Any]:
    """``count`` distinguishable colours."""
    from matplotlib import colormaps

    palette = colormaps["tab20" if count > 10 else "tab10"]
    return [palette(index % palette.N) for index in range(max(count, 1))]


def ablation_figure(ablation: pd.DataFrame, baselines_title: str = "win rate vs handcrafted") -> Figure:
    """Ablation grid over (gamma_h, eta_h): left, win-rate change vs AMSPB; right, win rate vs baselines.

    ``ablation`` has columns ``gamma``, ``eta``, ``delta_vs_amspb`` and ``vs_baselines``; with ``low``,
    ``high`` and ``seeds`` (``skyduel.reports.ablation.ablation_estimates``) each left cell also shows its
    interval and number of seeds. ``baselines_title`` titles the right panel (say which runs it averages
    when the left one also holds seeds from elsewhere).
    """
    figure = Figure(figsize=(9.0, 3.6), layout="constrained")
    left, right = figure.subplots(1, 2)
    for ax, column, title, cmap, limits in (
            (left, "delta_vs_amspb", "win-rate change vs AMSPB", "RdBu_r", None),
            (right, "vs_baselines", baselines_title, "viridis", (0.0, 1.0))):
        grid = ablation.pivot_table(index="gamma", columns="eta", values=column, aggfunc="mean")
        values = grid.to_numpy(dtype=np.float64)
        if limits is None:
            bound = float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 1.0
            limits = (-max(bound, 1e-6), max(bound, 1e-6))
        image = ax.imshow(values, cmap=cmap, vmin=limits[0], vmax=limits[1], origin="lower", aspect="auto")
        ax.set_xticks(range(grid.shape[1]), [f"{v:g}" for v in grid.columns])
        ax.set_yticks(range(grid.shape[0]), [f"{v:g}" for v in grid.index])
        ax.set_xlabel(r"$\eta_h$")
        ax.set_ylabel(r"$\gamma_h$")
        ax.set_title(title)
        labels = _ablation_labels(ablation, grid, column)
        for (row, col), value in np.ndenumerate(values):
            if not np.isnan(value):
                ax.text(col, row, labels[row][col], ha="center", va="center", fontsize=7)
        figure.colorbar(image, ax=ax)
    return figure


def _ablation_labels(ablation: pd.DataFrame, grid: pd.DataFrame, column: str) -> list[list[str]]:
    """Each cell's text: the value, and for the head-to-head its interval and seeds where given."""
    labels = []
    for gamma in grid.index:
        row = []
        for eta in grid.columns:
            value = grid.loc[gamma, eta]
            if column != "delta_vs_amspb":
                row.append(f"{value:.2f}")
                continue
            text = f"{value:+.2f}"
            point = ablation[(ablation["gamma"] == gamma) & (ablation["eta"] == eta)]
            if {"low", "high", "seeds"} <= set(ablation.columns) and len(point) == 1:
                low, high, seeds = point[["low", "high", "seeds"]].iloc[0]
                text += f"\n[{low:+.2f}, {high:+.2f}]\n{int(seeds)} seed{'s' if seeds != 1 else ''}"
            row.append(text)
        labels.append(row)
    return labels


def generation_claim_figure(estimates: pd.DataFrame) -> Figure:
    """Per generation and method, the mean over seeds with its interval as error bars: one panel per role
    and measured quantity (``skyduel.reports.claims.estimates_frame`` rows of claim (i) that carry a
    generation: the new member against the earlier ones, and exploiter win rates where cached, members as
    lines and the final deployable agent as a square).

    The new-member panels mark 0.5 (beating the earlier population); an exploitability panel falls where
    later generations are harder to exploit.
    """
    rows = estimates[(estimates["claim"] == "i") & estimates["generation"].notna()].copy()
    panels, kinds = [], []
    for role, metric in zip(rows["role"], rows["metric"], strict=True):
        exploited = re.match(r"^[PE] exploited, gen \d+ (member|agent) \((.+)\)$", str(metric))
        panels.append(f"{role}: exploited ({exploited.group(2)})" if exploited
                      else f"{role}: new member vs earlier members")
        kinds.append(exploited.group(1) if exploited else "member")
    rows["panel"], rows["kind"] = panels, kinds
    order = sorted(dict.fromkeys(rows["panel"]), key=lambda panel: "exploited" in panel)  # stable
    order = order or ["(no generations measured)"]
    figure = Figure(figsize=(4.2 * len(order), 3.2), layout="constrained")
    axes = figure.subplots(1, len(order), squeeze=False)[0]
    methods = list(dict.fromkeys(rows["method"]))
    colors = {method: f"C{index % 10}" for index, method in enumerate(methods)}
    for ax, panel in zip(axes, order, strict=True):
        frame = rows[rows["panel"] == panel]
        for index, method in enumerate(methods):
            for kind, marker, style in (("member", "o", "-"), ("agent", "s", "none")):
                line = frame[(frame["method"] == method) & (frame["kind"] == kind)].sort_values("generation")
                if line.empty:
                    continue
                offset = (index - (len(methods) - 1) / 2) * 0.06
                x = line["generation"].to_numpy(dtype=np.float64) + offset
                mean = line["mean"].to_numpy(dtype=np.float64)
                errors = np.vstack([mean - line["low"].to_numpy(dtype=np.float64),
                                    line["high"].to_numpy(dtype=np.float64) - mean])
                ax.errorbar(x, mean, yerr=np.clip(np.nan_to_num(errors), 0.0, None), marker=marker,
                            markersize=3.5, capsize=2, linestyle=style, color=colors[method],
                            label=method if kind == "member" else f"{method} agent")
        if "new member" in panel:
            ax.axhline(0.5, color="gray", linestyle="--", linewidth=0.8)
        ax.set_title(panel, fontsize=9)
        ax.set_xlabel("generation")
        ax.set_ylabel("win rate")
        ax.set_ylim(-0.02, 1.02)
        generations = sorted({int(g) for g in frame["generation"]})
        if generations:
            ax.set_xticks(generations)
            ax.set_xlim(generations[0] - 0.5, generations[-1] + 0.5)
        ax.grid(alpha=0.3)
        if not frame.empty:
            ax.legend(fontsize=7)
    return figure


def training_curves_figure(logs: pd.DataFrame, value: str = "win_rate") -> Figure:
    """Training curves: ``value`` over cumulative frames, one line per role, generation boundaries marked.

    ``logs`` has columns ``role``, ``generation``, ``frames`` (within the generation) and ``value``.
    """
    figure = Figure(figsize=(7.0, 3.2), layout="constrained")
    ax = figure.add_subplot()
    for role, frame in logs.groupby("role", sort=False):
        frame = frame.sort_values(["generation", "frames"])
        offsets = frame.groupby("generation")["frames"].max().cumsum().shift(fill_value=0)
        total = frame["frames"] + frame["generation"].map(offsets)
        ax.plot(total.to_numpy(), frame[value].to_numpy(), label=str(role))
    ax.set_xlabel("frames (cumulative over generations)")
    ax.set_ylabel(value.replace("_", " "))
    ax.grid(alpha=0.3)
    ax.legend()
    return figure


def trajectories_figure(rollouts: pd.DataFrame, arena: Any | None = None) -> Figure:
    """Top-view (x, y) trajectories inside the arena box, one panel per engagement, border = outcome.

    ``rollouts`` has columns ``engagement``, ``title``, ``step``, ``role``, ``x``, ``y``, ``outcome``;
    ``arena`` is a ``replay.Arena`` (default: the paper's 4 x 5 x 2 m box). The limits are the arena's
    (a little beyond), so a drone leaving it shows. Lighter colours are earlier positions; dots mark
    starts and crosses ends, as in the paper's figure.
    """
    from skyduel.reports.replay import Arena, draw_arena

    arena = arena or Arena()
    engagements = list(dict.fromkeys(rollouts["engagement"]))
    count = max(len(engagements), 1)
    figure = Figure(figsize=(2.8 * count, 3.4), layout="constrained")
    axes = figure.subplots(1, count, squeeze=False)[0]
    beyond = 0.15  # margin around the box, widened to show a drone that left it
    if not rollouts.empty:
        xy = rollouts[["x", "y"]].to_numpy(dtype=np.float64)
        low, high = np.asarray(arena.low[:2]), np.asarray(arena.high[:2])
        outside = np.r_[low - xy.min(axis=0), xy.max(axis=0) - high]
        beyond = max(beyond, float(np.nanmax(outside)) + 0.1)
    for ax, engagement in zip(axes, engagements, strict=False):
        draw_arena(ax, arena, (0, 1), margin=beyond)
        frame = rollouts[rollouts["engagement"] == engagement]
        for role, cmap in (("pursuer", "Blues"), ("evader", "Reds")):
            path = frame[frame["role"] == role].sort_values("step")
            if path.empty:
                continue
            shade = np.linspace(0.3, 1.0, len(path))
            ax.scatter(path["x"], path["y"], c=shade, cmap=cmap, vmin=0.0, vmax=1.0, s=3)
            start, end = ("blue", "navy") if role == "pursuer" else ("red", "darkred")
            ax.plot(path["x"].iloc[0], path["y"].iloc[0], "o", color=start)
            ax.plot(path["x"].iloc[-1], path["y"].iloc[-1], "x", color=end)
        outcome = int(frame["outcome"].iloc[0])
        for spine in ax.spines.values():
            spine.set_edgecolor(_OUTCOME_COLORS.get(outcome, "black"))
            spine.set_linewidth(2.5)
        ax.set_title(f"{frame['title'].iloc[0]}\n{_OUTCOME_NAMES.get(outcome, 'running')}", fontsize=8)
    return figure
