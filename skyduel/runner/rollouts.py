"""Representative engagements of a finished run for the report's top-view trajectory plots.

As in the paper's trajectory figure: the final pursuer against hover and circle evaders, the final evader
against FRPN, and the final pursuer against the final evader (those whose members exist).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from skyduel.policy import Role
from skyduel.runner.loop import GenerationLoop
from skyduel.runner.members import Member, handcrafted_role, learned_name, read_member
from skyduel.runner.world import World, step_seed

__all__ = ["ROLLOUT_COLUMNS", "representative_rollouts", "rollouts_frame"]

ROLLOUT_COLUMNS = ("engagement", "title", "step", "role", "x", "y", "z", "outcome")


def rollouts_frame(engagements: list[tuple[str, dict]]) -> pd.DataFrame:
    """Long-format table of (title, rollout) pairs: one row per engagement, step and role."""
    frames = []
    for index, (title, rollout) in enumerate(engagements):
        for role in ("pursuer", "evader"):
            path = np.asarray(rollout[role], dtype=np.float64)
            frames.append(pd.DataFrame({"engagement": index, "title": title, "step": np.arange(len(path)),
                                        "role": role, "x": path[:, 0], "y": path[:, 1], "z": path[:, 2],
                                        "outcome": int(rollout["outcome"])}))
    if not frames:
        return pd.DataFrame({column: [] for column in ROLLOUT_COLUMNS})
    return pd.concat(frames, ignore_index=True)


def representative_rollouts(loop: GenerationLoop, world: World) -> pd.DataFrame:
    """Roll out the representative engagements of the run (``evaluation.trajectory_plots`` of them)."""
    count = loop.config.evaluation.trajectory_plots
    final = loop.config.generations
    pursuer = read_member(loop.directory.member_folder(Role.PURSUER, learned_name(Role.PURSUER, final)))
    evader = read_member(loop.directory.member_folder(Role.EVADER, learned_name(Role.EVADER, final)))
    if count == 0 or pursuer is None or evader is None:
        return rollouts_frame([])
    matchups: list[tuple[Member, Member]] = []
    for name in ("hover", "circle"):
        if handcrafted_role(name) is Role.EVADER:
            matchups.append((pursuer, Member.handcrafted(Role.EVADER, name)))
    matchups.append((Member.handcrafted(Role.PURSUER, "frpn"), evader))
    matchups.append((pursuer, evader))
    engagements = []
    seed = step_seed(loop.config.seed, "report/rollouts")
    for pursuer_member, evader_member in matchups[:max(count, 1) + 1]:
        for rollout in world.rollouts(pursuer_member, evader_member, 1, seed):
            title = f"P {pursuer_member.label} vs E {evader_member.label}"
            engagements.append((title, rollout))
    return rollouts_frame(engagements)
