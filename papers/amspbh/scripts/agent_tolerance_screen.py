"""The agent-tolerance screen's second arm: finished runs' agents chosen again with a tolerance, in copies.

    python papers/amspbh/scripts/agent_tolerance_screen.py SOURCE OUT --seeds 0 1 2 [--tolerance 0.05]

For each seed, ``OUT/quick-s<seed>`` links the folders of ``SOURCE/quick-s<seed>`` (members, game,
hardening, ...) except ``agents``, ``exploit`` and ``report``, copies its files (``config.toml``,
``progress.json``, ...), and holds new agents: the run's (``skyduel.runner.agents.rechoose_agents`` with the
tolerance, over the populations its recorded agents were chosen from, on its final evaluation) and, where
the run was hardened, the hardened ones (``Hardening.agent`` over the cached rounds). No game is played; the
source is only read. ``goal_table.py OUT --table-only --hardened`` then scores the new agents on the same
games, and ``skyduel exploit OUT/quick-s<seed>/agents/<role>`` measures them. An agent whose mixture equals
the source's is marked ``same_as_source`` in ``OUT/mixtures.csv``, so its exploit need not be trained twice.
A copy is for reading and exploiting only: ``skyduel harden``, ``run --resume`` or a rescore on it would
write through its links into the source run.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from skyduel.io import atomic_write_text
from skyduel.oracles.mixture_policy import AGENT_FILE
from skyduel.policy import ROLES, Role
from skyduel.runner.agents import agent_folder, read_agents, rechoose_agents
from skyduel.runner.hardening import hardened_agent_folder, hardened_records, read_hardening

KEEP_OUT = ("agents", "exploit", "report")  # entries of a run the copy holds itself


def link_run(source: Path, copy: Path) -> None:
    """``copy`` with a link to every folder of ``source`` but ``KEEP_OUT`` and a copy of every file."""
    copy.mkdir(parents=True, exist_ok=True)
    for entry in source.resolve().iterdir():
        target = copy / entry.name
        if entry.name in KEEP_OUT or target.exists():
            continue
        if entry.is_dir():
            target.symlink_to(entry)
        else:
            shutil.copy2(entry, target)


def _write(folder: Path, record: dict, probabilities: np.ndarray, value: float, worst: str,
           tolerance: float, rule: str) -> None:
    """An agent record like ``record`` with the new mixture."""
    folder.mkdir(parents=True, exist_ok=True)
    new = {**record, "probabilities": [float(p) for p in probabilities], "value": float(value),
           "worst_opponent": worst, "tolerance": tolerance, "rule": rule}
    atomic_write_text(folder / AGENT_FILE, json.dumps(new, indent=2))


def rechoose(source: Path, copy: Path, tolerance: float) -> list[dict]:
    """Write the copy's agents; one row per agent for ``mixtures.csv``."""
    link_run(source, copy)
    rows = []
    old = read_agents(source)
    for role, agent in rechoose_agents(source, old[ROLES[0]].candidates, tolerance).items():
        record = json.loads((agent_folder(source, role) / AGENT_FILE).read_text(encoding="utf-8"))
        _write(agent_folder(copy, role), record, np.asarray(agent.probabilities), agent.value,
               agent.worst_opponent, tolerance, f"{record['rule']} (tolerance {tolerance:g})")
        rows.append(_row(source.name, role.value, agent.members, old[role].probabilities,
                         agent.probabilities, agent.value))
    for role_name, record in hardened_records(source).items():
        frames = int(record["hardening"]["frames"])
        state = read_hardening(source, frames)[Role(role_name)]
        mixture, value, worst = state.agent(tolerance)
        _write(hardened_agent_folder(copy, role_name), record, mixture, value, worst, tolerance,
               f"{record['rule']} (tolerance {tolerance:g})")
        rows.append(_row(source.name, f"{role_name}-hardened", state.members, record["probabilities"],
                         mixture, value))
    return rows


def _row(run: str, agent: str, members: tuple[str, ...], old: list[float], new: np.ndarray,
         value: float) -> dict:
    """One agent's old and new mixture."""
    def text(weights: list[float] | np.ndarray) -> str:
        """The mixture's members above half a per cent."""
        return ", ".join(f"{m} {p:.2f}" for m, p in zip(members, weights, strict=True) if p > 0.005)

    return {"run": run, "agent": agent, "source mixture": text(old), "new mixture": text(new),
            "worst case": round(float(value), 4),
            "same_as_source": bool(np.allclose(old, new, atol=1e-6))}


def main() -> int:
    """Write the copies and print the mixtures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="folder holding quick-s<seed> run directories")
    parser.add_argument("out", type=Path, help="folder for the copies")
    parser.add_argument("--seeds", type=int, nargs="+", required=True)
    parser.add_argument("--tolerance", type=float, default=0.05)
    args = parser.parse_args()
    rows = []
    for seed in args.seeds:
        rows += rechoose(args.source / f"quick-s{seed}", args.out / f"quick-s{seed}", args.tolerance)
    table = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "mixtures.csv", index=False)
    print(table.to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
