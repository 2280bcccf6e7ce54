"""Finished run directories of several methods and seeds, read into the plain data of
``skyduel.reports.claims`` (what ``papers/amspbh/scripts/results.py`` measures the paper's claims on).

Layout under a runs root (``RUNS_ROOT``)::

    RUNS_ROOT/<method>-s<seed>/    one finished run directory per method and seed (skyduel run --out ...)
    RUNS_ROOT/compare/             the cross-method evaluation of their final members (skyduel compare)

A run is identified by its own ``config.toml`` (``[method] name`` and ``seed``), so any folder name under
the root works; ``<method>-s<seed>`` is the convention (``skyduel run``'s default
``<method>-seed<seed>`` works as well). Runs given explicitly as ``METHOD=DIR`` take the
method label from the argument and the seed from the config. Per run: ``game/outcomes.parquet`` (final
evaluation rows), ``progress.json`` (it must have finished), ``agents/<role>/agent.json`` (the deployable
agents, where written; a role's hardened agent, ``agents/<role>-hardened``, takes its place where the run
was hardened), and each exploit cached by ``skyduel exploit`` under ``RUN/exploit/<target>-<frames>/target/``
(``manifest.json``, ``scores.csv``; the target is a member ``P-gen02`` or the final deployable agent,
``pursuer-agent`` or ``pursuer-hardened``), read with ``skyduel.runner.exploit``'s readers. The outcomes,
a compare folder's ``compare.json`` and the exploit caches are checked as they are read: a missing or
damaged one is a ``ConfigError`` naming the file and the problem.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from skyduel.config import read_toml
from skyduel.errors import ConfigError
from skyduel.reports.claims import CrossEvaluation, RunData
from skyduel.reports.tables import learned_generation
from skyduel.runner.exploit import cached_exploits, read_exploit_result, read_manifest
from skyduel.runner.hardening import read_hardened_agents
from skyduel.runner.summary import load_run_summary

__all__ = ["COMPARE_FOLDER", "RUN_FOLDER", "compared_folders", "find_runs", "read_comparison",
           "read_exploits", "read_run", "read_runs"]

RUN_FOLDER = "{method}-s{seed}"
"""The conventional folder of one run under the runs root."""
COMPARE_FOLDER = "compare"
"""The ``skyduel compare --out`` folder under the runs root."""
_EXPLOIT_COLUMNS = ["role", "generation", "kind", "frames", "exploiter", "member", "wins", "games"]


def _identity(folder: Path) -> tuple[str, int]:
    """(method name, seed) from a run directory's ``config.toml`` alone (``[method] name``, or the preset
    form ``method = "name"``, and ``seed``, as ``load_run_summary`` reads them); nothing else is read."""
    path = folder / "config.toml"
    config = read_toml(path, "run config")
    method = config.get("method", {})
    name = method if isinstance(method, str) else method.get("name", "?") if isinstance(method, dict) else "?"
    try:
        seed = int(config.get("seed", 0))
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: seed must be an integer, got {config.get('seed')!r}") from None
    return str(name), seed


def find_runs(root: str | Path | None, methods: Sequence[str], seeds: Sequence[int],
              explicit: Mapping[str, Sequence[str | Path]] | None = None) -> dict[str, dict[int, Path]]:
    """The run directory of every method and seed: explicit ``METHOD=DIR`` runs first, then the runs under
    ``root``; raise ``ConfigError`` naming each missing method and seed, or two runs of one."""
    found: dict[str, dict[int, Path]] = {}
    sources: dict[tuple[str, int], Path] = {}

    def add(method: str, seed: int, folder: Path) -> None:
        if (method, seed) in sources:
            raise ConfigError(f"two runs of {method} seed {seed}: {sources[method, seed]} and {folder}; "
                              "keep one or pass the one to use with --run")
        sources[method, seed] = folder
        found.setdefault(method, {})[seed] = folder

    for method, folders in (explicit or {}).items():
        for folder in map(Path, folders):
            if not (folder / "config.toml").is_file():
                raise ConfigError(f"--run {method}={folder}: not a run directory (no config.toml)")
            add(method, _identity(folder)[1], folder)
    if root is not None:
        root = Path(root)
        if not root.is_dir():
            raise ConfigError(f"{root}: no such runs folder")
        for folder in sorted(path for path in root.iterdir() if (path / "config.toml").is_file()):
            method, seed = _identity(folder)
            if method in (explicit or {}) or method not in methods or seed not in seeds:
                continue
            add(method, seed, folder)
    missing = [f"{method} seed {seed}" for method in methods for seed in seeds
               if seed not in found.get(method, {})]
    if missing:
        where = f" under {root} (expected {Path(str(root)) / RUN_FOLDER})" if root is not None else ""
        raise ConfigError(f"no finished run directory for {', '.join(missing)}{where}; run them "
                          "(skyduel run CONFIG --seed S --out DIR), pass --run METHOD=DIR, or narrow "
                          "--methods/--seeds")
    return {method: dict(sorted(found[method].items())) for method in methods}


def _same_mixture(manifest: Mapping, agent: Mapping[str, float] | None) -> bool:
    """Whether an exploit's target mixture (its manifest) is the agent's support (None: nothing to check)."""
    if agent is None:
        return True
    trained = {str(name): float(p) for name, p in zip(manifest["members"], manifest["mixture"], strict=True)
               if float(p) > 1e-6}
    return trained.keys() == agent.keys() and all(abs(trained[m] - agent[m]) <= 1e-6 for m in agent)


def read_exploits(folder: str | Path, generations: int, hardened: Sequence[str] = (),
                  agents: Mapping[str, Mapping[str, float]] | None = None) -> pd.DataFrame:
    """Every target exploit cached under ``folder/exploit`` (``skyduel.runner.exploit.cached_exploits``,
    kind ``target``), read with ``read_manifest`` and ``read_exploit_result`` and their checks (a damaged
    manifest or ``scores.csv`` is a ``ConfigError`` naming it; only exploiters scored against every target
    member count): one row per exploiter and target member (columns role, generation, kind, frames,
    exploiter, member, wins, games). The run's agent of a role is its hardened agent (``<role>-hardened``)
    for the roles in ``hardened``, else ``<role>-agent``; the other one's exploits are left out, as is a
    target that is neither a learned member nor the agent (a handcrafted policy). With ``agents`` (each
    role's agent support), an agent exploit trained against another mixture (the agent was chosen again
    after it, say with another tolerance or more hardening rounds) is left out as stale."""
    frames = []
    for _, kind, path in cached_exploits(Path(folder)):
        if kind != "target":
            continue
        manifest = read_manifest(path)
        result = read_exploit_result(path)
        agent_target = f"{result.role}-hardened" if result.role in hardened else f"{result.role}-agent"
        if result.target == agent_target:
            if not _same_mixture(manifest, (agents or {}).get(result.role)):
                continue
            target_kind, generation = "agent", generations
        elif result.target.endswith(("-agent", "-hardened")):
            continue
        else:
            target_kind, generation = "member", learned_generation(result.target)
            if generation is None:
                continue
        members = [str(name) for name in manifest["members"]]
        for score in result.scores:
            frames.append(pd.DataFrame({
                "role": result.role, "generation": int(generation), "kind": target_kind,
                "frames": int(manifest["frames"]), "exploiter": int(score.seed), "member": members,
                "wins": np.asarray(score.wins, dtype=np.int64),
                "games": np.asarray(score.games, dtype=np.int64)}))
    if not frames:
        return pd.DataFrame(columns=_EXPLOIT_COLUMNS)
    return pd.concat(frames, ignore_index=True)[_EXPLOIT_COLUMNS]


def _read_outcomes(path: Path) -> pd.DataFrame:
    """An outcomes parquet file's evaluation rows; a missing or unreadable one is a ``ConfigError`` naming
    it."""
    if not path.is_file():
        raise ConfigError(f"{path}: no outcomes file (the final evaluation's games)")
    try:
        outcomes = pd.read_parquet(path)
    except Exception as error:  # pyarrow raises its own ArrowInvalid / OSError kinds for a damaged file
        raise ConfigError(f"{path}: unreadable outcomes ({type(error).__name__}: {error})") from None
    if "condition" in outcomes.columns:
        outcomes = outcomes[outcomes["condition"] == "evaluation"]
    return outcomes.reset_index(drop=True)


_COMPARE_KEYS = ("run", "method", "seed", "pursuer", "evader", "folder")


def _compare_runs(marker: Path) -> list[dict]:
    """The ``runs`` of a ``skyduel compare`` folder's ``compare.json``, checked; a damaged file is a
    ``ConfigError`` naming it and the problem."""
    try:
        stored = json.loads(marker.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ConfigError(f"{marker}: unreadable compare record ({error}); run `skyduel compare` again"
                          ) from None
    runs = stored.get("runs") if isinstance(stored, dict) else None
    if not isinstance(runs, list):
        raise ConfigError(f"{marker}: damaged compare record (no list of runs); run `skyduel compare` again")
    for index, run in enumerate(runs):
        missing = [key for key in _COMPARE_KEYS if not isinstance(run, dict) or key not in run]
        if missing:
            raise ConfigError(f"{marker}: damaged compare record (run {index} has no "
                              f"{', '.join(missing)}); run `skyduel compare` again")
    return runs


def read_run(folder: str | Path, method: str | None = None) -> RunData:
    """One finished run directory as ``RunData`` (``method``: its label, default the config's name)."""
    folder = Path(folder)
    summary = load_run_summary(folder)
    label = method or summary.method
    if not summary.finished:
        raise ConfigError(f"{label} seed {summary.seed} ({folder}) has not finished its final evaluation; "
                          f"resume it: {summary.resume_command}")
    outcomes = _read_outcomes(folder / "game" / "outcomes.parquet")
    agents = {role: agent.support() for role, agent in summary.agents.items()}
    hardened = {role.value: agent.support() for role, agent in read_hardened_agents(folder).items()}
    agents.update(hardened)  # the hardened agent replaces the run's
    return RunData(label, summary.seed, summary.generations, outcomes,
                   read_exploits(folder, summary.generations, tuple(hardened), agents), str(folder), agents)


def read_runs(found: Mapping[str, Mapping[int, Path]]) -> dict[str, list[RunData]]:
    """``read_run`` of every run that ``find_runs`` found, by method."""
    return {method: [read_run(folder, method) for folder in folders.values()]
            for method, folders in found.items()}


def read_comparison(folder: str | Path, found: Mapping[str, Mapping[int, Path]]) -> CrossEvaluation | None:
    """The ``skyduel compare`` folder's outcomes and runs, relabelled with ``found``'s methods; None when
    there is no comparison there.

    A run is matched by its run directory only: a compare folder that evaluated other directories (an
    older run of the same method and seed, say) played other members, so its games do not measure these
    runs. Each of ``found``'s runs it lacks is left unmatched (its ``P/E vs learned`` is not measured) and
    the ``CrossEvaluation``'s notes say so, naming the folder, so that ``RESULTS.md`` does too."""
    folder = Path(folder)
    marker, outcomes_path = folder / "compare.json", folder / "outcomes.parquet"
    if not (marker.is_file() and outcomes_path.is_file()):
        return None
    runs = _compare_runs(marker)
    by_folder = {Path(str(run["folder"])).resolve(): run for run in runs}
    relabelled, lacking = [], []
    for method, seeds in found.items():
        for seed, path in seeds.items():
            run = by_folder.get(Path(path).resolve())
            if run is None:
                lacking.append(f"{method} seed {seed} ({path})")
                continue
            relabelled.append({"run": run["run"], "method": method, "seed": seed, "pursuer": run["pursuer"],
                               "evader": run["evader"]})
    notes = ()
    if lacking:
        notes = (f"the compare folder {folder} evaluated other run directories, not {'; '.join(lacking)}: "
                 "P/E vs learned not measured for those runs (play the games again: results.py --evaluate, "
                 "or skyduel compare)",)
    return CrossEvaluation(_read_outcomes(outcomes_path),
                           pd.DataFrame(relabelled, columns=["run", "method", "seed", "pursuer", "evader"]),
                           notes)


def compared_folders(folder: str | Path) -> set[Path]:
    """The run folders a ``skyduel compare`` folder evaluated (empty when there is none)."""
    marker = Path(folder) / "compare.json"
    if not marker.is_file():
        return set()
    return {Path(str(run["folder"])).resolve() for run in _compare_runs(marker)}
