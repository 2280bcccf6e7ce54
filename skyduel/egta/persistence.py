"""Saving and loading an ``EmpiricalGame``: a folder with a parquet entries file and a JSON manifest.

The entries file is named by its content hash and written first; the manifest, written last, names it
and its SHA-256. Both writes are atomic (``skyduel.io``), so an interrupted save leaves the previous game
readable. Loading checks the format name, the version and the checksum and says which one failed.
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

__all__ = ["FORMAT", "MANIFEST", "VERSION", "GameFileError", "load_game", "save_game"]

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


def save_game(game: EmpiricalGame, path: str | Path) -> None:
    """Write ``game`` into folder ``path`` atomically; stale entries files are removed afterwards."""
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    data = _entries_bytes(game)
    digest = hashlib.sha256(data).hexdigest()
    entries_name = f"entries-{digest[:16]}.parquet"
    atomic_write_bytes(folder / entries_name, data)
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
    atomic_write_text(folder / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    for stale in folder.glob("entries-*.parquet"):
        if stale.name != entries_name:
            stale.unlink(missing_ok=True)


def load_game(path: str | Path) -> EmpiricalGame:
    """Read a game written by ``save_game``; raise ``GameFileError`` saying what is wrong."""
    folder = Path(path)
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
