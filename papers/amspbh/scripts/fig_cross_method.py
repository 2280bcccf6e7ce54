"""Fig. cross-method bars: final members of every run against the other methods' and handcrafted opponents.

    python fig_cross_method.py runs/full/amspbh-seed{0,1,2} runs/full/amspb-seed{0,1,2} \
        runs/full/amsdrl-seed{0,1,2} --out figures/cross_method

Evaluates (1024 episodes per matchup by default, evaluation conditions) with ``skyduel compare`` and
writes ``cross_method.png``, the tables and a report into ``--out``.
"""

from __future__ import annotations

from _common import parser

from skyduel.egta.reports import cross_method_summary
from skyduel.runner.compare import compare_runs


def main() -> None:
    """Run the comparison and print the per-method means."""
    args = parser(__doc__)
    args.add_argument("runs", nargs="+", help="finished run directories (all methods, all seeds)")
    args.add_argument("--out", default="figures/cross_method")
    args.add_argument("--episodes", type=int, default=None)
    options = args.parse_args()
    result = compare_runs(options.runs, options.out, episodes=options.episodes, bar=True)
    summary = cross_method_summary(result.scores)
    print(summary.pivot_table(index="method", columns="metric", values="mean", sort=False).round(3))
    print(f"wrote {result.folder / 'figures' / 'cross_method.png'}")


if __name__ == "__main__":
    main()
