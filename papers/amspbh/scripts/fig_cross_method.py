"""Fig. cross-method bars: final members of every run against the other methods' and handcrafted opponents.

    python fig_cross_method.py runs/full/amspbh-seed{0,1,2} runs/full/amspb-seed{0,1,2} \
        runs/full/amsdrl-seed{0,1,2} --out figures/cross_method

Evaluates (1024 episodes per matchup by default, evaluation conditions) with ``skyduel compare`` and
writes ``cross_method.png``, the tables and a report into ``--out``. Several seeds per method are
aggregated: bars are the mean over seeds with a 95% bootstrap interval over seeds as error bars (dots: the
worst seed); ``cross_method_summary.csv`` holds mean, min, low, high, std and seeds per method and metric.
"""

from __future__ import annotations

from _common import parser

from skyduel.reports import cross_method_summary
from skyduel.reports.tables import summary_with_intervals
from skyduel.runner.cross_method import compare_runs


def main() -> None:
    """Run the comparison and print the per-method means."""
    args = parser(__doc__)
    args.add_argument("runs", nargs="+", help="finished run directories (all methods, all seeds)")
    args.add_argument("--out", default="figures/cross_method")
    args.add_argument("--episodes", type=int, default=None)
    options = args.parse_args()
    result = compare_runs(options.runs, options.out, episodes=options.episodes, bar=True)
    summary = cross_method_summary(result.scores)
    summary.to_csv(result.folder / "cross_method_summary.csv", index=False)
    print(summary_with_intervals(summary).to_string())
    print("mean over seeds [95% bootstrap interval over seeds]")
    print(f"wrote {result.folder / 'figures' / 'cross_method.png'}")


if __name__ == "__main__":
    main()
