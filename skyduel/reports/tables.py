"""Report tables as pandas DataFrames, computed from a run's outcome counts, mixtures and training logs.

Every function takes DataFrames and returns one. Outcome rows: one per pursuer, evader, condition with
the counts ``capture, escape, pursuer_oob, evader_oob, episodes`` (``EmpiricalGame.entries()`` plus a
``condition`` column); mixture rows (``RunSummary.mixtures``): generation, role, opponent, probability,
win_rate.

Uncertainty: win rates carry 95% Wilson intervals from their counts (``win_rate_intervals``,
``generation_intervals``, the ``low``/``high`` columns of ``baseline_scores``), cross-method summaries
carry a seeded bootstrap interval over seeds, and ``interval_display`` renders "0.82 [0.77, 0.86]".
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping

import numpy as np
import pandas as pd

from skyduel.game.outcome import WINNING_OUTCOMES
from skyduel.oracles.catalog import TRAJECTORY_EVADERS
from skyduel.policy import Role

__all__ = [
    "baseline_scores",
    "cross_method_summary",
    "format_interval",
    "generation_intervals",
    "generation_label",
    "generation_matrix",
    "interval_display",
    "learned_generation",
    "mixture_matrix",
    "pursuer_win_rates",
    "resolved_summary",
    "summary_with_intervals",
    "triangularity",
    "win_rate_intervals",
    "win_rate_matrix",
]

_GENERATION = re.compile(r"^(?:[PE]-)?gen(\d+)$")


Generations = Mapping[str, int]
"""Generation of each learned member by name (``RunSummary.learned_generations``). The functions that
label or order learned members take one; without it they read the generation from names of the runner's
``P-gen03`` form, for frames built by hand."""


def learned_generation(name: str, generations: Generations | None = None) -> int | None:
    """Generation number of a learned member, None for handcrafted ones."""
    if generations is not None:
        return generations.get(str(name))
    match = _GENERATION.match(name)
    return int(match.group(1)) if match else None


def _generation_of(generations: Generations | None) -> Callable[[str], int | None]:
    """``learned_generation`` bound to ``generations``."""
    return lambda name: learned_generation(str(name), generations)


def generation_label(name: str, generations: Generations | None = None) -> str:
    """A learned member's label, ``Pre`` (generation 0) or ``#3``; handcrafted names stay as they are."""
    generation = learned_generation(name, generations)
    if generation is None:
        return name
    return "Pre" if generation == 0 else f"#{generation}"


def wins_of(outcomes: pd.DataFrame | pd.Series, role: Role | str) -> pd.Series:
    """Wins of ``role`` per row of outcome counts: its winning outcomes (``skyduel.game.outcome``)."""
    return sum(outcomes[outcome.name.lower()] for outcome in WINNING_OUTCOMES[Role(role)])


def pursuer_win_rates(outcomes: pd.DataFrame) -> pd.Series:
    """Pursuer win rate per row: its wins (capture or evader out of bounds, the paper's) / episodes."""
    return wins_of(outcomes, Role.PURSUER) / outcomes["episodes"].clip(lower=1)


def win_rate_matrix(outcomes: pd.DataFrame, condition: str = "evaluation") -> pd.DataFrame:
    """Pursuer win rates (rows pursuers, columns evaders) under ``condition``; NaN where not evaluated."""
    frame = outcomes[outcomes["condition"] == condition]
    return frame.assign(win_rate=pursuer_win_rates(frame)).pivot_table(
        index="pursuer", columns="evader", values="win_rate", aggfunc="mean")


def win_rate_intervals(outcomes: pd.DataFrame, condition: str = "evaluation", level: float = 0.95,
                       method: str = "wilson") -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(low, high)`` matrices shaped like ``win_rate_matrix``: binomial intervals of the pooled counts."""
    from skyduel.egta.intervals import binomial_interval

    frame = outcomes[outcomes["condition"] == condition].assign(wins=lambda f: wins_of(f, Role.PURSUER))
    pooled = frame.groupby(["pursuer", "evader"])[["wins", "episodes"]].sum().reset_index()
    low, high = binomial_interval(pooled["wins"].to_numpy(), pooled["episodes"].to_numpy(), level, method)
    pooled = pooled.assign(low=low, high=high)
    return tuple(pooled.pivot_table(index="pursuer", columns="evader", values=column, aggfunc="mean")
                 for column in ("low", "high"))  # type: ignore[return-value]


def _generation_view(matrix: pd.DataFrame, generations: Generations | None = None) -> pd.DataFrame:
    """Keep learned members ordered by generation, labelled Pre, #1, ..."""
    generation = _generation_of(generations)
    rows = sorted((n for n in matrix.index if generation(n) is not None), key=generation)
    columns = sorted((n for n in matrix.columns if generation(n) is not None), key=generation)
    result = matrix.loc[rows, columns]
    result.index = [generation_label(name, generations) for name in rows]
    result.columns = [generation_label(name, generations) for name in columns]
    result.index.name, result.columns.name = "pursuer", "evader"
    return result


