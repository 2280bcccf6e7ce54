"""Compare every meta-solver inside PSRO on games with known answers; write a CSV table and a plot.

Games: rock-paper-scissors, biased RPS, random zero-sum games of several sizes (a few seeds each) and
Kuhn poker when OpenSpiel is installed. Every run starts both populations from one strategy (the first
pure strategy; Kuhn: the uniform random policy), uses exact payoffs and exact best responses, and records
the exact NashConv / exploitability of the meta-strategy profile in the full game after each iteration.

    python papers/meta_solvers/compare.py OUTPUT_DIR [--iterations 20] [--seeds 3] [--no-kuhn]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from skyduel.egta import PSRO, biased_rps, openspiel_available, random_zero_sum, rps
from skyduel.io import atomic_write_text, atomic_write_with
from skyduel.meta_solvers import get

# Explicit parameters per solver (iterations of PRD / RM kept moderate so the whole suite runs in minutes).
SOLVERS: dict[str, dict[str, Any]] = {
    "uniform": {},
    "latest": {},
    "hedge": {"gamma": 0.7, "eta": 2.0},
    "nash": {},
    "prd": {"iterations": 2000, "dt": 1e-2},
    "rm": {"iterations": 2000},
    "alpharank": {"alpha": 10.0, "population_size": 50},
}
RANDOM_SIZES = (10, 30, 100)


def _games(seeds: int, kuhn: bool) -> list[tuple[str, Any, Any]]:
    """Return ``(suite name, game, initial policies per role)``."""
    suite = [("rps", rps()), ("biased_rps", biased_rps())]
    for size in RANDOM_SIZES:
        suite += [(f"random{size}", random_zero_sum(size, seed)) for seed in range(seeds)]
    games = [(name, game, {role: [game.strategy(role, 0)] for role in game.roles}) for name, game in suite]
    if kuhn and openspiel_available():
        from skyduel.egta import OpenSpielGame

        game = OpenSpielGame("kuhn_poker")
        games.append(("kuhn_poker", game, {role: [game.uniform_policy(role)] for role in game.roles}))
    return games


def _run(name: str, game: Any, initial: dict[str, list[Any]], solver: str, iterations: int) -> list[dict]:
    """Run one PSRO; return one row per iteration (0 = the initial populations)."""
    oracle = game.oracle()
    psro = PSRO(game, dict.fromkeys(game.roles, oracle), get(solver, **SOLVERS[solver]), initial,
                method=solver)
    psro.update_empirical_game()
    rows = []
    for iteration in range(iterations + 1):
        if iteration:
            psro.iteration()
        profile = psro.meta_strategy_profile()
        conv = game.nash_conv({role: (psro.population(role), profile[role]) for role in game.roles})
        rows.append({"game": name, "instance": getattr(game, "name", name), "solver": solver,
                     "iteration": iteration, "population": psro.empirical.population_size(game.roles[0]),
                     "nash_conv": conv, "exploitability": conv / 2.0})
    return rows


def _plot(table: pd.DataFrame, path: Path) -> None:
    """Plot mean exploitability per iteration, one panel per game, one line per solver."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    games = list(dict.fromkeys(table["game"]))
    columns = min(3, len(games))
    rows = int(np.ceil(len(games) / columns))
    figure, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.2 * rows), squeeze=False)
    mean = table.groupby(["game", "solver", "iteration"])["exploitability"].mean().reset_index()
    for axis, game in zip(axes.flat, games, strict=False):
        for solver in SOLVERS:
            line = mean[(mean["game"] == game) & (mean["solver"] == solver)]
            axis.plot(line["iteration"], line["exploitability"].clip(lower=1e-6), label=solver)
        axis.set_yscale("log")
        axis.set_title(game)
        axis.set_xlabel("PSRO iteration")
        axis.set_ylabel("exploitability")
        axis.grid(True, alpha=0.3)
    for axis in list(axes.flat)[len(games):]:
        axis.axis("off")
    axes.flat[0].legend(fontsize=7)
    figure.suptitle("PSRO meta-solvers: exact exploitability of the meta-strategy (floored at 1e-6)")
    figure.tight_layout()
    atomic_write_with(path, lambda temporary: figure.savefig(temporary, dpi=120, format="png"))
    plt.close(figure)


def main(argv: list[str] | None = None) -> int:
    """Run the comparison and write ``meta_solvers.csv``, ``summary.csv`` and ``exploitability.png``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("output_dir", type=Path)
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--seeds", type=int, default=3, help="random games per size")
    parser.add_argument("--no-kuhn", action="store_true", help="skip Kuhn poker even if OpenSpiel is there")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    rows = []
    for name, game, initial in _games(args.seeds, not args.no_kuhn):
        for solver in SOLVERS:
            rows += _run(name, game, initial, solver, args.iterations)
        print(f"{name:<12} done ({time.perf_counter() - start:.0f} s)", flush=True)
    table = pd.DataFrame(rows)
    args.output_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.output_dir / "meta_solvers.csv", table.to_csv(index=False))
    final = table[table["iteration"] == args.iterations]
    summary = final.groupby(["game", "solver"])["exploitability"].mean().unstack("solver")[list(SOLVERS)]
    atomic_write_text(args.output_dir / "summary.csv", summary.to_csv())
    _plot(table, args.output_dir / "exploitability.png")
    with pd.option_context("display.float_format", "{:.2e}".format, "display.width", 140):
        print(f"mean exploitability after {args.iterations} iterations:\n{summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
