"""Saving and loading an ``EmpiricalGame``: a folder with a parquet entries file and a JSON manifest.

The entries file is named by its content hash and written first; the manifest, written last, names it
and its SHA-256. Games that count outcomes also get an ``intervals-<hash>.parquet`` file: the Wilson and
Jeffreys intervals (``EmpiricalGame.intervals``) at the save's level, derived from the counts and read with
``load_intervals``; loading the game recomputes them from the counts, so they can never disagree.
All writes are atomic (``skyduel.io``), so an interrupted save leaves the previous game readable.
Loading checks the format name, the version and the checksum and says which one failed.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import pandas as pd

from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.members import EmpiricalGameError, Member, OutcomeScheme
from skyduel.io import atomic_write_bytes, atomic_write_text

__all__ = ["FORMAT", "MANIFEST", "VERSION", "GameFileError", "load_game", "load_intervals", "save_game"]

FORMAT = "skyduel.empirical_game"
VERSION = 1
MANIFEST = "manifest.json"


class GameFileError(EmpiricalGameError):
    """A saved empirical game is missing, damaged or of another format version."""


def _entries_bytes(game: EmpiricalGame) -> bytes:
    """Serialize the entries frame to parquet bytes."""
    import io

    buffer = io.BytesIO()
    game.entries().to_parquet(buffer, index=False)
    return buffer.getvalue()


def _intervals_bytes(game: EmpiricalGame, level: float) -> bytes | None:
    """Serialize both interval methods' frames at ``level`` to parquet bytes (None: no outcome counts)."""
    import io

    if not game.scheme.outcomes:
        return None
    frame = pd.concat([game.intervals(level, method) for method in ("wilson", "jeffreys")],
                      ignore_index=True)
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    return buffer.getvalue()


def save_game(game: EmpiricalGame, path: str | Path, interval_level: float = 0.95) -> None:
    """Write ``game`` into folder ``path`` atomically; stale entries files are removed afterwards.

    The Wilson and Jeffreys intervals at ``interval_level`` are saved beside the counts.
    """
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    data = _entries_bytes(game)
    digest = hashlib.sha256(data).hexdigest()
    entries_name = f"entries-{digest[:16]}.parquet"
    atomic_write_bytes(folder / entries_name, data)
    intervals = _intervals_bytes(game, interval_level)
    intervals_entry = None
    if intervals is not None:
        intervals_digest = hashlib.sha256(intervals).hexdigest()
        intervals_entry = {"file": f"intervals-{intervals_digest[:16]}.parquet", "sha256": intervals_digest,
                           "level": float(interval_level), "methods": ["wilson", "jeffreys"]}
        atomic_write_bytes(folder / intervals_entry["file"], intervals)
    manifest: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "roles": list(game.roles),
        "scheme": game.scheme.to_dict(),
        "payoff_bounds": list(game.payoff_bounds),
        "members": [member.to_dict() for role in game.roles for member in game.members(role)],
        "entries_file": entries_name,
        "entries_sha256": digest,
    }
    if intervals_entry is not None:
        manifest["intervals"] = intervals_entry
    atomic_write_text(folder / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    keep = {entries_name, intervals_entry["file"] if intervals_entry else None}
    for stale in [*folder.glob("entries-*.parquet"), *folder.glob("intervals-*.parquet")]:
        if stale.name not in keep:
            stale.unlink(missing_ok=True)


def load_intervals(path: str | Path) -> pd.DataFrame:
    """Read the interval frame saved with a game (``EmpiricalGame.intervals`` rows for both methods)."""
    import io

    folder = Path(path)
    manifest = _read_manifest(folder)
    entry = manifest.get("intervals")
    if not isinstance(entry, dict):
        raise GameFileError(f"{folder} holds no saved intervals (its game counts no outcomes, or it was "
                            "saved by an older skyduel); compute them with EmpiricalGame.intervals")
    try:
        data = (folder / entry["file"]).read_bytes()
    except (KeyError, OSError) as error:
        raise GameFileError(f"{folder}: the intervals file named by the manifest is missing "
                            f"({error})") from error
    if hashlib.sha256(data).hexdigest() != entry.get("sha256"):
        raise GameFileError(f"{folder / entry['file']} is damaged: its SHA-256 does not match the manifest")
    return pd.read_parquet(io.BytesIO(data))


def _read_manifest(folder: Path) -> dict[str, Any]:
    """Return a checked manifest of the game in ``folder``, or raise ``GameFileError``."""
    manifest_path = folder / MANIFEST
    if not manifest_path.is_file():
        raise GameFileError(f"{folder} holds no empirical game: {MANIFEST} is missing")
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise GameFileError(f"{manifest_path} is damaged (not valid JSON: {error})") from error
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise GameFileError(f"{manifest_path} is not an empirical game manifest (format "
                            f"{manifest.get('format') if isinstance(manifest, dict) else None!r})")
    if manifest.get("version") != VERSION:
        raise GameFileError(f"{manifest_path} has format version {manifest.get('version')!r}; this skyduel "
                            f"reads version {VERSION}")
    return manifest


def load_game(path: str | Path) -> EmpiricalGame:
    """Read a game written by ``save_game``; raise ``GameFileError`` saying what is wrong."""
    folder = Path(path)
    manifest = _read_manifest(folder)
    try:
        entries_path = folder / manifest["entries_file"]
        data = entries_path.read_bytes()
    except (KeyError, OSError) as error:
        raise GameFileError(f"{folder}: the entries file named by the manifest is missing "
                            f"({error})") from error
    if hashlib.sha256(data).hexdigest() != manifest.get("entries_sha256"):
        raise GameFileError(f"{entries_path} is damaged: its SHA-256 does not match the manifest")
    try:
        game = EmpiricalGame(roles=manifest["roles"], scheme=OutcomeScheme.from_dict(manifest["scheme"]),
                             payoff_bounds=tuple(manifest["payoff_bounds"]))
        for member in manifest["members"]:
            game.add_member(Member.from_dict(member))
        import io

        game.record_frame(pd.read_parquet(io.BytesIO(data)))
    except (KeyError, TypeError, ValueError) as error:
        raise GameFileError(f"{folder} is damaged: {error}") from error
    return game