def generation_matrix(outcomes: pd.DataFrame, condition: str = "evaluation",
                      generations: Generations | None = None) -> pd.DataFrame:
    """Learned pursuer generation i (rows) x learned evader generation j (columns) win rates, labelled."""
    return _generation_view(win_rate_matrix(outcomes, condition), generations)


def generation_intervals(outcomes: pd.DataFrame, condition: str = "evaluation", level: float = 0.95,
                         generations: Generations | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(low, high)`` Wilson bounds of ``generation_matrix``'s cells, labelled the same way."""
    low, high = win_rate_intervals(outcomes, condition, level)
    return _generation_view(low, generations), _generation_view(high, generations)


def format_interval(point: float, low: float, high: float, digits: int = 2) -> str:
    """Return ``"0.82 [0.77, 0.86]"`` (empty for a missing point, the point alone without bounds)."""
    if point is None or not np.isfinite(point):
        return ""
    if low is None or high is None or not (np.isfinite(low) and np.isfinite(high)):
        return f"{point:.{digits}f}"
    return f"{point:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def interval_display(points: pd.DataFrame, low: pd.DataFrame, high: pd.DataFrame,
                     digits: int = 2) -> pd.DataFrame:
    """Return a frame of ``"0.82 [0.77, 0.86]"`` strings with ``points``' labels (bounds aligned by label)."""
    low, high = low.reindex_like(points), high.reindex_like(points)
    cells = [[format_interval(p, lo, hi, digits) for p, lo, hi in zip(*rows, strict=True)]
             for rows in zip(points.to_numpy(dtype=np.float64), low.to_numpy(dtype=np.float64),
                             high.to_numpy(dtype=np.float64), strict=True)]
    return pd.DataFrame(cells, index=points.index, columns=points.columns)


def resolved_summary(points: pd.Series, low: pd.Series, high: pd.Series, threshold: float = 0.5) -> str:
    """One sentence: which entries' intervals lie above / below ``threshold`` and which still cross it."""
    above = [str(k) for k in points.index if low[k] > threshold]
    below = [str(k) for k in points.index if high[k] < threshold]
    open_ = [str(k) for k in points.index if str(k) not in above + below and np.isfinite(points[k])]

    def listed(names: list[str]) -> str:
        return ", ".join(names) if names else "none"

    return (f"Resolved above {threshold:g} (95% interval entirely above): {listed(above)}. Resolved below: "
            f"{listed(below)}. Not resolved (interval crosses {threshold:g}; more episodes needed to "
            f"tell): {listed(open_)}.")


def triangularity(matrix: pd.DataFrame) -> float:
    """Triangularity index of a generation matrix (``meta_solvers.triangularity_index``; NaN if < 2)."""
    from skyduel.meta_solvers import triangularity_index

    values = matrix.to_numpy(dtype=np.float64)
    size = min(values.shape)
    if size < 2 or not np.isfinite(values[:size, :size]).any():
        return float("nan")
    return float(triangularity_index(values[:size, :size]))


def mixture_matrix(mixtures: pd.DataFrame, role: str, generations: Generations | None = None) -> pd.DataFrame:
    """Opponent probabilities of ``role`` per generation (rows) x opponent (columns, first-seen order)."""
    frame = mixtures[mixtures["role"] == role]
    order = list(dict.fromkeys(frame["opponent"]))
    table = frame.pivot_table(index="generation", columns="opponent", values="probability",
                              aggfunc="sum").reindex(columns=order).fillna(0.0)
    table.columns = [generation_label(name, generations) for name in table.columns]
    return table


