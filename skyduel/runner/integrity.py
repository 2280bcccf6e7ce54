"""Checks of a run directory before a resume writes to it: every file the remaining steps depend on.

``check_run_files(directory)`` raises ``DamagedFileError`` naming the first broken file and what to do;
nothing is changed on disk, so a user can fix the file (restore it, or delete what the message says) and
resume again. What is checked, and the fix each message gives:

- ``progress.json``, ``game/outcomes.parquet``, ``mixtures.parquet``: readable, with their columns (checked
  as ``RunDirectory`` loads them; see ``skyduel.runner.progress`` and ``skyduel.runner.store``);
- each recorded ``genXX/<role>/train`` step has its member folder (``members/<role>/<name>``);
- every member folder has a readable ``member.json`` naming itself and a readable checkpoint
  (``policy.pt``: a skyduel PPO checkpoint; ``policy.json``: the toy world's parameters).

A member folder that is missing or broken is re-trained after deleting it, ``progress.json`` and
``game/outcomes.parquet``: the resume re-checks every step, trains only the absent member, reuses the
others, and evaluates every matchup again (the lost member's stored counts would not describe the new one).
"""

from __future__ import annotations

import json
from pathlib import Path

from skyduel.errors import ConfigError
from skyduel.io import DamagedFileError
from skyduel.policy import ROLES, Role
from skyduel.runner.members import learned_name
from skyduel.runner.rundir import RunDirectory

__all__ = ["check_member_folder", "check_run_files"]


def _member_fix(folder: Path, root: Path) -> str:
    """What to do about a broken member folder."""
    return (f"restore the folder {folder} from a copy, or delete it, {root / 'progress.json'} and "
            f"{root / 'game' / 'outcomes.parquet'} and resume: that member is trained again, every "
            "matchup is "
            "evaluated again (the old member's counts would be stale), the other members are reused")


def check_member_folder(folder: Path, root: Path) -> None:
    """Raise ``DamagedFileError`` unless ``folder`` holds a complete, readable learned member."""
    marker = folder / "member.json"
    if not marker.is_file():
        return  # not installed yet (a staging leftover or a kill before the move): the step redoes it
    try:
        data = json.loads(marker.read_text(encoding="utf-8"))
        name = data["name"]
    except (UnicodeDecodeError, ValueError, KeyError, TypeError) as error:
        raise DamagedFileError(marker, f"{type(error).__name__}: {error}",
                               _member_fix(folder, root)) from None
    if name != folder.name:
        raise DamagedFileError(marker, f"it names member {name!r}, not {folder.name!r}",
                               _member_fix(folder, root))
    checkpoint = folder / "policy.pt"
    toy = folder / "policy.json"
    if checkpoint.is_file():
        from skyduel.oracles.ppo.checkpoint import load_checkpoint

        try:
            load_checkpoint(checkpoint)
        except ConfigError as error:
            raise DamagedFileError(checkpoint, str(error).replace(f"{checkpoint} ", "", 1),
                                   _member_fix(folder, root)) from None
    elif toy.is_file():
        try:
            parameters = json.loads(toy.read_text(encoding="utf-8"))
            float(parameters["skill"]), float(parameters["style"])
        except (UnicodeDecodeError, ValueError, KeyError, TypeError) as error:
            raise DamagedFileError(toy, f"{type(error).__name__}: {error}",
                                   _member_fix(folder, root)) from None
    else:
        raise DamagedFileError(folder, "it has member.json but no checkpoint (policy.pt)",
                               _member_fix(folder, root))


def check_run_files(directory: RunDirectory) -> None:
    """Raise ``DamagedFileError`` for the first missing or broken file the resume of ``directory`` needs."""
    root = directory.root
    for role in ROLES:
        for step in directory.progress.completed:
            parts = step.split("/")
            if len(parts) == 3 and parts[1] == role.value and parts[2] == "train" and parts[0][3:].isdigit():
                folder = directory.member_folder(role, learned_name(Role(role), int(parts[0][3:])))
                if not (folder / "member.json").is_file():
                    raise DamagedFileError(folder, f"progress.json records {step} as done, but the member "
                                           "folder is missing or incomplete", _member_fix(folder, root))
        members = root / "members" / role.value
        if members.is_dir():
            for folder in sorted(members.iterdir()):
                if folder.is_dir() and not folder.name.startswith("."):
                    check_member_folder(folder, root)
