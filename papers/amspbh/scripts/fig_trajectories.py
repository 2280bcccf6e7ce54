"""Fig. trajectories (simulation counterpart of the hardware figure): top views of representative engagements.

    python fig_trajectories.py runs/full/amspbh-seed0 --out figures/trajectories.png

Uses the engagements the run's report step rolled out (``report/tables/rollouts.parquet``): the final
pursuer against hover and circle evaders, the final evader against FRPN, and pursuer vs evader.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from _common import parser, save

from skyduel.errors import ConfigError
from skyduel.reports import trajectories_figure


def main() -> None:
    """Draw the stored engagements."""
    args = parser(__doc__)
    args.add_argument("run", help="finished run directory")
    args.add_argument("--out", default="figures/trajectories.png")
    options = args.parse_args()
    path = Path(options.run) / "report" / "tables" / "rollouts.parquet"
    if not path.is_file():
        raise ConfigError(f"{path} is missing: the run has not reached its report step")
    save(trajectories_figure(pd.read_parquet(path)), options.out)


if __name__ == "__main__":
    main()
