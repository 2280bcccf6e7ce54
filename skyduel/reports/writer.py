"""``build_report``: read a run directory, write figures, CSV tables, ``report.md`` and ``report.html``.

Reads only files of the run-directory layout (``config.toml``, ``game/outcomes.parquet``,
``mixtures.parquet``, ``members/<role>/<member>/train_log.csv``, ``report/tables/rollouts.parquet``), so
``skyduel report DIR`` can rebuild it at any time without the simulator. A run whose final evaluation is
not recorded in ``progress.json`` yet gets a *partial* report: its title says so and its first section
names the last completed step.
"""

from __future__ import annotations

import base64
import html
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from skyduel.errors import ConfigError
from skyduel.io import atomic_write_bytes, atomic_write_text, atomic_write_with
from skyduel.reports import figures, tables

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Media", "Report", "Verdict", "build_report", "load_training_logs", "markdown_table",
           "write_report"]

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
                markdown += [markdown_table(shown), ""]
                body.append(shown.to_html(float_format=lambda v: f"{v:.2f}", na_rep="", border=0))
            else:
                name, figure = item
                png = _figure_png(figure)
                atomic_write_bytes(folder / "figures" / f"{name}.png", png)
                markdown += [f"![{name}](figures/{name}.png)", ""]
                encoded = base64.b64encode(png).decode("ascii")
                body.append(f'<img alt="{html.escape(name)}" src="data:image/png;base64,{encoded}">')
    atomic_write_text(folder / "report.md", "\n".join(markdown))
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto}img{max-width:100%}"
             "table{border-collapse:collapse}td,th{padding:2px 8px;border-bottom:1px solid #ddd}"
             "figure.replay{display:inline-block;margin:4px;width:540px}figcaption{font-size:small}"
             "p.verdict{background:#f4f6fa;padding:4px 8px;border-left:4px solid #4a6fa5}")
    atomic_write_text(folder / "report.html", f"<!doctype html><html><head><meta charset='utf-8'>"
                      f"<title>{html.escape(report.title)}</title><style>{style}</style></head><body>"
                      + "\n".join(body) + "</body></html>")


def load_training_logs(root: Path) -> pd.DataFrame:
    """All members' ``train_log.csv`` stacked, with ``role`` and ``generation`` columns."""
    frames = []
    for path in sorted(Path(root).glob("members/*/*/train_log.csv")):
        member_file = path.parent / "member.json"
        if not member_file.is_file():
            continue
        member = json.loads(member_file.read_text(encoding="utf-8"))
        frame = pd.read_csv(path)
        frames.append(frame.assign(role=member["role"], generation=int(member["generation"])))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def _final_names(outcomes: pd.DataFrame, role: str) -> str | None:
    """Name of the newest learned member of ``role`` found in the outcomes."""
    names = [name for name in outcomes[role].unique() if tables.learned_generation(str(name)) is not None]
    return max(names, key=lambda name: tables.learned_generation(str(name))) if names else None


