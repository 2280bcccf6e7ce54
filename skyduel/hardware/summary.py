"""``trials_summary``: the paper's "Real-world pursuit-evasion matchup summary" table from trial logs.

One row per (pursuer, evader) matchup, in order of first appearance, with the columns of the paper's table:

- ``C``, ``E``, ``P-OOB``, ``E-OOB``: trials ending in capture, timeout escape, pursuer / evader
  out-of-bounds (plus ``aborted`` and ``refused`` for trials a safety action ended or prevented);
- ``T_avg``, ``T_max``: engagement duration [s] over the trials with a game outcome;
- ``dist_avg``, ``dist_min``: per trial the smallest pursuer-evader distance [m], averaged and minimized
  over trials;
- ``vclose_C_avg``, ``vclose_C_max``: over capture trials only, the closing speed v_close [m/s] along the
  engagement (its mean over the engagement's samples and its largest sample);
- ``vP_avg``, ``vP_max``, ``vE_avg``, ``vE_max``: speed |v| [m/s] of each drone, mean and max over all
  engagement samples of the matchup;
- ``wP_avg``, ``wP_max``, ``wE_avg``, ``wE_max``: body-rate norm |omega| [rad/s], likewise.

The paper does not define the aggregation of each column; these are the readings above, stated so that
the same numbers can be recomputed from the logs.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from skyduel.hardware.trial_log import read_trial_log

__all__ = ["SUMMARY_COLUMNS", "trial_statistics", "trials_summary"]

SUMMARY_COLUMNS = ("pursuer", "evader", "trials", "C", "E", "P-OOB", "E-OOB", "aborted", "refused",
                   "T_avg", "T_max", "dist_avg", "dist_min", "vclose_C_avg", "vclose_C_max",
                   "vP_avg", "vP_max", "vE_avg", "vE_max", "wP_avg", "wP_max", "wE_avg", "wE_max")
_VELOCITY, _RATE = ("vx", "vy", "vz"), ("wx", "wy", "wz")
_OUTCOME_COLUMNS = {"CAPTURE": "C", "ESCAPE": "E", "PURSUER_OOB": "P-OOB", "EVADER_OOB": "E-OOB",
                    "ABORTED": "aborted", "REFUSED": "refused"}


def _norm(frame: pd.DataFrame, prefix: str, names: tuple[str, str, str]) -> np.ndarray:
    """Row-wise norm of three columns (NaN where missing)."""
    columns = [f"{prefix}_{name}" for name in names]
    if not all(column in frame for column in columns):
        return np.full(len(frame), np.nan)
    return np.sqrt(np.square(frame[columns].to_numpy(dtype=float)).sum(axis=1))


def trial_statistics(log: pd.DataFrame) -> dict[str, object]:
    """Per-trial figures: outcome, duration, min distance and the engagement samples of speed and rates."""
    engaged = log[log["phase"] == "engage"]
    outcome = str(log["trial_outcome"].iloc[0])
    duration = float(engaged["time"].iloc[-1] - engaged["time"].iloc[0]) if len(engaged) else np.nan
    distance = engaged["distance"].to_numpy(dtype=float) if "distance" in engaged else np.array([])
    return {
        "pursuer": str(log["pursuer"].iloc[0]), "evader": str(log["evader"].iloc[0]), "outcome": outcome,
        "T": duration if outcome in ("CAPTURE", "ESCAPE", "PURSUER_OOB", "EVADER_OOB") else np.nan,
        "dist_min": float(np.nanmin(distance)) if distance.size else np.nan,
        "v_close": engaged["v_close"].to_numpy(dtype=float) if "v_close" in engaged else np.array([]),
        "vP": _norm(engaged, "pursuer", _VELOCITY), "vE": _norm(engaged, "evader", _VELOCITY),
        "wP": _norm(engaged, "pursuer", _RATE), "wE": _norm(engaged, "evader", _RATE),
    }


def _stat(values: list[np.ndarray] | list[float], reducer: str) -> float:
    """Mean or max over concatenated samples, NaN when there are none."""
    arrays = [np.atleast_1d(np.asarray(value, dtype=float)) for value in values]
    flat = np.concatenate(arrays) if arrays else np.array([])
    flat = flat[np.isfinite(flat)]
    if flat.size == 0:
        return float("nan")
    return float({"avg": np.mean, "max": np.max, "min": np.min}[reducer](flat))


def trials_summary(logs: Iterable[pd.DataFrame | str | Path]) -> pd.DataFrame:
    """The matchup table (columns ``SUMMARY_COLUMNS``) from trial logs (frames or parquet paths)."""
    frames = (read_trial_log(log) if isinstance(log, str | Path) else log for log in logs)
    statistics = [trial_statistics(frame) for frame in frames]
    rows = []
    matchups = list(dict.fromkeys((s["pursuer"], s["evader"]) for s in statistics))
    for pursuer, evader in matchups:
        group = [s for s in statistics if (s["pursuer"], s["evader"]) == (pursuer, evader)]
        row: dict[str, object] = {"pursuer": pursuer, "evader": evader, "trials": len(group)}
        for outcome, column in _OUTCOME_COLUMNS.items():
            row[column] = sum(s["outcome"] == outcome for s in group)
        captures = [s for s in group if s["outcome"] == "CAPTURE"]
        row.update({
            "T_avg": _stat([s["T"] for s in group], "avg"), "T_max": _stat([s["T"] for s in group], "max"),
            "dist_avg": _stat([s["dist_min"] for s in group], "avg"),
            "dist_min": _stat([s["dist_min"] for s in group], "min"),
            "vclose_C_avg": _stat([s["v_close"] for s in captures], "avg"),
            "vclose_C_max": _stat([s["v_close"] for s in captures], "max"),
        })
        for key in ("vP", "vE", "wP", "wE"):
            row[f"{key}_avg"] = _stat([s[key] for s in group], "avg")
            row[f"{key}_max"] = _stat([s[key] for s in group], "max")
        rows.append(row)
    return pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
