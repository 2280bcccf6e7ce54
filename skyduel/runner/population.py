"""The run directory as the PSRO loop's store and journal: members, mixtures and completed steps on disk.

``RunStore`` (``skyduel.egta.PopulationStore``): each role's population is its handcrafted members
followed by ``members/<role>/<P|E>-genNN/`` by generation; an oracle writes its member into a staging folder,
``install`` adds ``train_log.csv`` and ``member.json`` (the completion marker) and moves it into place;
mixtures live in ``mixtures.parquet``. ``RunJournal`` (``skyduel.egta.Journal``) is ``progress.json``, with
the run's wall clock and the test hook that SIGKILLs the process at a named point.
"""

from __future__ import annotations

import os
import shutil
import signal
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from skyduel.egta.oracle import BestResponseRequest, BestResponseResult
from skyduel.errors import ConfigError
from skyduel.io import atomic_write_with
from skyduel.policy import ROLES, Role, opposite
from skyduel.runner.members import Member, handcrafted_role, learned_name, read_member, write_member_json
from skyduel.runner.rundir import RunDirectory

__all__ = ["KILL_ENV", "RunJournal", "RunStore", "handcrafted_populations", "training_seconds"]

KILL_ENV = "SKYDUEL_RUNNER_KILL_AT"
"""Test hook: ``<step id>:staged`` or ``<step id>:written`` makes the process SIGKILL itself there."""


def maybe_kill(point: str) -> None:
    """SIGKILL this process at ``point`` when the test hook names it."""
    if os.environ.get(KILL_ENV) == point:
        os.kill(os.getpid(), signal.SIGKILL)


def handcrafted_populations(directory: RunDirectory) -> dict[Role, list[Member]]:
    """Each role's handcrafted members: the opponents the other role pretrains against."""
    pretrain = directory.config.pretrain
    populations = {
        Role.EVADER: [Member.handcrafted(Role.EVADER, name) for name in pretrain.pursuer_opponents],
        Role.PURSUER: [Member.handcrafted(Role.PURSUER, name) for name in pretrain.evader_opponents],
    }
    for role, members in populations.items():
        for member in members:
            if handcrafted_role(member.name) is not role:
                raise ConfigError(f"pretrain: {member.name!r} is a {handcrafted_role(member.name).value} "
                                  f"policy, but is listed as an opponent of the {opposite(role).value}")
    return populations


class RunJournal:
    """``progress.json`` as the loop's journal: one record per completed step, with the run's wall clock."""

    def __init__(self, directory: RunDirectory, log: Callable[[str], None]) -> None:
        """Record into ``directory.progress``; ``log`` receives one line per completed step."""
        self.progress = directory.progress
        self.log = log
        self.clock = time.perf_counter()  # wall time since the last recorded step

    def done(self, step: str) -> bool:
        """True when ``step`` is recorded."""
        return self.progress.done(step)

    def complete(self, step: str, seconds: float) -> None:
        """Record ``step`` (its own ``seconds``) with the wall time since the previous record."""
        maybe_kill(f"{step}:written")
        now = time.perf_counter()
        self.progress.complete(step, seconds, wall=now - self.clock)
        self.clock = now
        self.log(f"done {step} ({seconds:.1f} s)")


class RunStore:
    """The populations and mixtures of one run directory (``skyduel.egta.PopulationStore``)."""

    def __init__(self, directory: RunDirectory, oracles: dict[Role, str]) -> None:
        """Read the handcrafted members from the config; ``oracles`` names each role's oracle (recorded)."""
        self.directory = directory
        self.handcrafted = handcrafted_populations(directory)
        self.oracles = oracles

    def population(self, role: str | Role, generation: int) -> list[Member]:
        """Handcrafted members first, then the learned ones up to ``generation``."""
        role = Role(role)
        learned = [m for m in self.directory.learned_members(role) if m.generation <= generation]
        return [*self.handcrafted[role], *learned]

    def produced(self, role: str | Role, generation: int) -> Member | None:
        """The installed learned member of ``role`` at ``generation`` (None before it is installed)."""
        if generation < 0:
            return None
        return read_member(self.directory.member_folder(Role(role), learned_name(Role(role), generation)))

    def folder(self, role: str | Role, generation: int) -> Path:
        """An empty staging folder for the member of ``role`` at ``generation``."""
        return self.directory.staging_folder(Role(role), learned_name(Role(role), generation))

    def install(self, request: BestResponseRequest, result: Any) -> tuple[Member, float | None]:
        """Write the member's log and ``member.json`` into its staging folder, then move it into place."""
        role = Role(request.role)
        seconds = result.seconds if isinstance(result, BestResponseResult) else None
        log = result.log if isinstance(result, BestResponseResult) else result
        if not isinstance(log, pd.DataFrame):
            log = pd.DataFrame(log) if isinstance(log, list) and log else pd.DataFrame(columns=["frames"])
        step = f"gen{request.generation:02d}/{role.value}/train"
        name = learned_name(role, request.generation)
        staging = Path(request.folder)
        if log.empty and "frames" not in log:
            log = pd.DataFrame(columns=["frames"])
        atomic_write_with(staging / "train_log.csv", lambda path: log.to_csv(path, index=False))
        member = Member(role, name, "learned", request.generation)
        warm_start = request.warm_start
        write_member_json(staging, member,
                          {"frames": request.budget, "seed": request.seed, "oracle": self.oracles[role],
                           "warm_start": warm_start.name if warm_start else None,
                           "opponents": [m.name for m in request.opponents],
                           "probabilities": [float(p) for p in request.mixture]})
        maybe_kill(f"{step}:staged")
        folder = self.directory.member_folder(role, name)
        if folder.exists():
            shutil.rmtree(folder)
        os.replace(staging, folder)
        self.write_members_table()
        return member, seconds if seconds is not None else training_seconds(log)

    def write_members_table(self) -> None:
        """Snapshot both populations to ``game/members.parquet``."""
        rows = [member.to_dict() for role in ROLES for member in self.population(role, 10**6)]
        frame = pd.DataFrame(rows)
        atomic_write_with(self.directory.root / "game" / "members.parquet",
                          lambda path: frame.to_parquet(path, index=False))

    def set_mixture(self, generation: int, role: str, opponents: Sequence[Member], probabilities: np.ndarray,
                    win_rates: np.ndarray, episodes: np.ndarray) -> None:
        """Store the mixture in ``mixtures.parquet``; one naming a held-out opponent is refused."""
        from skyduel.oracles.heldout import check_not_heldout

        check_not_heldout(f"the {Role(role).value} mixture of generation {generation}",
                          [m.name for m in opponents])
        self.directory.mixtures.set(generation, Role(role).value, [m.name for m in opponents], probabilities,
                                    win_rates, episodes)

    def mixture(self, generation: int, role: str) -> tuple[list[str], np.ndarray] | None:
        """The stored mixture of ``role`` at ``generation`` (None when it is not stored)."""
        frame = self.directory.mixtures.get(generation, Role(role).value)
        if frame.empty:
            return None
        return list(frame["opponent"]), frame["probability"].to_numpy(dtype=np.float64)


def training_seconds(log: pd.DataFrame) -> float | None:
    """A best response's own training time: the wall seconds its world measured around the whole oracle
    call (``log.attrs["seconds"]``), else the last ``time/total_s`` of its log (None without either)."""
    seconds = log.attrs.get("seconds")
    if isinstance(seconds, int | float) and np.isfinite(seconds):
        return float(seconds)
    if "time/total_s" not in log or log.empty:
        return None
    value = float(log["time/total_s"].iloc[-1])
    return value if np.isfinite(value) else None
