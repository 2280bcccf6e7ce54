"""Member folders shipped by value: packed into jobs on the driver, unpacked on a worker, and back.

Workers need no shared filesystem: a job carries the learned members it plays (their files as bytes),
and a training job returns the files it wrote, which the driver writes into the run directory.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from skyduel.io import atomic_write_bytes
from skyduel.policy import Role
from skyduel.runner.members import Member

__all__ = ["FolderFiles", "MemberFiles", "pack_folder", "pack_members", "unpack_folder", "unpack_members"]

FolderFiles = dict[str, bytes]
"""A folder's files: relative POSIX path -> content."""
MemberFiles = dict[tuple[str, str], FolderFiles]
"""Learned members' folders keyed by (role, name)."""


def pack_folder(folder: Path) -> FolderFiles:
    """Read every file under ``folder`` (recursively) into a mapping of relative path -> bytes."""
    folder = Path(folder)
    return {path.relative_to(folder).as_posix(): path.read_bytes()
            for path in sorted(folder.rglob("*")) if path.is_file()}


def unpack_folder(files: FolderFiles, folder: Path) -> None:
    """Write packed files under ``folder``, refusing paths that would leave it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    root = folder.resolve()
    for relative, content in files.items():
        target = (folder / relative).resolve()
        if root not in target.parents:
            raise ValueError(f"packed path {relative!r} leaves {folder}")
        target.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(target, content)


def pack_members(members: Iterable[Member], members_root: Path,
                 cache: dict[tuple[str, str], FolderFiles] | None = None) -> MemberFiles:
    """Pack the folders of the learned ``members`` (handcrafted ones need no files); ``cache`` is reused
    across calls, which is safe because a member folder never changes once it is in place."""
    packed: MemberFiles = {}
    for member in members:
        if not member.learned:
            continue
        key = (Role(member.role).value, member.name)
        if key in packed:
            continue
        if cache is not None and key in cache:
            packed[key] = cache[key]
            continue
        folder = Path(members_root) / key[0] / member.name
        if not folder.is_dir():
            raise FileNotFoundError(f"member folder {folder} is missing")
        packed[key] = pack_folder(folder)
        if cache is not None:
            cache[key] = packed[key]
    return packed


def unpack_members(members: MemberFiles, members_root: Path) -> None:
    """Recreate packed member folders under ``members_root/<role>/<name>``."""
    for (role, name), files in members.items():
        unpack_folder(files, Path(members_root) / role / name)
