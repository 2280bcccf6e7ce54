"""``build_report``: figures, CSV tables, ``report.md`` and ``report.html`` of a run.

A report is drawn from the run's final-evaluation ``EmpiricalGame`` and its ``RunSummary``
(``skyduel.reports.run``), so it needs no simulator and knows no run-directory layout
(``skyduel.runner.summary.write_run_report`` reads a run directory into both). A run whose final
evaluation is not finished gets a *partial* report: its title says so and its first section names the
last completed step.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from skyduel.egta import EmpiricalGame
from skyduel.io import atomic_write_bytes, atomic_write_text, atomic_write_with
from skyduel.oracles.heldout import HELDOUT_NAMES
from skyduel.reports import figures, tables
from skyduel.reports.agents import agent_items, hardened_items, hardened_verdicts
from skyduel.reports.convergence import nash_conv_items
from skyduel.reports.exploit import CachedExploit, exploit_items
from skyduel.reports.run import RunSummary
from skyduel.reports.selection import selection_items

__all__ = ["Media", "Report", "Verdict", "build_report", "markdown_table", "write_report"]

REPLAY_FPS = 10.0
"""Frame rate of the report's replays (real time; 10 fps keeps four 10 s GIFs at a few MB and ~1 min)."""


@dataclass
class Report:
    """A report under construction: titled sections of text, tables and figures."""

    title: str
    sections: list[tuple[str, list[Any]]] = field(default_factory=list)

    def section(self, heading: str, *items: Any) -> None:
        """Add a section; items are str (paragraphs), DataFrame (tables) or (name, Figure) pairs."""
        self.sections.append((heading, list(items)))


class Verdict(str):
    """A verdict sentence: a bullet in report.md, a highlighted paragraph in report.html."""

    __slots__ = ()


@dataclass(frozen=True)
class Media:
    """A file shown as an image (an animated GIF replay): written to ``folder/name``, embedded in the HTML."""

    name: str  # path under the report folder, e.g. "replays/engagement0.gif"
    data: bytes
    caption: str = ""
    mime: str = "image/gif"


def markdown_table(frame: pd.DataFrame, digits: int = 2) -> str:
    """Render a DataFrame as a GitHub markdown table (index included)."""
    frame = frame.copy()
    index_name = frame.index.name or ""
    header = [str(index_name), *map(str, frame.columns)]

    def cell(value: Any) -> str:
        if isinstance(value, float | np.floating):
            return "" if np.isnan(value) else f"{value:.{digits}f}"
        return str(value)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for index, *values in frame.itertuples(index=True, name=None):
        label = " / ".join(map(str, index)) if isinstance(index, tuple) else cell(index)
        lines.append("| " + " | ".join([label, *map(cell, values)]) + " |")
    return "\n".join(lines)


def _figure_png(figure: Figure) -> bytes:
    """PNG bytes of a figure."""
    import io

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    return buffer.getvalue()


def write_report(report: Report, folder: Path) -> None:
    """Write ``figures/*.png``, ``tables/*.csv``, ``report.md`` and ``report.html`` (figures embedded)."""
    folder = Path(folder)
    markdown = [f"# {report.title}", ""]
    body = [f"<h1>{html.escape(report.title)}</h1>"]
    table_index = 0
    for heading, items in report.sections:
        markdown += [f"## {heading}", ""]
        body.append(f"<h2>{html.escape(heading)}</h2>")
        for item in items:
            if isinstance(item, Verdict):
                markdown += [f"- {item}", ""]
                body.append(f'<p class="verdict">{html.escape(item)}</p>')
            elif isinstance(item, str):
                markdown += [item, ""]
                body.append(f"<p>{html.escape(item)}</p>")
            elif isinstance(item, Media):
                atomic_write_bytes(folder / item.name, item.data)
                markdown += [f"![{item.caption or item.name}]({item.name})", ""]
                encoded = base64.b64encode(item.data).decode("ascii")
                body.append(f'<figure class="replay"><img alt="{html.escape(item.caption or item.name)}" '
                            f'src="data:{item.mime};base64,{encoded}"><figcaption>'
                            f"{html.escape(item.caption)}</figcaption></figure>")
            elif isinstance(item, pd.DataFrame):
                table_index += 1
                name = item.attrs.get("name", f"table{table_index}")
                atomic_write_with(folder / "tables" / f"{name}.csv", lambda path, t=item: t.to_csv(path))
                shown = item.attrs.get("display", item)  # e.g. "0.82 [0.77, 0.86]" cells; CSV stays numeric
                caption = item.attrs.get("caption", "")  # tells apart tables that follow each other
                markdown += [*([f"**{caption}**", ""] if caption else []), markdown_table(shown), ""]
                table_html = shown.to_html(float_format=lambda v: f"{v:.2f}", na_rep="", border=0)
                if caption:
                    head, _, rest = table_html.partition(">")
                    table_html = f"{head}><caption>{html.escape(caption)}</caption>{rest}"
                body.append(table_html)
            else:
                name, figure = item
                png = _figure_png(figure)
                atomic_write_bytes(folder / "figures" / f"{name}.png", png)
                markdown += [f"![{name}](figures/{name}.png)", ""]
                encoded = base64.b64encode(png).decode("ascii")
                body.append(f'<img alt="{html.escape(name)}" src="data:image/png;base64,{encoded}">')
    atomic_write_text(folder / "report.md", "\n".join(markdown))
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto}img{max-width:100%}"
             "table{border-collapse:collapse;margin-bottom:1em}"
             "caption{text-align:left;font-weight:bold;padding:4px 0}"
             "td,th{padding:2px 8px;border-bottom:1px solid #ddd}"
             "figure.replay{display:inline-block;margin:4px;width:540px}figcaption{font-size:small}"
             "p.verdict{background:#f4f6fa;padding:4px 8px;border-left:4px solid #4a6fa5}")
    atomic_write_text(folder / "report.html", f"<!doctype html><html><head><meta charset='utf-8'>"
                      f"<title>{html.escape(report.title)}</title><style>{style}</style></head><body>"
                      + "\n".join(body) + "</body></html>")


