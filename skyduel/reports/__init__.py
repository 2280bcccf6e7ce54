"""Run reports: pandas tables, matplotlib figures, report.md/report.html.

A report reads a run's final-evaluation ``EmpiricalGame`` and a ``RunSummary``; the tables and figures are
plain functions of DataFrames.
"""

from skyduel.reports.exploit import CachedExploit
from skyduel.reports.figures import (
    ablation_figure,
    cross_method_figure,
    heatmap_figure,
    heatmaps_figure,
    mixture_figure,
    training_curves_figure,
    trajectories_figure,
)
from skyduel.reports.run import RunMember, RunSummary
from skyduel.reports.tables import (
    baseline_scores,
    cross_method_summary,
    generation_label,
    generation_matrix,
    mixture_matrix,
    triangularity,
    win_rate_matrix,
)
from skyduel.reports.writer import Report, build_report, markdown_table, write_report

__all__ = [
    "CachedExploit",
    "Report",
    "RunMember",
    "RunSummary",
    "ablation_figure",
    "baseline_scores",
    "build_report",
    "cross_method_figure",
    "cross_method_summary",
    "generation_label",
    "generation_matrix",
    "heatmap_figure",
    "heatmaps_figure",
    "markdown_table",
    "mixture_figure",
    "mixture_matrix",
    "training_curves_figure",
    "trajectories_figure",
    "triangularity",
    "win_rate_matrix",
    "write_report",
]