def build_report(root: str | Path, *, scorecard_episodes: int | None = None, replays: bool = True) -> Path:
    """Rebuild ``root/report`` from the run directory; return the path of ``report.md``.

    ``scorecard_episodes``: compute the final members' scorecards with that many games per opponent (cached
    in ``report/scorecard``; without it, cached scorecards are used if present). ``replays``: embed GIF
    replays of the recorded engagements (cached in ``report/replays``).
    """
    root = Path(root)
    if not (root / "config.toml").is_file():
        raise ConfigError(f"{root} is not a run directory (no config.toml)")
    config = tomllib.loads((root / "config.toml").read_text(encoding="utf-8"))
    method = config.get("method", {}).get("name", "?")
    outcomes_path = root / "game" / "outcomes.parquet"
    if not outcomes_path.is_file():
        raise ConfigError(f"{root} has no outcomes yet (game/outcomes.parquet); run it first")
    outcomes = pd.read_parquet(outcomes_path)
    notice = _partial_notice(root)
    report = Report(f"skyduel run report: {method}, seed {config.get('seed', 0)}"
                    + (" (PARTIAL: run not finished)" if notice else ""))
    if notice:
        report.section("Partial report", notice)
    from skyduel.reports import final

    cards = final.run_scorecards(root, scorecard_episodes, int(config.get("seed", 0)))
    matrix = tables.generation_matrix(outcomes, "evaluation")
    report.section("Verdict", *map(Verdict, _verdict(outcomes, cards, matrix)))
    report.section("Run", _run_summary(root, config))
    _final_section(report, outcomes, cards)
    if not matrix.empty:
        matrix.attrs["name"] = "generation_win_rates"
        low, high = tables.generation_intervals(outcomes, "evaluation")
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
    mixtures_path = root / "mixtures.parquet"
    if mixtures_path.is_file():
        mixtures = pd.read_parquet(mixtures_path)
        mixture_tables = {f"{role} training": tables.mixture_matrix(mixtures, role)
                          for role in ("pursuer", "evader") if (mixtures["role"] == role).any()}
        items: list[Any] = ["Probability of each opponent in the mixture a role trained against per "
                            "generation (0 = pretraining)."]
        items.append(("opponent_mixture", figures.mixture_figure(mixture_tables)))
        for name, table in mixture_tables.items():
            table.attrs["name"] = f"mixture_{name.split()[0]}"
            items.append(table)
        report.section("Opponent mixtures", *items)
    logs = load_training_logs(root)
    value = next((c for c in ("episode/win_rate", "win_rate") if c in logs.columns), None)
    if value is not None:
        report.section("Training curves", f"{value} during PPO training of each generation.",
                       ("training_curves", figures.training_curves_figure(logs, value)))
    rollouts_path = root / "report" / "tables" / "rollouts.parquet"
    if rollouts_path.is_file():
        rollouts = pd.read_parquet(rollouts_path)
        if not rollouts.empty:
            items = ["Top view inside the arena box (dashed); blue pursuer, red evader; lighter is earlier; "
                     "dots start, crosses end; border colour = outcome.",
                     ("trajectories", figures.trajectories_figure(rollouts, final.run_arena(root)))]
            if replays:
                items.append(f"Replays of the same engagements ({REPLAY_FPS:g} frames per second of real "
                             "time): top and side views, capture sphere around the pursuer, trails of the "
                             "last 1.5 s. `skyduel replay` renders any other game.")
                items += [Media(name, data, title) for name, data, title in
                          final.run_replays(root, rollouts, REPLAY_FPS)]
            report.section("Representative engagements", *items)
    write_report(report, root / "report")
    return root / "report" / "report.md"


def _partial_notice(root: Path) -> str | None:
    """A paragraph saying the run is unfinished (None once its final evaluation is recorded)."""
    progress_path = root / "progress.json"
    completed: list[str] = []
    if progress_path.is_file():
        completed = list(json.loads(progress_path.read_text(encoding="utf-8")).get("completed", []))
    if "final/evaluate" in completed:
        return None
    last = completed[-1] if completed else "none"
    return (f"This run is not finished: {len(completed)} steps are recorded (last: {last}), and the final "
            "evaluation has not run. The tables and figures below show only what was evaluated so far; "
            f"continue the run with `skyduel run --resume {root}`, which rebuilds this report at its end.")


def _run_summary(root: Path, config: dict[str, Any]) -> str:
    """One paragraph: method, budgets, the run's wall time and each step's own time."""
    progress_path = root / "progress.json"
    progress: dict[str, Any] = {}
    if progress_path.is_file():
        progress = json.loads(progress_path.read_text(encoding="utf-8"))
    times = progress.get("times", {})
    wall = float(progress.get("wall_seconds", 0.0)) or sum(times.values())
    steps = "; ".join(f"{step} {seconds / 60:.1f}" for step, seconds in times.items() if seconds >= 3.0)
    method = config.get("method", {})
    return (f"Method {method.get('name')} (meta-solver {method.get('meta_solver')} "
            f"{method.get('params', {})}, opponents {method.get('opponents')}); {config.get('generations')} "
            f"generations after pretraining, {config.get('frames_per_oracle'):,} frames per oracle on "
            f"{config.get('num_envs')} environments, backend {config.get('backend')}. Wall time so far "
            f"{wall / 60:.1f} min. Time of each step in minutes (the two roles of a generation train at "
            f"the same time, so these add up to more than the wall time): {steps or 'none yet'}.")