def _final_names(outcomes: pd.DataFrame, role: str, generations: dict[str, int]) -> str | None:
    """Name of the newest learned member of ``role`` found in the outcomes."""
    names = [name for name in outcomes[role].unique() if str(name) in generations]
    return max(names, key=lambda name: generations[str(name)]) if names else None


def _outcomes(game: EmpiricalGame) -> pd.DataFrame:
    """The game's counts as outcome rows of the ``evaluation`` condition (the tables' input format)."""
    return game.entries().assign(condition="evaluation")


def build_report(game: EmpiricalGame, summary: RunSummary, folder: str | Path, *,
                 scorecard_episodes: int | None = None, replays: bool = True,
                 exploits: Sequence[CachedExploit] | None = None) -> Path:
    """Write the report of the run ``summary`` with final-evaluation ``game`` into ``folder``; return the
    path of ``report.md``.

    ``scorecard_episodes``: compute the final members' scorecards with that many games per opponent (cached
    in ``folder/scorecard``; without it, cached scorecards are used if present). ``replays``: embed GIF
    replays of the recorded engagements (cached in ``folder/replays``). ``exploits``: the cached exploits
    to show in an "Exploitability" section (None: no section; empty: a section saying what to run).
    """
    from skyduel.reports import final

    folder = Path(folder)
    outcomes = _outcomes(game)
    generations = summary.learned_generations
    method = summary.method
    notice = _partial_notice(summary)
    report = Report(f"skyduel run report: {method}, seed {summary.seed}"
                    + (" (PARTIAL: run not finished)" if notice else ""))
    if notice:
        report.section("Partial report", notice)
    cards = final.run_scorecards(folder / "scorecard", summary, scorecard_episodes)
    matrix = tables.generation_matrix(outcomes, "evaluation", generations)
    finals = {role: _final_names(outcomes, role, generations) for role in ("pursuer", "evader")}
    agent_verdicts, agent_section = agent_items(game, summary.agents, finals)
    verdicts = [*agent_verdicts, *hardened_verdicts(summary.hardened), *_verdict(outcomes, cards, matrix,
                                                                                 generations)]
    report.section("Verdict", *map(Verdict, verdicts))
    report.section("Run", _run_summary(summary))
    if agent_section:
        report.section("Deployable agents", *agent_section)
    if summary.hardened:
        report.section("Hardened agents", *hardened_items(game, summary.hardened))
    if exploits is not None:
        report.section("Exploitability", *exploit_items(exploits, summary.name, summary.frames_per_oracle))
    _final_section(report, outcomes, cards, generations)
    if not matrix.empty:
        matrix.attrs["name"] = "generation_win_rates"
        low, high = tables.generation_intervals(outcomes, "evaluation", generations=generations)
        matrix.attrs["display"] = tables.interval_display(matrix, low, high)
        unresolved = int(np.nansum(figures.crosses(matrix, low, high)))
        cells = int(np.isfinite(matrix.to_numpy(dtype=np.float64)).sum())
        report.section("Pursuer win rate over generations",
                       "Cell (i, j): final-evaluation win rate of pursuer generation i against evader "
                       f"generation j. Triangularity index {tables.triangularity(matrix):.2f} (fraction of "
                       "off-diagonal cells where the later generation wins; 1 = perfect triangle). "
                       f"Brackets: 95% Wilson interval; {unresolved} of {cells} "
                       "cells (hatched) have an interval that crosses 0.5, so their winner is not resolved.",
                       ("heatmap", figures.heatmap_figure(matrix, f"{method}: pursuer win rate", low, high)),
                       matrix)
    convergence = nash_conv_items(game, summary)
    if convergence:
        report.section("NashConv by generation", *convergence)
    mixtures = summary.mixtures
    if not mixtures.empty:
        mixture_tables = {f"{role} training": tables.mixture_matrix(mixtures, role, generations)
                          for role in ("pursuer", "evader") if (mixtures["role"] == role).any()}
        items: list[Any] = ["Probability of each opponent in the mixture a role trained against per "
                            "generation (0 = pretraining)."]
        items.append(("opponent_mixture", figures.mixture_figure(mixture_tables)))
        for name, table in mixture_tables.items():
            table.attrs["name"] = f"mixture_{name.split()[0]}"
            table.attrs["caption"] = f"Opponents of the {name}"
            items.append(table)
        report.section("Opponent mixtures", *items)
    logs = summary.training_logs
    value = next((c for c in ("episode/win_rate", "win_rate") if c in logs.columns), None)
    if value is not None:
        report.section("Training curves", f"{value} during PPO training of each generation.",
                       ("training_curves", figures.training_curves_figure(logs, value)))
    selection = selection_items(summary.selections, summary.members)
    if selection:
        report.section("Checkpoint selection", *selection)
    rollouts = summary.rollouts
    if not rollouts.empty:
        items = ["Top view inside the arena box (dashed); blue pursuer, red evader; lighter is earlier; "
                 "dots start, crosses end; border colour = outcome.",
                 ("trajectories", figures.trajectories_figure(rollouts, final.run_arena(summary)))]
        if replays:
            items.append(f"Replays of the same engagements ({REPLAY_FPS:g} frames per second of real "
                         "time): top and side views, capture sphere around the pursuer, trails of the "
                         "last 1.5 s. `skyduel replay` renders any other game.")
            items += [Media(name, data, title) for name, data, title in
                      final.run_replays(folder / "replays", summary, REPLAY_FPS)]
        report.section("Representative engagements", *items)
    write_report(report, folder)
    return folder / "report.md"


