"""Cross-method evaluation: final members of several runs against each other and the handcrafted opponents.

Produces the paper's cross-method table and bars (Fig. cross-method): per run (method, seed), the final
pursuer's win rate against the other methods' final evaders (``P vs learned``), the final evader's against
the other methods' final pursuers (``E vs learned``), their minimum (``balanced``), and the handcrafted
scores ``P vs traj.``, ``P vs APF``, ``E vs FRPN``. Several runs of one method (seeds) are aggregated: mean,
worst seed and a seeded 95% bootstrap interval of the mean over seeds (``cross_method_summary``).
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from skyduel.errors import ConfigError
from skyduel.io import atomic_write_text, atomic_write_with
from skyduel.oracles.catalog import TRAJECTORY_EVADERS, TRAJECTORY_PATH_EVADERS
from skyduel.policy import Role
from skyduel.runner.members import Member, learned_name, read_member
from skyduel.runner.rundir import RunDirectory, config_differences
from skyduel.runner.store import pursuer_win_rate
from skyduel.runner.world import make_world

__all__ = ["CompareResult", "compare_runs", "cross_method_scores"]

_MARKER = "compare.json"


@dataclasses.dataclass(frozen=True)
class CompareResult:
    """Outputs of ``compare_runs``."""

    outcomes: pd.DataFrame  # counts per (pursuer, evader) with run-qualified learned names
    scores: pd.DataFrame  # method, seed, run, metric, value
    folder: Path


def _label(directory: RunDirectory, index: int) -> str:
    """Unique label of a run: method-seed (suffixed when two runs share it)."""
    return f"{directory.config.method.name}-s{directory.config.seed}-{index}"


def cross_method_scores(outcomes: pd.DataFrame, runs: pd.DataFrame) -> pd.DataFrame:
    """Per-run scores from cross-evaluation outcomes.

    ``runs`` has columns run, method, seed, pursuer, evader (the run's final member names as evaluated).
    Learned opponents are those of runs with another method (all other runs if every run has one method).
    """
    frame = outcomes.assign(win_rate=pursuer_win_rate(outcomes))
    rates = frame.pivot_table(index="pursuer", columns="evader", values="win_rate", aggfunc="mean")
    rows = []
    single_method = runs["method"].nunique() == 1
    for run in runs.itertuples(index=False):
        others = runs[(runs["run"] != run.run) if single_method else (runs["method"] != run.method)]
        scores = {}
        if not others.empty:
            scores["P vs learned"] = float(np.nanmean(rates.loc[run.pursuer, list(others["evader"])]))
            scores["E vs learned"] = float(np.nanmean(1.0 - rates.loc[list(others["pursuer"]), run.evader]))
        pursuer_rows = frame[frame["pursuer"] == run.pursuer]
        trajectories = pursuer_rows[pursuer_rows["evader"].isin(TRAJECTORY_EVADERS)]
        if not trajectories.empty:
            scores["P vs traj."] = float((pursuer_win_rate(trajectories) * trajectories["episodes"]).sum()
                                         / trajectories["episodes"].sum())
        apf = pursuer_rows[pursuer_rows["evader"] == "apf"]
        if not apf.empty:
            scores["P vs APF"] = float(apf["win_rate"].mean())
        frpn = frame[(frame["pursuer"] == "frpn") & (frame["evader"] == run.evader)]
        if not frpn.empty:
            scores["E vs FRPN"] = float(1.0 - frpn["win_rate"].mean())
        rows += [{"method": run.method, "seed": run.seed, "run": run.run, "metric": metric, "value": value}
                 for metric, value in scores.items()]
    return pd.DataFrame(rows, columns=["method", "seed", "run", "metric", "value"])


def _link_member(source: Path, target: Path) -> None:
    """Expose a run's member folder under the comparison's members root."""
    target.parent.mkdir(parents=True, exist_ok=True)
    if target.exists() or target.is_symlink():
        return
    try:
        target.symlink_to(source.resolve(), target_is_directory=True)
    except OSError:
        shutil.copytree(source, target)


def compare_runs(run_folders: Sequence[str | Path], out: str | Path, episodes: int | None = None,
                 bar: bool = False) -> CompareResult:
    """Evaluate the final members of ``run_folders`` against each other and the handcrafted opponents."""
    if len(run_folders) < 1:
        raise ConfigError("compare needs at least one run directory")
    directories = [RunDirectory.open(folder) for folder in run_folders]
    base = directories[0].config
    for directory in directories[1:]:
        different = [d for d in config_differences(base, directory.config)
                     if d.split(":")[0].startswith(("game.", "world"))]
        if different:
            raise ConfigError(f"{directory.root} was trained on another game ({'; '.join(different)})")
    out = Path(out)
    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not (out / _MARKER).is_file())):
        raise ConfigError(f"{out} exists and is not a comparison folder; refusing to overwrite it")
    members_root = out / "members"
    runs = []
    for index, directory in enumerate(directories):
        label = _label(directory, index)
        final = {}
        for role in (Role.PURSUER, Role.EVADER):
            name = learned_name(role, directory.config.generations)
            folder = directory.member_folder(role, name)
            if read_member(folder) is None:
                raise ConfigError(f"{directory.root} has no final {role.value} ({name}); "
                                  "finish the run first")
            final[role] = f"{label}.{name}"
            _link_member(folder, members_root / role.value / final[role])
        runs.append({"run": label, "method": directory.config.method.name, "seed": directory.config.seed,
                     "pursuer": final[Role.PURSUER], "evader": final[Role.EVADER],
                     "folder": str(directory.root)})
    runs_frame = pd.DataFrame(runs)
    pursuers = [Member(Role.PURSUER, run["pursuer"], "learned", 1) for run in runs]
    evaders = [Member(Role.EVADER, run["evader"], "learned", 1) for run in runs]
    handcrafted_evaders = [Member.handcrafted(Role.EVADER, name)
                           for name in (*TRAJECTORY_PATH_EVADERS, "apf")]
    pairs = [(p, e) for p in pursuers for e in [*evaders, *handcrafted_evaders]]
    pairs += [(Member.handcrafted(Role.PURSUER, "frpn"), e) for e in evaders]
    world = make_world(base, members_root, progress=bar)
    episodes = episodes or base.evaluation.final_episodes
    outcomes = world.evaluate(pairs, episodes, "evaluation", seed=base.seed)
    scores = cross_method_scores(outcomes, runs_frame)
    _write_outputs(out, outcomes, scores, runs_frame)
    return CompareResult(outcomes, scores, out)


def _write_outputs(out: Path, outcomes: pd.DataFrame, scores: pd.DataFrame, runs: pd.DataFrame) -> None:
    """Write tables, the cross-method figure and ``report.md``/``report.html``."""
    from skyduel.reports import (
        Report,
        cross_method_figure,
        cross_method_summary,
        generation_matrix,
        heatmaps_figure,
        write_report,
    )
    from skyduel.reports.tables import generation_intervals, interval_display

    atomic_write_text(out / _MARKER, json.dumps({"runs": runs.to_dict("records")}, indent=2))
    atomic_write_with(out / "outcomes.parquet", lambda path: outcomes.to_parquet(path, index=False))
    summary = cross_method_summary(scores)
    wide = summary.pivot_table(index="method", columns="metric", values="mean", sort=False)
    wide.attrs["name"] = "cross_method"
    wide.attrs["caption"] = "Per method: mean over seeds [95% interval]"
    wide.attrs["display"] = interval_display(
        wide, *(summary.pivot_table(index="method", columns="metric", values=bound, sort=False,
                                    dropna=False) for bound in ("low", "high")))
    spread = summary.set_index(["method", "metric"])[["mean", "min", "low", "high", "std", "seeds"]]
    spread.attrs["name"] = "cross_method_intervals"
    spread.attrs["caption"] = "Per method and metric: mean, worst seed, interval, spread over seeds"
    per_run = scores.pivot_table(index="run", columns="metric", values="value", sort=False)
    per_run.attrs["name"] = "cross_method_per_run"
    per_run.attrs["caption"] = "Per run"
    report = Report("skyduel cross-method comparison")
    report.section("Runs", ", ".join(f"{row.run} ({row.folder})" for row in runs.itertuples()))
    report.section("Cross-method evaluation",
                   "Win rates (higher is better) of the final pursuers and evaders under evaluation "
                   "conditions; learned = the final policies of the other methods; balanced = per-seed "
                   "minimum of P and E vs learned. Mean over seeds with its 95% bootstrap interval over "
                   "seeds (error bars and brackets; one standard deviation where a method has one seed, "
                   "dots: the worst seed).",
                   ("cross_method", cross_method_figure(summary)), wide, spread, per_run)
    matrices, intervals = {}, {}
    for row in runs.itertuples():
        path = Path(row.folder) / "game" / "outcomes.parquet"
        run_outcomes = pd.read_parquet(path) if path.is_file() else None
        matrix = generation_matrix(run_outcomes) if run_outcomes is not None else pd.DataFrame()
        if not matrix.empty:
            matrices[row.run] = matrix
            intervals[row.run] = generation_intervals(run_outcomes)
    if matrices:
        report.section("Pursuer win rate over generations, per run",
                       "Each run's own final evaluation: cell (i, j) is pursuer generation i vs evader "
                       "generation j; hatched cells have a 95% Wilson interval that crosses 0.5.",
                       ("heatmaps", heatmaps_figure(matrices, intervals)))
    write_report(report, out)
