"""The report's simulated parts: scorecards of a run's final members and replays of its engagements.

Both are cached under ``report/`` (``scorecard/<role>.csv``, ``replays/engagement<k>.gif``), so a report
rebuilt later reads them instead of simulating again. Scorecards are computed only when asked for
(``build_report(..., scorecard_episodes=N)`` or ``skyduel report DIR --scorecard N``): the MPC rows play
every game with one nonlinear program per step. Replays are drawn from ``report/tables/rollouts.parquet``
(the representative engagements the runner recorded), so they need no simulator.
"""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path
from typing import Any

import pandas as pd

from skyduel.errors import ConfigError
from skyduel.reports import tables

__all__ = ["final_members", "labelled_table", "run_arena", "run_replays", "run_scorecards"]

_ROLES = ("pursuer", "evader")


def run_arena(root: Path) -> Any:
    """The ``replay.Arena`` of a run (its game config), the paper's when the config cannot be read."""
    from skyduel.reports.replay import Arena

    try:
        from skyduel.replay import run_game_config

        return Arena.of(run_game_config(root))
    except (ConfigError, ImportError, TypeError):
        return Arena()


def final_members(root: Path) -> dict[str, Path]:
    """Folders of the newest learned member of each role that has one."""
    from skyduel.replay import run_member

    found = {}
    for role in _ROLES:
        try:
            found[role] = Path(run_member(root, "final", role))
        except ConfigError:
            continue
    return found


def run_scorecards(root: Path, episodes: int | None = None, seed: int = 0) -> dict[str, Any]:
    """Scorecards of the final pursuer and evader (each also against the other): cached, or computed when
    ``episodes`` is given and the cache is missing or holds another episode count or seed."""
    from skyduel.scorecard import read_scorecard, scorecard

    folder = root / "report" / "scorecard"
    cards: dict[str, Any] = {}
    for role in _ROLES:
        path = folder / f"{role}.csv"
        if path.is_file():
            with contextlib.suppress(ConfigError):  # an unreadable cache is recomputed when asked for
                cards[role] = read_scorecard(path)
    if episodes is None:
        return cards
    members = final_members(root)
    if len(members) < 2:
        return cards
    from skyduel.replay import run_game_config

    config = run_game_config(root)
    for role in _ROLES:
        cached = cards.get(role)
        if cached is not None and (cached.results["episodes"] == episodes).all() and (
                cached.results["seed"] == seed).all():
            continue
        other = "evader" if role == "pursuer" else "pursuer"
        card = scorecard(members[role], role, episodes=episodes, seed=seed, against=[members[other]],
                         config=config, progress=lambda line: print(line, file=sys.stderr, flush=True))
        card.write_csv(folder / f"{role}.csv")
        cards[role] = card
    return cards


def labelled_table(card: Any) -> pd.DataFrame:
    """A scorecard's wide table with learned names as generation labels (``P-gen02`` -> ``#2``)."""
    table = card.table()
    table.index = [tables.generation_label(str(name)) for name in table.index]
    table.index.name = f"{card.role.value} win rate"
    table.columns = [tables.generation_label(str(name)) for name in table.columns]
    table.attrs["name"] = f"scorecard_{card.role.value}"
    return table


def run_replays(root: Path, rollouts: pd.DataFrame, fps: float) -> list[tuple[str, bytes, str]]:
    """GIF replays of the recorded engagements, ``(file name, bytes, title)``; cached in report/replays."""
    from skyduel.reports.replay import engagements_from_rollouts, render_replay

    try:
        from skyduel.replay import run_game_config

        dt = float(run_game_config(root).dt)
    except (ConfigError, ImportError, TypeError):
        dt = 0.02
    arena = run_arena(root)
    folder = root / "report" / "replays"
    source = root / "report" / "tables" / "rollouts.parquet"
    stamp = source.stat().st_mtime if source.is_file() else float("inf")
    result = []
    for index, engagement in enumerate(engagements_from_rollouts(rollouts, dt)):
        path = folder / f"engagement{index}.gif"
        if not path.is_file() or path.stat().st_mtime < stamp:
            render_replay(engagement, path, arena, fps=fps, dpi=64)
        result.append((f"replays/{path.name}", path.read_bytes(), engagement.title))
    return result
