"""Fig. heatmaps: pursuer win rate of generation i vs evader generation j, methods side by side.

    python fig_heatmaps.py AMSPBH=runs/full/amspbh-seed0 AMSDRL=runs/full/amsdrl-seed0 --out heatmaps.png

Reads each run's final evaluation (``game/outcomes.parquet``, condition "evaluation").
"""

from __future__ import annotations

from _common import labelled_runs, parser, read_outcomes, save

from skyduel.reports import generation_matrix, heatmaps_figure, triangularity


def main() -> None:
    """Draw the side-by-side heatmaps and print each method's triangularity index."""
    args = parser(__doc__)
    args.add_argument("runs", nargs="+", help="LABEL=RUN_DIR (one per method)")
    args.add_argument("--out", default="figures/heatmaps.png")
    options = args.parse_args()
    runs = labelled_runs(options.runs)
    matrices = {label: generation_matrix(read_outcomes(run)) for label, run in runs.items()}
    for label, matrix in matrices.items():
        print(f"{label}: triangularity {triangularity(matrix):.3f}")
    save(heatmaps_figure(matrices), options.out)


if __name__ == "__main__":
    main()
