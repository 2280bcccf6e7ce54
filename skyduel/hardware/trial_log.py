"""The per-trial log: one row per control tick (and one per safety event), written as parquet.

Columns: ``trial``, ``pursuer``, ``evader`` (policy names), ``time`` [s since the trial start], ``phase``
(preflight, takeoff, hover, engage, land, abort, event), ``step`` (policy step of the engagement, -1
elsewhere), ``outcome`` (the game's ``Outcome`` at that tick, -1 outside the engagement), ``event``
(``drone: kind: action: detail``, empty on ordinary rows), ``distance`` and ``v_close`` (estimated),
``trial_outcome`` (the final outcome name: an ``Outcome`` name, ABORTED or REFUSED) and per role
``r`` in (pursuer, evader):

- ``r_raw_t, r_raw_x, r_raw_y, r_raw_z, r_raw_qw, r_raw_qx, r_raw_qy, r_raw_qz``: newest motion-capture
  sample (receipt time, position, attitude);
- ``r_x, r_y, r_z, r_vx, r_vy, r_vz, r_qw, r_qx, r_qy, r_qz, r_wx, r_wy, r_wz``: the estimate;
- ``r_a0..r_a3``: the policy's action; ``r_cmd_wx, r_cmd_wy, r_cmd_wz, r_cmd_thrust``: the command sent
  [rad/s, N];
- ``r_battery`` [V], ``r_link_phase`` (supervisor phase), ``r_link_ok``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from skyduel.io import atomic_write_with

__all__ = ["TrialLog", "read_trial_log", "write_trial_log"]

_ROLES = ("pursuer", "evader")


class TrialLog:
    """Accumulates the rows of one trial."""

    def __init__(self, trial: int = 0, pursuer: str = "pursuer", evader: str = "evader",
                 start: float = 0.0) -> None:
        """Start an empty log for trial ``trial`` whose clock starts at ``start``."""
        self.trial, self.pursuer, self.evader, self.start = trial, pursuer, evader, float(start)
        self.rows: list[dict[str, Any]] = []

    def _base(self, time: float, phase: str) -> dict[str, Any]:
        """Columns every row has."""
        return {"trial": self.trial, "pursuer": self.pursuer, "evader": self.evader,
                "time": float(time) - self.start, "phase": phase, "step": -1, "outcome": -1, "event": ""}

    def event(self, time: float, event: Any) -> None:
        """Append a safety event row."""
        row = self._base(time, "event")
        row["event"] = f"{event.drone}: {event.kind}: {event.action.name}: {event.detail}"
        self.rows.append(row)

    def row(self, time: float, phase: str, step: int | None, outcome: Any, estimates: Mapping[str, Any],
            raw: Mapping[str, Any], commands: Mapping[str, Any], telemetry: Mapping[str, Any]) -> None:
        """Append one tick."""
        row = self._base(time, phase)
        if step is not None:
            row["step"] = int(step)
        if outcome is not None:
            row["outcome"] = int(outcome)
        for role in _ROLES:
            _add_raw(row, role, raw.get(role), self.start)
            _add_estimate(row, role, estimates.get(role))
            if role in commands:
                action, command = commands[role]
                row.update({f"{role}_a{i}": float(action[i]) for i in range(4)})
                row.update({f"{role}_cmd_{k}": float(command[i])
                            for i, k in enumerate(("wx", "wy", "wz", "thrust"))})
            status = telemetry.get(role)
            if status is not None:
                row[f"{role}_battery"] = float(status.battery_voltage)
                row[f"{role}_link_phase"] = status.phase.value
                row[f"{role}_link_ok"] = bool(status.link_ok)
        p, e = estimates.get("pursuer"), estimates.get("evader")
        if p is not None and e is not None:
            delta = e["pos"] - p["pos"]
            distance = float(np.linalg.norm(delta))
            row["distance"] = distance
            row["v_close"] = float(-(delta @ (e["vel"] - p["vel"])) / max(distance, 1e-9))
        self.rows.append(row)

    def finish(self, outcome: str) -> pd.DataFrame:
        """Return the log as a DataFrame with ``trial_outcome`` filled in."""
        frame = pd.DataFrame(self.rows)
        frame["trial_outcome"] = outcome
        return frame


def _add_raw(row: dict[str, Any], role: str, sample: Any, start: float) -> None:
    """Columns of the newest motion-capture sample."""
    if sample is None:
        return
    row[f"{role}_raw_t"] = float(sample.time) - start
    for name, value in zip(("x", "y", "z"), sample.position, strict=True):
        row[f"{role}_raw_{name}"] = float(value)
    for name, value in zip(("qw", "qx", "qy", "qz"), sample.quaternion, strict=True):
        row[f"{role}_raw_{name}"] = float(value)


def _add_estimate(row: dict[str, Any], role: str, estimate: Mapping[str, np.ndarray] | None) -> None:
    """Columns of the estimate."""
    if estimate is None:
        return
    names = {"pos": ("x", "y", "z"), "vel": ("vx", "vy", "vz"), "quat": ("qw", "qx", "qy", "qz"),
             "omega": ("wx", "wy", "wz")}
    for key, columns in names.items():
        for column, value in zip(columns, estimate[key], strict=True):
            row[f"{role}_{column}"] = float(value)


def write_trial_log(frame: pd.DataFrame, path: str | Path) -> None:
    """Write one trial's log as parquet, atomically."""
    atomic_write_with(path, lambda temporary: frame.to_parquet(temporary, index=False))


def read_trial_log(path: str | Path) -> pd.DataFrame:
    """Read a trial log written by ``write_trial_log``."""
    return pd.read_parquet(path)