def baseline_scores(outcomes: pd.DataFrame, pursuer: str, evader: str, condition: str = "evaluation",
                    level: float = 0.95, generations: Generations | None = None) -> pd.DataFrame:
    """Win rates of one pursuer and one evader against every handcrafted opponent and each other.

    Rows: ``opponent``, ``role`` (whose win rate), ``win_rate``, ``episodes``, ``low`` and ``high`` (the
    ``level`` Wilson interval of the win rate from its counts). "P vs traj." pools the trajectory evaders
    (hover, circle, lemniscate, trajectories) by episodes.
    """
    from skyduel.egta.intervals import wilson_interval

    frame = outcomes[outcomes["condition"] == condition]
    rows = []

    def add(role: str, opponent: str, wins: float, episodes: int) -> None:
        low, high = wilson_interval(wins, episodes, level)
        rows.append({"role": role, "opponent": opponent, "win_rate": wins / max(episodes, 1),
                     "episodes": int(episodes), "low": float(low), "high": float(high)})

    versus_evaders = frame[frame["pursuer"] == pursuer]
    for _, row in versus_evaders.iterrows():
        if learned_generation(row["evader"], generations) is None:
            add("pursuer", row["evader"], wins_of(row, Role.PURSUER), row["episodes"])
    trajectories = versus_evaders[versus_evaders["evader"].isin(TRAJECTORY_EVADERS)]
    if not trajectories.empty:
        add("pursuer", "traj.", wins_of(trajectories, Role.PURSUER).sum(),
            int(trajectories["episodes"].sum()))
    for _, row in frame[frame["evader"] == evader].iterrows():
        if learned_generation(row["pursuer"], generations) is None:
            add("evader", row["pursuer"], wins_of(row, Role.EVADER), row["episodes"])
    head = frame[(frame["pursuer"] == pursuer) & (frame["evader"] == evader)]
    if not head.empty:
        row = head.iloc[0]
        add("pursuer", f"evader {generation_label(evader, generations)}", wins_of(row, Role.PURSUER),
            row["episodes"])
    return pd.DataFrame(rows, columns=["role", "opponent", "win_rate", "episodes", "low", "high"])


def cross_method_summary(scores: pd.DataFrame, level: float = 0.95, draws: int = 2000,
                         seed: int = 0) -> pd.DataFrame:
    """Mean, std, min and a bootstrap interval over seeds of per-seed scores (columns method, seed, metric,
    value).

    Adds the ``balanced`` metric: per seed, the minimum of ``P vs learned`` and ``E vs learned``
    (the paper's worst-case score of a method). Returns rows method x metric with ``mean``, ``std``,
    ``min``, ``seeds`` and ``low``/``high``: the ``level`` percentile interval of the mean over ``draws``
    seeded resamples of the seeds with replacement (NaN with a single seed: no spread to resample).
    """
    scores = scores.loc[:, ["method", "seed", "metric", "value"]]
    wide = scores.pivot_table(index=["method", "seed"], columns="metric", values="value", aggfunc="mean")
    if {"P vs learned", "E vs learned"} <= set(wide.columns):
        wide["balanced"] = wide[["P vs learned", "E vs learned"]].min(axis=1)
    long = wide.reset_index().melt(id_vars=["method", "seed"], var_name="metric", value_name="value")
    grouped = long.dropna().groupby(["method", "metric"], sort=False)["value"]
    summary = grouped.agg(["mean", "std", "min", "count"]).rename(columns={"count": "seeds"})
    rng = np.random.default_rng(seed)
    bounds = []
    for _, values in grouped:
        data = values.to_numpy(dtype=np.float64)
        if data.size < 2:
            bounds.append((np.nan, np.nan))
            continue
        means = data[rng.integers(0, data.size, size=(draws, data.size))].mean(axis=1)
        bounds.append(tuple(np.quantile(means, [(1 - level) / 2, (1 + level) / 2])))
    summary["low"] = [low for low, _ in bounds]
    summary["high"] = [high for _, high in bounds]
    return summary.reset_index()


def summary_with_intervals(summary: pd.DataFrame, digits: int = 3) -> pd.DataFrame:
    """Method x metric table of ``"mean [low, high]"`` strings from ``cross_method_summary`` rows."""
    tables = [summary.pivot_table(index="method", columns="metric", values=column, sort=False, dropna=False)
              for column in ("mean", "low", "high")]
    return interval_display(*tables, digits=digits)
