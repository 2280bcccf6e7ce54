"""Table: each run's final pursuer and evader against the handcrafted opponents (evaluation conditions).

    python table_final_scores.py runs/quick/amspbh-seed0 runs/quick/amspb-seed0 --out tables/final.csv
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from _common import labelled_runs, parser, read_outcomes

from skyduel.reports import baseline_scores, markdown_table
from skyduel.reports.tables import learned_generation


def _final(outcomes: pd.DataFrame, role: str) -> str:
    """The newest learned member of ``role``."""
    names = [n for n in outcomes[role].unique() if learned_generation(str(n)) is not None]
    return max(names, key=lambda n: learned_generation(str(n)))


def main() -> None:
    """Print and write the table."""
    args = parser(__doc__)
    args.add_argument("runs", nargs="+", help="LABEL=RUN_DIR or RUN_DIR")
    args.add_argument("--out", default="tables/final_scores.csv")
    options = args.parse_args()
    columns = {}
    for label, run in labelled_runs(options.runs).items():
        outcomes = read_outcomes(run)
        scores = baseline_scores(outcomes, _final(outcomes, "pursuer"), _final(outcomes, "evader"))
        columns[label] = scores.set_index(["role", "opponent"])["win_rate"]
    table = pd.DataFrame(columns)
    print(markdown_table(table))
    Path(options.out).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(options.out)
    print(f"wrote {options.out}")


if __name__ == "__main__":
    main()
