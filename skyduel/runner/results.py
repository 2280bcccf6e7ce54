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
agents, where written), and each exploit cached by ``skyduel exploit``
under ``RUN/exploit/<target>-<frames>/target/`` (``manifest.json``, ``scores.csv``; the target is a member
``P-gen02`` or the final deployable agent ``pursuer-agent``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from skyduel.errors import ConfigError
from skyduel.reports.claims import CrossEvaluation, RunData
from skyduel.reports.tables import learned_generation
from skyduel.runner.summary import load_run_summary

__all__ = ["COMPARE_FOLDER", "RUN_FOLDER", "compared_folders", "find_runs", "read_comparison",
           "read_exploits", "read_run", "read_runs"]

RUN_FOLDER = "{method}-s{seed}"
"""The conventional folder of one run under the runs root."""
COMPARE_FOLDER = "compare"
"""The ``skyduel compare --out`` folder under the runs root."""
_EXPLOIT_COLUMNS = ["role", "generation", "kind", "frames", "exploiter", "member", "wins", "games"]


def _identity(folder: Path) -> tuple[str, int]:
    """(method name, seed) from a run directory's ``config.toml``."""
    summary = load_run_summary(folder)
    return summary.method, summary.seed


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


def read_exploits(folder: str | Path, generations: int) -> pd.DataFrame:
    """Every exploit cached under ``folder/exploit/*/target``: one row per exploiter and target member
    (columns role, generation, kind, frames, exploiter, member, wins, games); a target that is neither a
    learned member nor the run's agent (a handcrafted policy) is left out."""
    frames = []
    for manifest_path in sorted(Path(folder).glob("exploit/*/target/manifest.json")):
        scores_path = manifest_path.parent / "scores.csv"
        if not scores_path.is_file():
            continue
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        name = str(manifest["target"])
        if name.endswith("-agent"):
            kind, generation = "agent", generations
        else:
            kind, generation = "member", learned_generation(name)
            if generation is None:
                continue
        scores = pd.read_csv(scores_path)
        frames.append(pd.DataFrame({
            "role": str(manifest["role"]), "generation": int(generation), "kind": kind,
            "frames": int(manifest["frames"]), "exploiter": scores["seed"].astype(int),
            "member": scores["member"].astype(str), "wins": scores["wins"].astype(int),
            "games": scores["games"].astype(int)}))
    if not frames:
        return pd.DataFrame(columns=_EXPLOIT_COLUMNS)
    return pd.concat(frames, ignore_index=True)[_EXPLOIT_COLUMNS]


def read_run(folder: str | Path, method: str | None = None) -> RunData:
    """One finished run directory as ``RunData`` (``method``: its label, default the config's name)."""
    folder = Path(folder)
    summary = load_run_summary(folder)
    label = method or summary.method
    if not summary.finished:
        raise ConfigError(f"{label} seed {summary.seed} ({folder}) has not finished its final evaluation; "
                          f"resume it: {summary.resume_command}")
    outcomes = pd.read_parquet(folder / "game" / "outcomes.parquet")
    if "condition" in outcomes.columns:
        outcomes = outcomes[outcomes["condition"] == "evaluation"].reset_index(drop=True)
    agents = {role: agent.support() for role, agent in summary.agents.items()}
    return RunData(label, summary.seed, summary.generations, outcomes,
                   read_exploits(folder, summary.generations), str(folder), agents)


def read_runs(found: Mapping[str, Mapping[int, Path]]) -> dict[str, list[RunData]]:
    """``read_run`` of every run that ``find_runs`` found, by method."""
    return {method: [read_run(folder, method) for folder in folders.values()]
            for method, folders in found.items()}


def read_comparison(folder: str | Path, found: Mapping[str, Mapping[int, Path]]) -> CrossEvaluation | None:
    """The ``skyduel compare`` folder's outcomes and runs, relabelled with ``found``'s methods (matched by
    run folder, else by config method and seed); None when there is no comparison there."""
    folder = Path(folder)
    marker, outcomes_path = folder / "compare.json", folder / "outcomes.parquet"
    if not (marker.is_file() and outcomes_path.is_file()):
        return None
    runs = pd.DataFrame(json.loads(marker.read_text(encoding="utf-8"))["runs"])
    labels = {Path(path).resolve(): (method, seed) for method, seeds in found.items()
              for seed, path in seeds.items()}
    relabelled = []
    for row in runs.itertuples(index=False):
        match = labels.get(Path(str(row.folder)).resolve())
        if match is None and row.method in found and int(row.seed) in found[row.method]:
            match = (row.method, int(row.seed))
        if match is not None:
            relabelled.append({"run": row.run, "method": match[0], "seed": match[1], "pursuer": row.pursuer,
                               "evader": row.evader})
    outcomes = pd.read_parquet(outcomes_path)
    if "condition" in outcomes.columns:
        outcomes = outcomes[outcomes["condition"] == "evaluation"]
    return CrossEvaluation(outcomes.reset_index(drop=True),
                           pd.DataFrame(relabelled, columns=["run", "method", "seed", "pursuer", "evader"]))


def compared_folders(folder: str | Path) -> set[Path]:
    """The run folders a ``skyduel compare`` folder evaluated (empty when there is none)."""
    marker = Path(folder) / "compare.json"
    if not marker.is_file():
        return set()
    return {Path(run["folder"]).resolve() for run in json.loads(marker.read_text(encoding="utf-8"))["runs"]}
