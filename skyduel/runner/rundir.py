"""The run directory: config, empirical game, members, mixtures, report, progress.

A run directory is created once for one config; it is never silently overwritten, and opening it with a
different config is refused with the differing keys named. Opening one only reads it (``compare`` opens
directories of runs in progress); the writers (``skyduel.runner.api``) hold its lock first.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from skyduel import config as config_io
from skyduel.errors import ConfigError
from skyduel.io import atomic_write_text
from skyduel.policy import Role
from skyduel.runner.config import RunConfig, load_run_config
from skyduel.runner.lock import LOCK_NAME
from skyduel.runner.members import Member, read_member
from skyduel.runner.progress import Progress
from skyduel.runner.store import MixtureTable, OutcomeStore

__all__ = ["RunDirectory", "config_differences"]

_STAGING = ".staging"


def _flatten(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten nested tables into dotted keys."""
    flat: dict[str, Any] = {}
    for key, value in data.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            flat.update(_flatten(value, path))  # an empty table adds no keys
        else:
            flat[path] = value
    return flat


def config_differences(stored: RunConfig, given: RunConfig) -> list[str]:
    """Return ``key: stored -> given`` for each dotted key whose value differs."""
    left = _flatten(config_io.to_dict(stored))
    right = _flatten(config_io.to_dict(given))
    return [f"{key}: {left.get(key)!r} -> {right.get(key)!r}"
            for key in sorted(set(left) | set(right)) if left.get(key) != right.get(key)]


def _is_lock_file(path: Path) -> bool:
    """True for the lock file (and its temporary files) that a writer puts in a run directory first."""
    return path.name.startswith(LOCK_NAME)


def refuse_existing(root: str | Path, config: RunConfig) -> None:
    """Raise ``ConfigError`` unless ``root`` may hold a new run of ``config``: absent, or a folder with
    nothing but a writer's lock file; the message says what is there and what to do instead."""
    root = Path(root)
    if not root.exists() or (root.is_dir() and all(_is_lock_file(path) for path in root.iterdir())):
        return
    if not root.is_dir():
        raise ConfigError(f"{root} is a file, not a folder; refusing to overwrite it (choose another --out)")
    if (root / "config.toml").is_file():
        stored = load_run_config(root / "config.toml")
        differences = config_differences(stored, config)
        if differences:
            raise ConfigError(f"{root} holds a run of another config ({'; '.join(differences)}); "
                              "refusing to overwrite it (choose another --out)")
        raise ConfigError(f"{root} already holds a run of this config; continue it with "
                          f"`skyduel run --resume {root}` or choose another --out")
    raise ConfigError(f"{root} exists and is not empty; refusing to overwrite it (choose another --out)")


class RunDirectory:
    """Paths and persistent state of one run."""

    def __init__(self, root: Path, config: RunConfig) -> None:
        """Use ``create`` or ``open`` instead."""
        self.root = Path(root)
        self.config = config
        self.progress = Progress(self.root / "progress.json")
        self.outcomes = OutcomeStore(self.root / "game" / "outcomes.parquet")
        self.mixtures = MixtureTable(self.root / "mixtures.parquet")

    @classmethod
    def create(cls, root: str | Path, config: RunConfig) -> RunDirectory:
        """Start a new run in ``root`` (which must be absent or empty) and write the resolved config."""
        root = Path(root)
        refuse_existing(root, config)
        for folder in ("game", "members/pursuer", "members/evader", "report"):
            (root / folder).mkdir(parents=True, exist_ok=True)
        atomic_write_text(root / "config.toml", config.to_toml())
        return cls(root, config)

    @classmethod
    def open(cls, root: str | Path, config: RunConfig | None = None) -> RunDirectory:
        """Open an existing run for reading; ``config``, if given, must equal the stored one."""
        root = Path(root)
        if not (root / "config.toml").is_file():
            raise ConfigError(f"{root} is not a run directory (no config.toml)")
        stored = load_run_config(root / "config.toml")
        if config is not None:
            differences = config_differences(stored, config)
            if differences:
                raise ConfigError(f"{root} belongs to another config ({'; '.join(differences)})")
        return cls(root, stored)

    def member_folder(self, role: Role, name: str) -> Path:
        """Folder of one member's checkpoint, export and training log."""
        return self.root / "members" / Role(role).value / name

    def staging_folder(self, role: Role, name: str) -> Path:
        """An empty scratch folder where a member is written before it is moved into place."""
        folder = self.root / "members" / _STAGING / Role(role).value / name  # folder.name is the member's
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        return folder

    def clear_staging(self) -> None:
        """Remove half-written members left by a killed run."""
        shutil.rmtree(self.root / "members" / _STAGING, ignore_errors=True)

    def learned_members(self, role: Role) -> list[Member]:
        """Complete learned members of ``role``, by generation."""
        folder = self.root / "members" / Role(role).value
        members = [read_member(path) for path in sorted(folder.iterdir())
                   if path.is_dir() and not path.name.startswith(".")] if folder.is_dir() else []
        return sorted((member for member in members if member is not None), key=lambda m: m.generation)

    @property
    def report_folder(self) -> Path:
        """Where the report is written."""
        return self.root / "report"
