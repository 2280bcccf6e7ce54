"""RESULTS.md: the paper's three claims measured on finished runs of every method and seed.

    python papers/amspbh/scripts/results.py RUNS_ROOT [--out papers/amspbh/RESULTS.md]
        [--methods amspbh amspb amsdrl nash] [--seeds 0 1 2] [--run METHOD=DIR ...]
        [--compare DIR] [--evaluate] [--episodes N] [--draws 2000] [--seed 0]

Runs are found under RUNS_ROOT by their own config (``[method] name`` and ``seed``; the convention is
``RUNS_ROOT/<method>-s<seed>/``, see ``skyduel.runner.results``) or given as ``--run METHOD=DIR`` (the
label is METHOD, the seed the run's). Every method must have every seed, else the script stops naming
what is missing. The cross-method games (final members against the other methods' final members) are read
from ``--compare`` (default ``RUNS_ROOT/compare``, a ``skyduel compare`` folder); ``--evaluate`` plays
them first when that folder is missing or evaluated other runs (``skyduel.runner.cross_method.compare_runs``:
evaluation games only, no training). Without ``--evaluate`` a compare folder is used only for the run
directories it evaluated: the others' P/E vs learned are not measured, and RESULTS.md's "Not measured"
names them. Exploitability is read where ``skyduel exploit`` cached it in a run.

Writes ``--out`` (default ``papers/amspbh/RESULTS.md``), the figures it links under ``results/`` beside it
(``results_generations.png``: each generation's new member against the earlier ones and the cached
exploitability, per method with intervals; ``results_cross_method.png``: the claim (ii) headline bars
with intervals), and ``results/results_estimates.csv`` / ``results_differences.csv`` with every number,
each file written atomically. The files are named after ``--out`` (``figure_prefix``): ``RESULTS.md``
gives ``results_*``, ``RESULTS-seeds3-5.md`` gives ``results-seeds3-5_*``, so two outputs in one folder
never overwrite each other's figures or tables.
Measurement: ``skyduel.reports.claims`` (hierarchical bootstrap over seeds, then games; verdicts).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from skyduel.reports.claims import Claims

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE.parent / "RESULTS.md"
METHODS = ("amspbh", "amspb", "amsdrl", "nash")
SEEDS = (0, 1, 2)


def parse_runs(values: list[str]) -> dict[str, list[Path]]:
    """``METHOD=DIR`` arguments by method (several seeds of one method repeat its label)."""
    from skyduel.errors import ConfigError

    runs: dict[str, list[Path]] = {}
    for value in values:
        method, sep, folder = value.partition("=")
        if not sep or not method or not folder:
            raise ConfigError(f"--run {value!r}: give METHOD=DIR")
        runs.setdefault(method, []).append(Path(folder))
    return runs


def build_parser() -> argparse.ArgumentParser:
    """The command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("runs_root", nargs="?", help="folder of run directories (<method>-s<seed>/)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="the markdown file to write")
    parser.add_argument("--methods", nargs="+", default=list(METHODS),
                        help="methods in table order; the first is the reference of every difference")
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--run", action="append", default=[], metavar="METHOD=DIR",
                        help="an explicit run directory (repeat per run)")
    parser.add_argument("--compare", type=Path, help="skyduel compare folder (default RUNS_ROOT/compare)")
    parser.add_argument("--evaluate", action="store_true",
                        help="play the cross-method games when the compare folder is missing or stale")
    parser.add_argument("--episodes", type=int, help="episodes per cross-method matchup (with --evaluate)")
    parser.add_argument("--draws", type=int, default=2000, help="bootstrap draws per estimate")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap")
    return parser


def figure_prefix(out: Path) -> str:
    """The name every figure and table of ``out`` starts with: its stem, lower case (``RESULTS.md`` ->
    ``results``), so each markdown file beside another keeps its own figures."""
    return out.stem.lower()


def write_results(claims: Claims, found: dict[str, dict[int, Path]], out: Path, figures_dir: Path) -> None:
    """Write ``out`` (RESULTS.md), the figures it links and the CSV tables under ``figures_dir``, each file
    atomically (``skyduel.io``): a run killed or a disk filled mid-way leaves every file whole, the new
    version or the previous one, never a truncated table or figure."""
    from skyduel.io import atomic_write_text, atomic_write_with
    from skyduel.reports import cross_method_figure
    from skyduel.reports.claims import UNSEEN_HEADLINES, claims_markdown
    from skyduel.reports.figures import generation_claim_figure

    def save(figure, name: str) -> str:
        atomic_write_with(figures_dir / name, lambda path: figure.savefig(path, dpi=150, format="png"))
        return f"results/{name}"

    prefix = figure_prefix(out)
    figures = {"generations": save(generation_claim_figure(claims.estimates), f"{prefix}_generations.png")}
    unseen = claims.estimates[claims.estimates["metric"].isin(UNSEEN_HEADLINES)]
    if not unseen.empty:
        figures["cross_method"] = save(cross_method_figure(unseen), f"{prefix}_cross_method.png")
    atomic_write_text(figures_dir / f"{prefix}_estimates.csv", claims.estimates.to_csv(index=False))
    atomic_write_text(figures_dir / f"{prefix}_differences.csv",
                      claims.differences_frame().to_csv(index=False))
    listed = ", ".join(f"{method} s{seed}: `{os.path.relpath(path, out.parent)}`"
                       for method, seeds in found.items() for seed, path in seeds.items())
    atomic_write_text(out, claims_markdown(claims, figures, runs=listed))


def main(argv: list[str] | None = None) -> int:
    """Measure the claims and write RESULTS.md with its figures and tables."""
    from skyduel.errors import ConfigError
    from skyduel.io import AtomicWriteError
    from skyduel.reports.claims import measure_claims
    from skyduel.runner.results import COMPARE_FOLDER, compared_folders, find_runs, read_comparison, read_runs

    args = build_parser().parse_args(argv)
    try:
        explicit = parse_runs(args.run)
        methods = list(dict.fromkeys([*args.methods, *explicit]))
        if args.runs_root is None and not explicit:
            raise ConfigError("give RUNS_ROOT or --run METHOD=DIR")
        found = find_runs(args.runs_root, methods, args.seeds, explicit)
        runs = read_runs(found)
        compare = args.compare or (Path(args.runs_root) / COMPARE_FOLDER if args.runs_root else None)
        folders = [path for seeds in found.values() for path in seeds.values()]
        stale = compare is not None and compared_folders(compare) != {path.resolve() for path in folders}
        if args.evaluate and stale:
            from skyduel.runner.cross_method import compare_runs

            compare_runs(folders, compare, episodes=args.episodes, bar=True)
        cross = read_comparison(compare, found) if compare is not None else None
        claims = measure_claims(runs, cross, reference=methods[0], draws=args.draws, seed=args.seed)
    except ConfigError as error:
        print(f"results: {error}", file=sys.stderr)
        return 2
    out = Path(args.out)
    figures_dir = out.parent / "results"
    try:
        write_results(claims, found, out, figures_dir)
    except AtomicWriteError as error:  # a full disk, say: the earlier files are left as they were
        print(f"results: {error}", file=sys.stderr)
        return 1
    print(f"wrote {out} and {figures_dir}/{figure_prefix(out)}_*")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
