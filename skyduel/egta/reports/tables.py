"""Report tables as pandas DataFrames, computed from a run's outcome counts, mixtures and training logs.

Every function takes DataFrames in the run-directory formats (``game/outcomes.parquet``: one row per
pursuer, evader, condition with the counts ``capture, escape, pursuer_oob, evader_oob, episodes``;
``mixtures.parquet``: generation, role, opponent, probability, win_rate) and returns a DataFrame.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

__all__ = [
    "baseline_scores",
    "cross_method_summary",
    "generation_label",
    "generation_matrix",
    "learned_generation",
    "mixture_matrix",
    "pursuer_win_rates",
    "triangularity",
    "win_rate_matrix",
]

_GENERATION = re.compile(r"^(?:[PE]-)?gen(\d+)$")
TRAJECTORY_EVADERS = ("hover", "circle", "lemniscate", "trajectories")


def generation_label(name: str) -> str:
    """``P-gen00`` -> ``Pre``, ``E-gen03`` -> ``#3``; handcrafted names stay as they are."""
    match = _GENERATION.match(name)
    if not match:
        return name
    generation = int(match.group(1))
    return "Pre" if generation == 0 else f"#{generation}"


def learned_generation(name: str) -> int | None:
    """Generation number of a learned member name, None for handcrafted ones."""
    match = _GENERATION.match(name)
    return int(match.group(1)) if match else None


def pursuer_win_rates(outcomes: pd.DataFrame) -> pd.Series:
    """Pursuer win rate per row: (capture + evader out-of-bounds) / episodes (the paper's definition)."""
    return (outcomes["capture"] + outcomes["evader_oob"]) / outcomes["episodes"].clip(lower=1)


def win_rate_matrix(outcomes: pd.DataFrame, condition: str = "evaluation") -> pd.DataFrame:
    """Pursuer win rates (rows pursuers, columns evaders) under ``condition``; NaN where not evaluated."""
    frame = outcomes[outcomes["condition"] == condition]
    return frame.assign(win_rate=pursuer_win_rates(frame)).pivot_table(
        index="pursuer", columns="evader", values="win_rate", aggfunc="mean")


def generation_matrix(outcomes: pd.DataFrame, condition: str = "evaluation") -> pd.DataFrame:
    """Learned pursuer generation i (rows) x learned evader generation j (columns) win rates, labelled."""
    matrix = win_rate_matrix(outcomes, condition)
    rows = sorted((n for n in matrix.index if learned_generation(n) is not None), key=learned_generation)
    columns = sorted((n for n in matrix.columns if learned_generation(n) is not None), key=learned_generation)
    result = matrix.loc[rows, columns]
    result.index = [generation_label(name) for name in rows]
    result.columns = [generation_label(name) for name in columns]
    result.index.name, result.columns.name = "pursuer", "evader"
    return result


def triangularity(matrix: pd.DataFrame) -> float:
    """Triangularity index of a generation matrix (``meta_solvers.triangularity_index``; NaN if < 2)."""
    from skyduel.meta_solvers import triangularity_index

    values = matrix.to_numpy(dtype=np.float64)
    size = min(values.shape)
    if size < 2 or not np.isfinite(values[:size, :size]).any():
        return float("nan")
    return float(triangularity_index(values[:size, :size]))


def mixture_matrix(mixtures: pd.DataFrame, role: str) -> pd.DataFrame:
    """Opponent probabilities of ``role`` per generation (rows) x opponent (columns, first-seen order)."""
    frame = mixtures[mixtures["role"] == role]
    order = list(dict.fromkeys(frame["opponent"]))
    table = frame.pivot_table(index="generation", columns="opponent", values="probability",
                              aggfunc="sum").reindex(columns=order).fillna(0.0)
    table.columns = [generation_label(name) for name in table.columns]
    return table


def baseline_scores(outcomes: pd.DataFrame, pursuer: str, evader: str,
                    condition: str = "evaluation") -> pd.DataFrame:
    """Win rates of one pursuer and one evader against every handcrafted opponent and each other.

    Rows: ``opponent``, ``role`` (whose win rate), ``win_rate``, ``episodes``. "P vs traj." pools the
    trajectory evaders (hover, circle, lemniscate, trajectories) by episodes.
    """
    frame = outcomes[outcomes["condition"] == condition]
    rows = []
    versus_evaders = frame[frame["pursuer"] == pursuer]
    for _, row in versus_evaders.iterrows():
        if learned_generation(row["evader"]) is None:
            rows.append({"role": "pursuer", "opponent": row["evader"],
                         "win_rate": (row["capture"] + row["evader_oob"]) / max(row["episodes"], 1),
                         "episodes": int(row["episodes"])})
    trajectories = versus_evaders[versus_evaders["evader"].isin(TRAJECTORY_EVADERS)]
    if not trajectories.empty:
        wins = (trajectories["capture"] + trajectories["evader_oob"]).sum()
        episodes = int(trajectories["episodes"].sum())
        rows.append({"role": "pursuer", "opponent": "traj.", "win_rate": wins / episodes,
                     "episodes": episodes})
    for _, row in frame[frame["evader"] == evader].iterrows():
        if learned_generation(row["pursuer"]) is None:
            rows.append({"role": "evader", "opponent": row["pursuer"],
                         "win_rate": (row["escape"] + row["pursuer_oob"]) / max(row["episodes"], 1),
                         "episodes": int(row["episodes"])})
    head = frame[(frame["pursuer"] == pursuer) & (frame["evader"] == evader)]
    if not head.empty:
        row = head.iloc[0]
        rows.append({"role": "pursuer", "opponent": f"evader {generation_label(evader)}",
                     "win_rate": (row["capture"] + row["evader_oob"]) / max(row["episodes"], 1),
                     "episodes": int(row["episodes"])})
    return pd.DataFrame(rows, columns=["role", "opponent", "win_rate", "episodes"])


def cross_method_summary(scores: pd.DataFrame) -> pd.DataFrame:
    """Mean and standard deviation over seeds of per-seed scores (columns method, seed, metric, value).

    Adds the ``balanced`` metric: per seed, the minimum of ``P vs learned`` and ``E vs learned``
    (the paper's worst-case score of a method). Returns rows method x metric with mean, std, seeds.
    """
    scores = scores.loc[:, ["method", "seed", "metric", "value"]]
    wide = scores.pivot_table(index=["method", "seed"], columns="metric", values="value", aggfunc="mean")
    if {"P vs learned", "E vs learned"} <= set(wide.columns):
        wide["balanced"] = wide[["P vs learned", "E vs learned"]].min(axis=1)
    long = wide.reset_index().melt(id_vars=["method", "seed"], var_name="metric", value_name="value")
    summary = long.dropna().groupby(["method", "metric"], sort=False)["value"].agg(["mean", "std", "count"])
    return summary.rename(columns={"count": "seeds"}).reset_index()
