"""Fig. opponent mixture: the Hedge sampler's distribution per generation, pursuer (a) and evader (b).

    python fig_opponent_mixture.py runs/full/amspbh-seed0 --out figures/opponent_mixture.png
"""

from __future__ import annotations

from _common import parser, read_mixtures, save

from skyduel.reports import mixture_figure, mixture_matrix


def main() -> None:
    """Draw the stacked bars of one run's mixtures."""
    args = parser(__doc__)
    args.add_argument("run", help="run directory (AMSPBH)")
    args.add_argument("--out", default="figures/opponent_mixture.png")
    options = args.parse_args()
    mixtures = read_mixtures(options.run)
    tables = {"(a) pursuer training": mixture_matrix(mixtures, "pursuer"),
              "(b) evader training": mixture_matrix(mixtures, "evader")}
    for title, table in tables.items():
        print(title)
        print(table.round(2).to_string())
    save(mixture_figure(tables), options.out)


if __name__ == "__main__":
    main()