def _partial_notice(summary: RunSummary) -> str | None:
    """A paragraph saying the run is unfinished (None once its final evaluation is recorded)."""
    if summary.finished:
        return None
    completed = summary.completed
    last = completed[-1] if completed else "none"
    return (f"This run is not finished: {len(completed)} steps are recorded (last: {last}), and the final "
            "evaluation has not run. The tables and figures below show only what was evaluated so far; "
            f"continue the run with `{summary.resume_command}`, which rebuilds this report at its end.")


def _run_summary(summary: RunSummary) -> str:
    """One paragraph: method, budgets, the run's wall time and each step's own time."""
    steps = "; ".join(f"{step} {seconds / 60:.1f}" for step, seconds in summary.step_seconds.items()
                      if seconds >= 3.0)
    params = ", ".join(f"{key} {value}" for key, value in summary.meta_params.items())
    own = "".join(f", the {role}'s on {count}" for role, count in summary.role_num_envs.items())
    return (f"Method {summary.method} (meta-solver {summary.meta_solver}{f' ({params})' if params else ''}, "
            f"opponents {summary.opponents}); {summary.generations} generations after pretraining, "
            f"{summary.frames_per_oracle:,} frames per oracle on {summary.num_envs} environments{own}, world "
            f"{summary.world}. Wall time so far {summary.wall_seconds / 60:.1f} min. Time of each step in "
            "minutes (the two roles of a generation train at the same time, so these add up to more than "
            f"the wall time): {steps or 'none yet'}.")


