"""The report's simulated parts: scorecards of a run's final members and replays of its engagements.

Both are cached in the report folder (``scorecard/<role>.csv``, ``replays/engagement<k>.gif``), so a report
rebuilt later reads them instead of simulating again. Scorecards are computed only when asked for
(``build_report(..., scorecard_episodes=N)`` or ``skyduel report DIR --scorecard N``): the MPC rows play
every game with one nonlinear program per step. Replays are drawn from the summary's recorded
representative engagements, so they need no simulator.
"""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path
from typing import Any

import pandas as pd

from skyduel.errors import ConfigError
from skyduel.reports import tables
from skyduel.reports.run import RunSummary

__all__ = ["final_members", "labelled_table", "run_arena", "run_replays", "run_scorecards"]

_ROLES = ("pursuer", "evader")


def run_arena(summary: RunSummary) -> Any:
    """The ``replay.Arena`` of a run (its game config), the paper's when the run has none."""
    from skyduel.reports.replay import Arena

    return Arena() if summary.game_config is None else Arena.of(summary.game_config)


def final_members(summary: RunSummary) -> dict[str, Path]:
    """Checkpoint folders of the newest learned member of each role that has one."""
    found = {}
    for role in _ROLES:
        member = summary.final_member(role)
        if member is not None and member.folder is not None:
            found[role] = Path(member.folder)
    return found


def run_scorecards(folder: Path, summary: RunSummary, episodes: int | None = None) -> dict[str, Any]:
    """Scorecards of the final pursuer and evader (each also against the other), seeded by the run's seed:
    cached in ``folder``, or computed when ``episodes`` is given and the cache is missing or holds another
    episode count or seed."""
    from skyduel.scorecard import read_scorecard, scorecard

    seed = summary.seed
    cards: dict[str, Any] = {}
    for role in _ROLES:
        path = folder / f"{role}.csv"
        if path.is_file():
            with contextlib.suppress(ConfigError):  # an unreadable cache is recomputed when asked for
                cards[role] = read_scorecard(path)
    if episodes is None:
        return cards
    members = final_members(summary)
    if len(members) < 2:
        return cards
    if summary.game_config is None:
        raise ConfigError(f"{summary.name}: the run's game config cannot be read, so its members cannot be "
                          "scored")
    for role in _ROLES:
        cached = cards.get(role)
        if cached is not None and (cached.results["episodes"] == episodes).all() and (
                cached.results["seed"] == seed).all():
            continue
        other = "evader" if role == "pursuer" else "pursuer"
        card = scorecard(members[role], role, episodes=episodes, seed=seed, against=[members[other]],
                         config=summary.game_config,
                         progress=lambda line: print(line, file=sys.stderr, flush=True))
        card.write_csv(folder / f"{role}.csv")
        cards[role] = card
    return cards


def labelled_table(card: Any, generations: dict[str, int] | None = None) -> pd.DataFrame:
    """A scorecard's wide table with learned members as generation labels (``generation_label``)."""
    table = card.table()
    table.index = [tables.generation_label(str(name), generations) for name in table.index]
    table.index.name = f"{card.role.value} win rate"
    table.columns = [tables.generation_label(str(name), generations) for name in table.columns]
    table.attrs["name"] = f"scorecard_{card.role.value}"
    return table


def run_replays(folder: Path, summary: RunSummary, fps: float) -> list[tuple[str, bytes, str]]:
    """GIF replays of the summary's recorded engagements, ``(name under the report, bytes, title)``; cached
    in ``folder`` and drawn again when older than the recording."""
    from skyduel.reports.replay import engagements_from_rollouts, render_replay

    dt = 0.02 if summary.game_config is None else float(summary.game_config.dt)
    arena = run_arena(summary)
    result = []
    for index, engagement in enumerate(engagements_from_rollouts(summary.rollouts, dt)):
        path = folder / f"engagement{index}.gif"
        if not path.is_file() or path.stat().st_mtime < summary.rollouts_time:
            render_replay(engagement, path, arena, fps=fps, dpi=64)
        result.append((f"{folder.name}/{path.name}", path.read_bytes(), engagement.title))
    return result
