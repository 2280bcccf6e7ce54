"""Learning curves of a learning-test sweep: each grid point's pretraining win rate over frames, per role.

    python fig_sweep_curves.py runs/sample-efficiency --out figures/sample_efficiency.png

Left: the pursuer against the trajectory evaders; right: the evader against FRPN. Lines: the training
episodes' win rate (sampled actions, training conditions; a moving mean over 10 updates); dots: the
deterministic actor's checkpoint-selection score on the same mixture (``selection/win_rate``).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from _common import parser, save
from matplotlib.figure import Figure

ROLES = (("pursuer", "P-gen00", "pursuer vs trajectory evaders"), ("evader", "E-gen00", "evader vs FRPN"))


def sweep_curves_figure(runs: Path) -> Figure:
    """One panel per role, one line per finished run under ``runs``."""
    figure = Figure(figsize=(11, 4.2), constrained_layout=True)
    axes = figure.subplots(1, 2, sharey=True)
    folders = sorted(folder for folder in runs.iterdir() if (folder / "members").is_dir())
    for axis, (role, member, title) in zip(axes, ROLES, strict=True):
        for index, folder in enumerate(folders):
            log = folder / "members" / role / member / "train_log.csv"
            if not log.is_file():
                continue
            frame = pd.read_csv(log)
            label = folder.name.removeprefix("amspbh-")
            colour = f"C{index % 10}"
            axis.plot(frame["frames"] / 1e6, frame["episode/win_rate"].rolling(10, min_periods=1).mean(),
                      color=colour, label=label, linewidth=1.2)
            if "selection/win_rate" in frame:
                points = frame.dropna(subset=["selection/win_rate"])
                axis.plot(points["frames"] / 1e6, points["selection/win_rate"], "o", color=colour)
        axis.set_title(title)
        axis.set_xlabel("frames (millions)")
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("win rate")
    axes[1].legend(fontsize=7, loc="upper left")
    return figure


def main() -> None:
    """Draw the sweep's curves."""
    args = parser(__doc__)
    args.add_argument("runs", type=Path, help="the sweep's output folder")
    args.add_argument("--out", default="figures/sample_efficiency.png")
    options = args.parse_args()
    save(sweep_curves_figure(options.runs), options.out)


if __name__ == "__main__":
    main()
