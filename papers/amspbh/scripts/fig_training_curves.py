"""Training curves: PPO episode win rate over cumulative frames for both roles of one run.

    python fig_training_curves.py runs/full/amspbh-seed0 --out figures/training_curves.png
"""

from __future__ import annotations

from _common import parser, save

from skyduel.reports import training_curves_figure
from skyduel.runner.summary import load_training_logs


def main() -> None:
    """Draw the curves from every member's train_log.csv."""
    args = parser(__doc__)
    args.add_argument("run", help="run directory")
    args.add_argument("--out", default="figures/training_curves.png")
    args.add_argument("--value", default="episode/win_rate", help="train_log.csv column to plot")
    options = args.parse_args()
    save(training_curves_figure(load_training_logs(options.run), options.value), options.out)


if __name__ == "__main__":
    main()