def _merged_scores(scores: pd.DataFrame) -> pd.DataFrame:
    """The baseline scores with one row for the trajectory evaders: the pooled "traj." row replaces the
    "trajectories" member's row (which it includes) and is named for what it pools."""
    opponents = scores["opponent"].astype(str)
    if (opponents == "traj.").any():
        pooled = [name for name in tables.TRAJECTORY_EVADERS if name in set(opponents)]
        scores = scores[~((scores["role"] == "pursuer") & (opponents == "trajectories"))].copy()
        scores.loc[scores["opponent"] == "traj.", "opponent"] = f"trajectory evaders ({', '.join(pooled)})"
    return scores


def _final_section(report: Report, outcomes: pd.DataFrame, cards: dict[str, Any]) -> None:
    """Final members against the handcrafted opponents and each other: scorecards, then the run's rows."""
    from skyduel.reports.final import labelled_table

    items: list[Any] = []
    if cards:
        items.append("Scorecards (`skyduel scorecard`): evaluation spawn, nominal dynamics, deterministic "
                     "actors, the same fixed games for every row; win rate of the row's role against each "
                     "opponent. Rows after the first are handcrafted references playing the same games.")
        items += [labelled_table(cards[role]) for role in ("pursuer", "evader") if role in cards]
    pursuer = _final_names(outcomes, "pursuer")
    evader = _final_names(outcomes, "evader")
    scores = tables.baseline_scores(outcomes, pursuer, evader) if pursuer and evader else pd.DataFrame()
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
        items += [f"The run's final evaluation: final pursuer {tables.generation_label(pursuer)} and evader "
                  f"{tables.generation_label(evader)} under evaluation conditions (paper's spawn, nominal "
                  "dynamics, deterministic actors); win rate of the listed role against each opponent, with "
                  "its 95% Wilson interval.", scores, resolved]
    if not cards and not scores.empty:
        items.append("No handcrafted reference rows yet: `skyduel report DIR --scorecard 256` adds the "
                     "scorecards (FRPN and MPC on the same games).")
    if items:
        report.section("Final evaluation", *items)


def _verdict(outcomes: pd.DataFrame, cards: dict[str, Any], matrix: pd.DataFrame) -> list[str]:
    """The verdict sentences from the scorecards (or the run's own final-evaluation rows) and the matrix."""
    from skyduel.reports.summary import verdict

    pursuer_name, evader_name = _final_names(outcomes, "pursuer"), _final_names(outcomes, "evader")
    pursuer_table, evader_rate, evader_refs = None, None, None
    if "pursuer" in cards:
        from skyduel.reports.final import labelled_table

        pursuer_table = labelled_table(cards["pursuer"])
    if "evader" in cards and "frpn" in cards["evader"].table().columns:
        column = cards["evader"].table()["frpn"]
        evader_rate = float(column.iloc[0])
        evader_refs = {str(name): float(value) for name, value in column.iloc[1:].items()}
    elif pursuer_name and evader_name:
        scores = tables.baseline_scores(outcomes, pursuer_name, evader_name)
        frpn = scores[(scores["role"] == "evader") & (scores["opponent"] == "frpn")]
        evader_rate = float(frpn["win_rate"].iloc[0]) if not frpn.empty else None
    lines = verdict(pursuer_table, tables.generation_label(pursuer_name or "?"), evader_rate,
                    tables.generation_label(evader_name or "?"), evader_refs, matrix)
    if pursuer_table is None and pursuer_name:
        lines.insert(0, "Final pursuer: no handcrafted reference on the same games yet (`skyduel report DIR "
                        "--scorecard 256` computes it); its own final-evaluation rows are below.")
    return lines or ["No final members evaluated yet."]
