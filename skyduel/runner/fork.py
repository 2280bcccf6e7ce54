"""Forking a run: a new run directory that starts from another run's first generations.

A Hedge ablation or a method comparison pays for the same pretraining in every cell: generation 0 depends
on the seed, the world, the game, the pretraining and the oracles, never on the meta-solver. ``fork_run``
copies the members, mixtures, training-condition outcomes and journal records of generations
``0..generation`` of a finished (or far enough) source run into a new run directory of another config,
so ``resume_run`` continues it from generation ``generation + 1``. The result equals a fresh run of that
config on the same machine (the steps' seeds come from the run seed and the step names,
``skyduel.runner.world.step_seed``): ``tests/runner/test_fork.py`` checks it on the toy world.

What may differ from the source config (``allowed_fork_differences``):

- at ``generation = 0``: the method (meta-solver, opponent mode, anchor weight), the frame budget of later
  generations while the pretraining budget stays the same, the number of generations, the evaluation
  settings and the retention of warm-started best responses (``ppo.retention_coef``); nothing generation 0
  trains with;
- at ``generation >= 1``: the number of generations and the final evaluation's settings only (the copied
  generations' mixtures and matchups depend on everything else).

The fork's ``fork.json`` names the source, the generation and the copied steps with their seconds; its
``progress.json`` carries those steps' times, and its wall clock counts only its own session.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from skyduel.errors import ConfigError
from skyduel.io import atomic_write_text
from skyduel.policy import ROLES
from skyduel.runner.config import RunConfig
from skyduel.runner.lock import RunLock
from skyduel.runner.loop import TRAINING
from skyduel.runner.preflight import check_run
from skyduel.runner.progress import Progress
from skyduel.runner.rundir import RunDirectory, config_differences, refuse_existing

__all__ = ["FORK_FILE", "allowed_fork_differences", "finished_through", "fork_run", "generation_steps"]

FORK_FILE = "fork.json"

# Settings a later generation or the final evaluation reads, never generation 0.
_PRETRAINING_FREE_PREFIXES = ("method.", "evaluation.")
# ppo.retention_coef acts only in warm-started best responses, and generation 0 warm-starts none.
_PRETRAINING_FREE_KEYS = ("generations", "frames_per_oracle", "ppo.retention_coef")
# Settings only the final evaluation, the agents and the hardening read.
_FINAL_ONLY_KEYS = ("generations", "evaluation.final_episodes", "evaluation.final_opponents",
                    "evaluation.agent_candidates", "evaluation.trajectory_plots",
                    "evaluation.hardening_rounds", "evaluation.hardening_roles",
                    "evaluation.hardening_exploiters", "evaluation.agent_tolerance")


def _differing_keys(source: RunConfig, config: RunConfig) -> dict[str, str]:
    """Dotted key -> ``key: source -> config`` for each setting that differs."""
    return {line.split(":", 1)[0]: line for line in config_differences(source, config)}


def allowed_fork_differences(source: RunConfig, config: RunConfig, generation: int) -> list[str]:
    """The settings in which ``config`` differs from ``source`` (``key: source -> config``), or
    ``ConfigError`` naming those that generations ``0..generation`` depend on."""
    differences = _differing_keys(source, config)
    if generation == 0:
        allowed = [key for key in differences if key in _PRETRAINING_FREE_KEYS
                   or key.startswith(_PRETRAINING_FREE_PREFIXES)]
        if source.pretrain_frames != config.pretrain_frames:
            allowed = [key for key in allowed if key != "frames_per_oracle"]
            differences.setdefault("pretrain_frames", f"pretraining frames: {source.pretrain_frames} -> "
                                   f"{config.pretrain_frames}")
    else:
        allowed = [key for key in differences if key in _FINAL_ONLY_KEYS]
    refused = [line for key, line in differences.items() if key not in allowed]
    if refused:
        what = "pretraining" if generation == 0 else f"generations 0-{generation}"
        raise ConfigError(f"cannot fork through generation {generation}: the {what} of this config would "
                          f"differ from the source's ({'; '.join(refused)})")
    return [differences[key] for key in allowed]


def generation_steps(generation: int) -> list[str]:
    """The journal steps of generations ``0..generation``: each role's mixture and training."""
    return [f"gen{number:02d}/{role.value}/{kind}" for number in range(generation + 1) for role in ROLES
            for kind in ("mixture", "train")]


