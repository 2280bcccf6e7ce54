"""Fig. ablation: Hedge (gamma_h, eta_h) grid relative to AMSPB, and win rate against handcrafted baselines.

    python fig_ablation.py --amspb runs/full/amspb-seed{0,1,2} \
        --grid runs/full/ablation/hedge-g*-e*-seed* --out figures/ablation

Every run is evaluated with ``skyduel compare`` (final members vs each other and the baselines). Left
panel: the mean over seeds of 1/2 (P_run vs E_AMSPB + E_run vs P_AMSPB) - 1/2, i.e. how much more than
even a grid point wins head-to-head against the AMSPB runs' final policies (every AMSPB run given;
``--paired``: the AMSPB run of the same seed only), with
its 95% interval over seeds and games and its verdict (``skyduel.reports.ablation``). Right panel: the
mean of P vs traj., P vs APF and E vs FRPN. Writes ``ablation.csv`` (one row per grid point, with the
means over its runs of P vs APF, E vs FRPN, P vs learned and E vs learned beside, and their number
``runs_here``) and
``ablation.png`` into ``--out`` (``ablation_paired.*`` with ``--paired``).

``--paired`` also writes ``ablation_paired_seeds.csv``: each grid run's two sides' outcome counts against
its seed's AMSPB run (``skyduel.reports.ablation.paired_seed_counts``). ``--earlier-seeds FILE ...``
adds such files' seeds, evaluated in another sitting, to the paired estimates (a seed in both is an
error); the means against the baselines and the learned members stay those of the runs given here
(``runs_here`` counts them, and the right panel's title says so).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
from _common import parser, save

from skyduel.reports import ablation_figure
from skyduel.reports.ablation import ablation_estimates, paired_seed_counts
from skyduel.runner import RunDirectory
from skyduel.runner.cross_method import compare_runs, cross_method_scores


def main() -> None:
    """Compare the AMSPB and grid runs and draw the two panels."""
    args = parser(__doc__)
    args.add_argument("--amspb", nargs="+", required=True, help="AMSPB run directories (the reference)")
    args.add_argument("--grid", nargs="+", required=True, help="Hedge runs with varied gamma, eta")
    args.add_argument("--out", default="figures/ablation")
    args.add_argument("--episodes", type=int, default=None)
    args.add_argument("--paired", action="store_true",
                      help="each grid run against the AMSPB run of its own seed (grid runs that forked it)")
    args.add_argument("--reuse", action="store_true",
                      help="read the games of an earlier call on the same runs from --out")
    args.add_argument("--earlier-seeds", nargs="+", default=[], metavar="CSV",
                      help="ablation_paired_seeds.csv files of other sittings to add (with --paired)")
    options = args.parse_args()
    if options.earlier_seeds and not options.paired:
        raise SystemExit("--earlier-seeds joins the paired estimate: add --paired")
    folders = [*options.amspb, *options.grid]
    if options.reuse:
        runs = pd.DataFrame(json.loads((Path(options.out) / "compare.json").read_text())["runs"])
        given = sorted(str(RunDirectory.open(folder).root) for folder in folders)
        if sorted(runs["folder"]) != given:
            raise SystemExit(f"--reuse: {options.out} compared other runs ({sorted(runs['folder'])})")
        outcomes = pd.read_parquet(Path(options.out) / "outcomes.parquet")
        scores = cross_method_scores(outcomes, runs)
    else:
        result = compare_runs(folders, options.out, episodes=options.episodes, bar=True)
        outcomes, scores = result.outcomes, result.scores
        runs = pd.DataFrame(json.loads((Path(options.out) / "compare.json").read_text())["runs"])
    solvers = [RunDirectory.open(folder).config.method.meta_solver for folder in runs["folder"]]
    runs["gamma"] = [getattr(solver, "gamma", np.nan) for solver in solvers]
    runs["eta"] = [getattr(solver, "eta", np.nan) for solver in solvers]
    runs["method"] = ["amspb" if solver.name == "uniform" else "hedge" for solver in solvers]
    earlier = pd.concat([pd.read_csv(path) for path in options.earlier_seeds]) if options.earlier_seeds \
        else None
    table = ablation_estimates(outcomes, runs, scores, paired=options.paired, earlier=earlier)
    if options.paired:
        seeds_file = Path(options.out) / "ablation_paired_seeds.csv"
        paired_seed_counts(outcomes, runs).to_csv(seeds_file, index=False)
    per_run = scores.pivot_table(index="run", columns="metric", values="value")
    shown = [metric for metric in ("P vs APF", "E vs FRPN", "P vs learned", "E vs learned")
             if metric in per_run.columns]
    grouped = runs.join(per_run[shown], on="run").groupby(["gamma", "eta"], as_index=False)
    counts = grouped.size().rename(columns={"size": "runs_here"})
    means = grouped[shown].mean().merge(counts, on=["gamma", "eta"])
    table = table.merge(means, on=["gamma", "eta"], how="left")
    print(table.round(3).to_string(index=False))
    name = "ablation_paired" if options.paired else "ablation"
    table.to_csv(Path(options.out) / f"{name}.csv", index=False)
    title = "win rate vs handcrafted" + (" (this call's runs)" if earlier is not None else "")
    save(ablation_figure(table, title), Path(options.out) / f"{name}.png")


if __name__ == "__main__":
    main()
