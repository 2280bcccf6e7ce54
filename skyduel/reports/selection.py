"""Checkpoint selection inside each best response: how every scored checkpoint did against each opponent.

A PPO best response is trained in ``selection_points`` segments, and each segment's checkpoint is scored
against every opponent of its mixture before one is kept (``skyduel.oracles.ppo.selection``). The record
of that scoring (``policy.pt`` metadata ``selection``, read by ``skyduel.runner.summary``) shows what the
final evaluation cannot: whether a member lost an old opponent while it learned a new one, and how far its
win rate against one fixed opponent swings from one checkpoint to the next. Quick-scale runs show swings
of 0.5 and more between checkpoints 250k frames apart, which is why a kept checkpoint can forget an
opponent its warm start beat.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from skyduel.reports.run import RunMember

__all__ = ["SELECTION_COLUMNS", "selection_figure", "selection_frame", "selection_items", "selection_spread"]

SELECTION_COLUMNS = ("member", "role", "generation", "checkpoint", "frames", "opponent", "win_rate", "kept")
"""Columns of ``selection_frame``: one row per (member, scored checkpoint, opponent)."""


def selection_frame(records: Mapping[str, Mapping[str, Any]], members: Sequence[RunMember]) -> pd.DataFrame:
    """The per-opponent scores of every scored checkpoint of the ``members`` that have a record.

    ``records`` maps a member's name to its selection record (``frames`` of the kept checkpoint and
    ``candidates``: each checkpoint's ``frames`` and ``opponents``, the win rate of the member's role
    against each). Records without per-opponent scores (the plain ``mixture`` rule) give no rows, nor does
    an opponent that drew no game at a checkpoint.
    """
    rows = []
    for member in members:
        record = records.get(member.name)
        if not record:
            continue
        kept_frames = record.get("frames")
        for index, candidate in enumerate(record.get("candidates", ())):
            for opponent, rate in (candidate.get("opponents") or {}).items():
                if rate is None or not np.isfinite(rate):  # the opponent drew no game at this checkpoint
                    continue
                rows.append((member.name, member.role, int(member.generation), index,
                             int(candidate["frames"]), str(opponent), float(rate),
                             candidate["frames"] == kept_frames))
    frame = pd.DataFrame(rows, columns=list(SELECTION_COLUMNS))
    return frame.astype({"generation": np.int64, "checkpoint": np.int64, "frames": np.int64, "kept": bool})


def selection_spread(frame: pd.DataFrame) -> pd.DataFrame:
    """Per (member, opponent): the first and the kept checkpoint's win rate, the lowest and the highest, and
    the largest change between two consecutive checkpoints."""
    if frame.empty:
        return pd.DataFrame(columns=["first", "kept", "min", "max", "largest step"])

    def summarize(group: pd.DataFrame) -> pd.Series:
        ordered = group.sort_values("checkpoint")
        rates = ordered["win_rate"].to_numpy()
        kept = ordered.loc[ordered["kept"], "win_rate"]
        step = float(np.abs(np.diff(rates)).max()) if rates.size > 1 else float("nan")
        return pd.Series({"first": rates[0], "kept": float(kept.iloc[0]) if len(kept) else float("nan"),
                          "min": rates.min(), "max": rates.max(), "largest step": step})

    order = list(dict.fromkeys(frame["member"]))
    groups = frame.groupby(["member", "opponent"], sort=False)[["checkpoint", "win_rate", "kept"]]
    spread = groups.apply(summarize)
    return spread.reindex(order, level="member")


def selection_figure(frame: pd.DataFrame) -> Figure:
    """One panel per member: each opponent's checkpoint win rate over the frames, the kept one marked."""
    members = list(dict.fromkeys(frame["member"]))
    columns = min(3, len(members))
    rows = -(-len(members) // columns)
    figure = Figure(figsize=(3.6 * columns, 2.6 * rows), layout="constrained")
    axes = np.atleast_1d(figure.subplots(rows, columns, sharey=True, squeeze=False)).ravel()
    for ax, member in zip(axes, members, strict=False):
        part = frame[frame["member"] == member]
        for opponent, scores in part.groupby("opponent", sort=False):
            scores = scores.sort_values("frames")
            ax.plot(scores["frames"].to_numpy() / 1e6, scores["win_rate"].to_numpy(), marker=".",
                    label=opponent)
        kept = part.loc[part["kept"], "frames"]
        if len(kept):
            ax.axvline(float(kept.iloc[0]) / 1e6, color="black", linestyle="--", linewidth=1)
        ax.set_title(f"{member} ({part['role'].iloc[0]})", fontsize="medium")
        ax.set_xlabel("frames [M]")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small")
    for ax in axes[len(members):]:
        ax.set_visible(False)
    axes[0].set_ylabel("win rate at selection")
    return figure


def selection_items(records: Mapping[str, Mapping[str, Any]], members: Sequence[RunMember]) -> list[Any]:
    """The report's "Checkpoint selection" section (empty when no member carries per-opponent scores)."""
    frame = selection_frame(records, members)
    if frame.empty:
        return []
    spread = selection_spread(frame)
    spread.attrs["name"] = "selection_spread"
    spread.attrs["caption"] = "Each member's checkpoints against each opponent of its mixture"
    findings = ""
    if spread["largest step"].notna().any():  # some member scored two checkpoints or more
        step = spread["largest step"].idxmax()
        findings = (f"Largest step between consecutive checkpoints: {step[0]} against {step[1]}, "
                    f"{spread.loc[step, 'largest step']:.2f} (its checkpoints range over "
                    f"{spread.loc[step, 'min']:.2f}-{spread.loc[step, 'max']:.2f}). ")
    loss = (spread["first"] - spread["kept"]).idxmax()
    lost = spread.loc[loss, "first"] - spread.loc[loss, "kept"]
    findings += (f"Largest loss from the first checkpoint to the kept one: {loss[0]} against {loss[1]}, "
                 f"{spread.loc[loss, 'first']:.2f} -> {spread.loc[loss, 'kept']:.2f}." if lost > 0 else
                 "No member's kept checkpoint does worse against an opponent than its first did.")
    return [("Each best response scored its checkpoints against every opponent of its training mixture "
             "(averaged over the training and evaluation spawn, each opponent on its share of the selection "
             "games) and "
             "kept one (dashed line; rule and tolerance in the run's config). Win rates are the member's "
             "role's. A member that beat an opponent at its first checkpoint and not at the kept one lost "
             "it while it trained; large steps between consecutive checkpoints mean the policy's play "
             "against a fixed opponent is not settled within the best response's budget. "
             + findings),
            ("checkpoint_selection", selection_figure(frame)), spread]