def finished_through(progress: Progress, generation: int) -> bool:
    """True when the run of ``progress`` has recorded every step of generations ``0..generation``."""
    return all(progress.done(step) for step in generation_steps(generation))


def _copied_steps(source: RunDirectory, generation: int) -> list[str]:
    """The source's journal steps of generations ``0..generation`` (``ConfigError`` if one is missing)."""
    wanted = generation_steps(generation)
    missing = [step for step in wanted if not source.progress.done(step)]
    if missing:
        raise ConfigError(f"{source.root} has not finished generation {generation} (missing steps: "
                          f"{', '.join(missing)}); resume it first or fork an earlier generation")
    return [step for step in source.progress.completed if step in wanted]


def fork_run(source: str | Path, config: RunConfig, out: str | Path, generation: int = 0) -> RunDirectory:
    """Create the run directory ``out`` for ``config`` holding ``source``'s generations ``0..generation``;
    continue it with ``resume_run(out)``. Nothing is written when the fork is refused."""
    if isinstance(generation, bool) or not isinstance(generation, int) or generation < 0:
        raise ConfigError(f"the fork generation must be a non-negative integer, got {generation!r}")
    origin = RunDirectory.open(source)
    if config.generations < generation:
        raise ConfigError(f"the config has {config.generations} generations; it cannot take generation "
                          f"{generation} from {origin.root}")
    differences = allowed_fork_differences(origin.config, config, generation)
    steps = _copied_steps(origin, generation)
    out = Path(out)
    refuse_existing(out, config)
    check_run(config, out)
    with RunLock(out, "skyduel run --fork"):
        directory = RunDirectory.create(out, config)
        _copy_generations(origin, directory, generation)
        record = {"source": str(origin.root.resolve()), "generation": generation, "steps": steps,
                  "seconds": {step: origin.progress.times.get(step) for step in steps},
                  "config_differences": differences}
        atomic_write_text(directory.root / FORK_FILE, json.dumps(record, indent=2))
        for step in steps:  # last: a fork killed before this point has no record and trains again
            directory.progress.complete(step, origin.progress.times.get(step))
    return RunDirectory.open(out)


def _copy_generations(origin: RunDirectory, directory: RunDirectory, generation: int) -> None:
    """Copy what the steps of generations ``0..generation`` wrote from ``origin`` into ``directory``: the
    learned members and mixtures of those generations, and the training-condition outcomes among the
    handcrafted members and the learned ones before ``generation`` (what those steps measured; a later
    step measures the pairs of the newest members, and the fork plays them itself)."""
    members = {role: origin.learned_members(role) for role in ROLES}  # each member.json read once
    for role, found in members.items():
        for member in found:
            if member.generation <= generation:
                shutil.copytree(origin.member_folder(role, member.name),
                                directory.member_folder(role, member.name))
    mixtures = origin.mixtures.frame
    for (number, role), rows in mixtures[mixtures["generation"] <= generation].groupby(["generation", "role"],
                                                                                       sort=True):
        directory.mixtures.set(int(number), str(role), list(rows["opponent"]), rows["probability"].to_numpy(),
                               rows["win_rate"].to_numpy(), rows["episodes"].to_numpy())
    learned = {member.name: member.generation for found in members.values() for member in found}
    measured = {name for name, number in learned.items() if number < generation}

    def copied(name: str) -> bool:
        return name in measured or name not in learned  # a handcrafted member

    outcomes = origin.outcomes.frame
    rows = outcomes[(outcomes["condition"] == TRAINING) & outcomes["pursuer"].map(copied)
                    & outcomes["evader"].map(copied)]
    if generation > 0 and not rows.empty:
        directory.outcomes.add(rows)
