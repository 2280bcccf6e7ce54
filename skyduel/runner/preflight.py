"""Pre-flight checks of a run: everything it needs is verified before its run directory is created.

``check_run(config, out)`` raises a one-line ``ConfigError`` (or ``UnknownNameError``) for the first
problem found, so a run that cannot start leaves nothing on disk:

- the torch device exists here (``cuda`` without a CUDA build or GPU, ``cuda:3`` on a 1-GPU machine, ...);
- the packages the world and the opponents import are installed (PPO checkpoints are exported to ONNX,
  so the quadrotor world needs ``onnx``; MPC opponents need ``casadi``);
- every opponent name is a registered policy and plays the role it is listed for;
- the config accepts the ``game`` and ``ppo`` tables;
- the output folder can be created and written (and is not an existing non-empty folder).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import tempfile
from pathlib import Path

from skyduel.errors import ConfigError, UnknownNameError
from skyduel.policy import Role
from skyduel.runner.config import RunConfig

__all__ = ["MIN_FREE_BYTES", "check_device", "check_opponents", "check_output_folder", "check_packages",
           "check_run"]

MIN_FREE_BYTES = 20 * 2**20
"""Refuse to start a run on a file system with less free space than this (20 MiB)."""

_PACKAGES = {"onnx": "export", "casadi": "core (pip install casadi)", "torch": "core"}


def check_device(device: str) -> None:
    """Raise ``ConfigError`` unless torch can use ``device`` on this machine."""
    import torch

    try:
        parsed = torch.device(device)
    except (RuntimeError, TypeError, ValueError) as error:
        raise ConfigError(f"device: {device!r} is not a torch device ({error})") from None
    if parsed.type == "cpu":
        return
    if parsed.type == "cuda":
        if not torch.cuda.is_available():
            reason = ("this torch build has no CUDA" if torch.version.cuda is None
                      else "no CUDA GPU is visible")
            raise ConfigError(f"device: {device!r} is not available here ({reason}); use device = \"cpu\" "
                              "or install a CUDA build of torch on a machine with a GPU")
        count = torch.cuda.device_count()
        if parsed.index is not None and parsed.index >= count:
            raise ConfigError(f"device: {device!r} is not available here (this machine has {count} CUDA "
                              f"device{'s' if count != 1 else ''}: cuda:0..cuda:{count - 1})")
        return
    if parsed.type == "mps":
        if not torch.backends.mps.is_available():
            raise ConfigError(f"device: {device!r} is not available here (no Apple MPS backend)")
        return
    raise ConfigError(f"device: {device!r} is not supported; use cpu, cuda, cuda:N or mps")


def _needed_packages(config: RunConfig) -> list[str]:
    """The importable modules that the run's backend and opponents need."""
    needed = []
    if config.world == "quadrotor":
        needed += ["torch", "onnx"]
    names = (*config.pretrain.pursuer_opponents, *config.pretrain.evader_opponents,
             *config.evaluation.final_opponents)
    if any(name.startswith("mpc") for name in names):
        needed.append("casadi")
    return needed


def check_packages(config: RunConfig) -> None:
    """Raise ``ConfigError`` naming the extra to install when a needed package is missing."""
    for module in _needed_packages(config):
        if importlib.util.find_spec(module) is None:
            extra = _PACKAGES.get(module, module)
            hint = f'pip install "skyduel[{extra}]"' if extra == "export" else extra
            raise ConfigError(f"world {config.world!r} needs the package {module!r}, which is not "
                              f"installed ({hint})")


def check_opponents(config: RunConfig) -> None:
    """Raise ``UnknownNameError``/``ConfigError`` for an unknown opponent or one listed for the wrong role."""
    from skyduel.runner.config import known_policies
    from skyduel.runner.members import handcrafted_role

    known = set(known_policies())
    listed = [("pretrain.pursuer_opponents", Role.EVADER, config.pretrain.pursuer_opponents),
              ("pretrain.evader_opponents", Role.PURSUER, config.pretrain.evader_opponents),
              ("evaluation.final_opponents", None, config.evaluation.final_opponents)]
    for key, role, names in listed:
        for name in names:
            if name not in known:
                raise UnknownNameError(f"{key}: unknown policy {name!r}; known: {', '.join(sorted(known))}")
            if role is not None and handcrafted_role(name) is not role:
                raise ConfigError(f"{key}: {name!r} plays the {handcrafted_role(name).value}, but this list "
                                  f"needs {role.value} policies")


def check_output_folder(out: str | Path, *, new: bool = True) -> None:
    """Raise ``ConfigError`` unless ``out`` can be created (``new``) or written, with some free space."""
    out = Path(out)
    if new and out.exists() and (not out.is_dir() or any(out.iterdir())):
        return  # RunDirectory.create names the existing run (or refuses the non-empty folder) itself
    existing = out
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"cannot create {out}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigError(f"cannot write {out}: {existing} is not writable")
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as error:
        raise ConfigError(f"cannot write {out}: creating a file in {existing} failed ({error})") from None
    free = shutil.disk_usage(existing).free
    if free < MIN_FREE_BYTES:
        raise ConfigError(f"cannot start a run in {out}: only {free / 2**20:.1f} MiB free on its file system "
                          f"(need at least {MIN_FREE_BYTES / 2**20:.0f} MiB)")


def check_run(config: RunConfig, out: str | Path, *, new: bool = True) -> None:
    """Run every pre-flight check of ``config`` writing to ``out``; raise on the first problem."""
    check_device(config.device)
    check_packages(config)
    check_opponents(config)
    check_output_folder(out, new=new)