def _merged_scores(scores: pd.DataFrame) -> pd.DataFrame:
    """The baseline scores with one row for the trajectory evaders: the pooled "traj." row replaces the
    "trajectories" member's row (which it includes) and is named for what it pools; held-out opponents
    are marked "(held out)"."""
    opponents = scores["opponent"].astype(str)
    if (opponents == "traj.").any():
        pooled = [name for name in tables.TRAJECTORY_EVADERS if name in set(opponents)]
        scores = scores[~((scores["role"] == "pursuer") & (opponents == "trajectories"))].copy()
        scores.loc[scores["opponent"] == "traj.", "opponent"] = f"trajectory evaders ({', '.join(pooled)})"
    heldout = scores["opponent"].astype(str).isin(HELDOUT_NAMES)  # skyduel.oracles.heldout: never trained on
    scores.loc[heldout, "opponent"] = scores.loc[heldout, "opponent"].astype(str) + " (held out)"
    return scores


def _final_section(report: Report, outcomes: pd.DataFrame, cards: dict[str, Any],
                   generations: dict[str, int]) -> None:
    """Final members against the handcrafted opponents and each other: scorecards, then the run's rows."""
    from skyduel.reports.final import labelled_table

    items: list[Any] = []
    if cards:
        items.append("Scorecards (`skyduel scorecard`): evaluation spawn, nominal dynamics, deterministic "
                     "actors, the same fixed games for every row; win rate of the row's role against each "
                     "opponent. Rows after the first are handcrafted references playing the same games.")
        items += [labelled_table(cards[role], generations) for role in ("pursuer", "evader") if role in cards]
    pursuer = _final_names(outcomes, "pursuer", generations)
    evader = _final_names(outcomes, "evader", generations)
    scores = (tables.baseline_scores(outcomes, pursuer, evader, generations=generations)
              if pursuer and evader else pd.DataFrame())
    if not scores.empty:
        scores = _merged_scores(scores).set_index(["role", "opponent"])
        scores.attrs["name"] = "final_scores"
        display = scores[["episodes"]].copy()
        display.insert(0, "win rate [95% interval]", [tables.format_interval(p, lo, hi) for p, lo, hi in
                                                      zip(scores["win_rate"], scores["low"], scores["high"],
                                                          strict=True)])
        scores.attrs["display"] = display
        labels = pd.Index([f"{role} vs {opponent}" for role, opponent in scores.index])
        resolved = tables.resolved_summary(*(pd.Series(scores[c].to_numpy(), index=labels)
                                             for c in ("win_rate", "low", "high")))
        final_pursuer, final_evader = (tables.generation_label(name, generations)
                                       for name in (pursuer, evader))
        items += [f"The run's final evaluation: final pursuer {final_pursuer} and evader {final_evader} "
                  "under evaluation conditions "
                  "(paper's spawn, nominal dynamics, deterministic actors); win rate of the listed role "
                  "against each opponent, with its 95% Wilson interval.", scores, resolved]
    if not cards and not scores.empty:
        items.append("No handcrafted reference rows yet: `skyduel report DIR --scorecard 256` adds the "
                     "scorecards (FRPN and MPC on the same games).")
    if items:
        report.section("Final evaluation", *items)


def _verdict(outcomes: pd.DataFrame, cards: dict[str, Any], matrix: pd.DataFrame,
             generations: dict[str, int]) -> list[str]:
    """The verdict sentences from the scorecards (or the run's own final-evaluation rows) and the matrix."""
    from skyduel.reports.summary import verdict

    pursuer_name = _final_names(outcomes, "pursuer", generations)
    evader_name = _final_names(outcomes, "evader", generations)
    pursuer_table, evader_rate, evader_refs = None, None, None
    if "pursuer" in cards:
        from skyduel.reports.final import labelled_table

        pursuer_table = labelled_table(cards["pursuer"], generations)
    if "evader" in cards and "frpn" in cards["evader"].table().columns:
        column = cards["evader"].table()["frpn"]
        evader_rate = float(column.iloc[0])
        evader_refs = {str(name): float(value) for name, value in column.iloc[1:].items()}
    elif pursuer_name and evader_name:
        scores = tables.baseline_scores(outcomes, pursuer_name, evader_name, generations=generations)
        frpn = scores[(scores["role"] == "evader") & (scores["opponent"] == "frpn")]
        evader_rate = float(frpn["win_rate"].iloc[0]) if not frpn.empty else None
    lines = verdict(pursuer_table, tables.generation_label(pursuer_name or "?", generations), evader_rate,
                    tables.generation_label(evader_name or "?", generations), evader_refs, matrix)
    if pursuer_table is None and pursuer_name:
        lines.insert(0, "Final pursuer: no handcrafted reference on the same games yet (`skyduel report DIR "
                        "--scorecard 256` computes it); its own final-evaluation rows are below.")
    return lines or ["No final members evaluated yet."]
