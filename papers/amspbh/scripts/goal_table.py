"""The unexploitable-agents goal table over seeds: run a config on each seed, exploit its deployable agents,
and print every goal column with its interval, the minimum and mean over seeds, and whether it is met.

    python papers/amspbh/scripts/goal_table.py OUT [--seeds 0 1 2 3 4 5] [--config FILE]
        [--exploit-frames 4000000] [--exploit-seeds 0 1 2] [--exploit-workers 2] [--no-exploit] [--table-only]
        [--hardened]

``--hardened`` scores the agents ``skyduel harden RUN`` wrote (``RUN/agents/<role>-hardened``) in place of
the run's own, role by role where they exist.

Every cell comes from the run's final evaluation (evaluation spawn, nominal dynamics, deterministic actors;
the paper's win rule) or from ``skyduel.runner.exploit``:

- Deployable pursuer (the run's Nash agent, ``RUN/agents/pursuer``): expected win rate against hover,
  circle, lemniscate and APF (unseen under the paper's pretraining), and its margin over FRPN on the same
  games against each held-out evader (goal >= -0.05); a 4M-frame exploiter's win rate against it minus the
  same exploiter's against FRPN (goal <= +0.05).
- Deployable evader: escape rate against FRPN, margin over APF against each held-out pursuer (goal >=
  -0.05), and a same-budget exploiter's win rate against it (reported with its interval, no goal).
- No forgetting: per role, the final member against every handcrafted opponent of its population minus the
  best earlier member's rate (the worst such margin; goal >= -0.05).
- Diagnostics without a goal: the share of each agent's held-out losses that are its own flight out of the
  arena (``pursuer_oob`` for the pursuer agent, ``evader_oob`` for the evader agent).

Cells read "value [low, high]" (95%: Wilson for one matchup, the agent's normal approximation for a
mixture, a bootstrap over exploiter seeds and games for exploitability). Seeds 3-5 are confirmation seeds:
never tune a setting on them. Writes ``OUT/goal_table.csv`` and ``OUT/goal_table.md``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from _common import evaluation_win_rates, write_machine_table
from quick_seeds import run_seed

from skyduel.egta.deployable import agent_win_rates
from skyduel.runner import load_run_config
from skyduel.runner.agents import read_agents
from skyduel.runner.summary import load_evaluation_game

POOL_EVADERS = ("hover", "circle", "lemniscate", "apf")
GOALS = {"P vs hover": 0.98, "P vs circle": 0.95, "P vs lemniscate": 0.90, "P vs apf": 0.80,
         "P held-out margin": -0.05, "P exploit minus FRPN's": 0.05, "E vs frpn": 0.80,
         "E held-out margin": -0.05, "forgetting margin": -0.05}
UPPER_GOALS = {"P exploit minus FRPN's"}  # columns whose goal is an upper bound
CONFIRMATION_SEEDS = {3, 4, 5}


def heldout_names() -> dict[str, tuple[str, ...]]:
    """The held-out pool by the scored role (empty before the pool exists)."""
    try:
        from skyduel.oracles.heldout import HELDOUT_POOL
    except ImportError:
        return {"pursuer": (), "evader": ()}
    return {str(getattr(role, "value", role)): tuple(names) for role, names in HELDOUT_POOL.items()}


def cell(value: float, low: float | None = None, high: float | None = None) -> tuple[float, str]:
    """A numeric value and its "value [low, high]" text."""
    if low is None or not np.isfinite(value):
        return value, f"{value:.2f}" if np.isfinite(value) else "n/a"
    return value, f"{value:.2f} [{low:.2f}, {high:.2f}]"


def forgetting_margin(rates: pd.DataFrame, generations: int, handcrafted: dict[str, list[str]]) -> float:
    """The worst margin, over roles and handcrafted population opponents, of the final member over the best
    earlier member (pursuer win rates for pursuers, escape rates for evaders)."""
    margins = []
    for role, opponents in handcrafted.items():
        prefix = "P" if role == "pursuer" else "E"
        names = [f"{prefix}-gen{g:02d}" for g in range(generations + 1)]
        for opponent in opponents:
            own = (rates.loc[names, opponent] if role == "pursuer" else 1.0 - rates.loc[opponent, names])
            margins.append(float(own.iloc[-1] - own.iloc[:-1].max()))
    return min(margins) if margins else float("nan")


def own_oob_share(game: Any, agent: Any, opponents: tuple[str, ...]) -> float:
    """Of the agent's expected losses to ``opponents`` (final evaluation), the share it lost by flying out
    of the arena itself (the report's per-opponent ``own out of bounds`` summed over the opponents, over
    their summed loss rates: exact while every matchup has the same number of games)."""
    from skyduel.reports.agents import own_out_of_bounds

    out_of_bounds = own_out_of_bounds(game, agent)
    rates = agent_win_rates(game, agent)
    present = [name for name in opponents if name in rates.index]
    lost = float((1.0 - rates.loc[present, "win_rate"]).sum())
    if out_of_bounds is None or lost <= 0:
        return float("nan")
    return float(out_of_bounds.loc[present].sum()) / lost


def agents_of(folder: Path, hardened: bool) -> dict[str, Any]:
    """The run's deployable agents by role name; with ``hardened``, the ``skyduel harden`` agent of each
    role that has one in its place (``RUN/agents/<role>-hardened``)."""
    from skyduel.runner.hardening import read_hardened_agents

    agents = {role.value: agent for role, agent in read_agents(folder).items()}
    if hardened:
        agents.update({role.value: agent for role, agent in read_hardened_agents(folder).items()})
    return agents


def agent_path(folder: Path, role: str, hardened: bool) -> Path:
    """The folder of the agent ``agents_of`` picks for ``role``."""
    from skyduel.runner.hardening import hardened_agent_folder

    path = hardened_agent_folder(folder, role)
    return path if hardened and (path / "agent.json").is_file() else folder / "agents" / role


def exploit_cells(folder: Path, out: Path, frames: int, seeds: list[int],
                  workers: int = 2, hardened: bool = False) -> dict[str, tuple[float, str]]:
    """Exploit both agents of a run and FRPN (cached once in ``out``), ``workers`` exploiters at once in
    worker processes; the goal cells."""
    from skyduel.distributed.executor_world import process_world
    from skyduel.runner.exploit import (
        ExploitRequest,
        exploit_folder,
        exploit_in_world,
        reference_target,
        resolve_target,
    )

    def exploit_into(config: Any, target: Any, root: Path, cache: Path) -> Any:
        with process_world(config, cache / "members", workers) as world:
            return exploit_in_world(config, target, root, cache, request, world)

    cells = {}
    results = {}
    config = load_run_config(folder / "config.toml")
    request = ExploitRequest(frames, tuple(seeds), config.evaluation.final_episodes)
    for role in ("pursuer", "evader"):
        resolved = resolve_target(str(agent_path(folder, role, hardened)))
        results[role] = exploit_into(resolved.config, resolved.target, resolved.target_root,
                                     exploit_folder(resolved, frames) / "target")
    frpn = exploit_into(config, reference_target("pursuer"), Path("."), out / f"exploit-frpn-{frames}")
    gap = results["pursuer"].mean_win_rate - frpn.mean_win_rate
    cells["P exploit minus FRPN's"] = cell(gap)
    cells["P exploit"] = cell(results["pursuer"].mean_win_rate, *results["pursuer"].seed_interval())
    cells["FRPN exploit"] = cell(frpn.mean_win_rate, *frpn.seed_interval())
    cells["E exploit"] = cell(results["evader"].mean_win_rate, *results["evader"].seed_interval())
    return cells


def seed_cells(folder: Path, hardened: bool = False) -> dict[str, tuple[float, str]]:
    """The goal cells of one finished run directory (without exploitability); ``hardened``: of its hardened
    agents where ``skyduel harden`` wrote them."""
    config = load_run_config(folder / "config.toml")
    game = load_evaluation_game(folder)
    agents = agents_of(folder, hardened)
    rates = evaluation_win_rates(folder)
    pursuer = agent_win_rates(game, agents["pursuer"])
    evader = agent_win_rates(game, agents["evader"])
    cells = {f"P vs {name}": cell(*pursuer.loc[name, ["win_rate", "low", "high"]]) for name in POOL_EVADERS
             if name in pursuer.index}
    cells["E vs frpn"] = cell(*evader.loc["frpn", ["win_rate", "low", "high"]])
    heldout = heldout_names()
    p_margins = [pursuer.loc[n, "win_rate"] - rates.loc["frpn", n] for n in heldout["pursuer"]
                 if n in pursuer.index]
    e_margins = [evader.loc[n, "win_rate"] - (1.0 - rates.loc[n, "apf"]) for n in heldout["evader"]
                 if n in evader.index]
    cells["P held-out margin"] = cell(min(p_margins) if p_margins else float("nan"))
    cells["E held-out margin"] = cell(min(e_margins) if e_margins else float("nan"))
    handcrafted = {"pursuer": list(config.pretrain.pursuer_opponents),
                   "evader": list(config.pretrain.evader_opponents)}
    cells["forgetting margin"] = cell(forgetting_margin(rates, config.generations, handcrafted))
    # Diagnostics without a goal: how much of each agent's held-out losses are its own out-of-bounds.
    cells["P held-out losses by own OOB"] = cell(own_oob_share(game, agents["pursuer"], heldout["pursuer"]))
    cells["E held-out losses by own OOB"] = cell(own_oob_share(game, agents["evader"], heldout["evader"]))
    return cells


def goal_table(out: Path, seeds: list[int], exploit: dict | None,
               hardened: bool = False) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Numbers and display text: one row per seed, then min, mean, goal and met."""
    values, texts = {}, {}
    for seed in seeds:
        folder = out / f"quick-s{seed}"
        cells = seed_cells(folder, hardened)
        if exploit is not None:
            cells.update(exploit_cells(folder, out, exploit["frames"], exploit["seeds"],
                                       exploit.get("workers", 2), hardened))
        label = f"seed {seed}" + (" (confirmation)" if seed in CONFIRMATION_SEEDS else "")
        values[label] = {key: value for key, (value, _) in cells.items()}
        texts[label] = {key: text for key, (_, text) in cells.items()}
    numbers = pd.DataFrame(values).T
    display = pd.DataFrame(texts).T
    for name, row in (("min", numbers.min()), ("mean", numbers.mean())):
        numbers.loc[name] = row
        display.loc[name] = row.map(lambda v: f"{v:.2f}" if np.isfinite(v) else "n/a")
    goals = pd.Series({k: v for k, v in GOALS.items() if k in numbers.columns})
    display.loc["goal"] = [(("<= " if c in UPPER_GOALS else ">= ") + f"{goals[c]:.2f}") if c in goals else ""
                           for c in display.columns]
    met = []
    for column in display.columns:
        if column not in goals:
            met.append("")
            continue
        worst = numbers[column].iloc[:len(seeds)]
        ok = (worst.max() <= goals[column]) if column in UPPER_GOALS else (worst.min() >= goals[column])
        met.append("yes" if ok else "no")
    display.loc["met on every seed"] = met
    return numbers, display


def main() -> int:
    """Run the seeds, exploit their agents and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="folder holding one run directory per seed (quick-s<seed>)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4, 5])
    parser.add_argument("--config", help="run config TOML (default: the embedded quick default)")
    parser.add_argument("--exploit-frames", type=int, default=4_000_000)
    parser.add_argument("--exploit-seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--exploit-workers", type=int, default=2,
                        help="exploiters trained at once in worker processes (default 2)")
    parser.add_argument("--no-exploit", action="store_true", help="leave the exploitability columns out")
    parser.add_argument("--table-only", action="store_true", help="read existing runs, start none")
    parser.add_argument("--hardened", action="store_true",
                        help="score each run's hardened agents (`skyduel harden`) where it has them")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if not args.table_only:
        for seed in args.seeds:
            run_seed(out, seed, args.config)
    exploit = None if args.no_exploit else {"frames": args.exploit_frames, "seeds": args.exploit_seeds,
                                            "workers": args.exploit_workers}
    numbers, display = goal_table(out, args.seeds, exploit, args.hardened)
    numbers.to_csv(out / "goal_table.csv")
    write_machine_table(display, out / "goal_table.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
