"""The Hedge ablation's grid over (gamma_h, eta_h) as estimates over seeds: ``ablation_estimates``.

Each grid point's measure is the paper's ablation panel: how much more than even the point's final members
win head-to-head against the reference method's final members (AMSPB, the uniform meta-solver),

    delta = 1/2 (P_point vs E_reference + E_point vs P_reference) - 1/2,

each side the mean win rate over the reference runs' final members of the other role (``paired``: the
reference runs of the same seed only, the matched design when every grid run forked that seed's reference
run's pretraining, ``skyduel run --fork``). One run of the grid
point per seed gives one value per seed; the mean over seeds carries the hierarchical bootstrap interval of
``skyduel.reports.claims_statistics`` (seeds resampled, then each seed's games from their Jeffreys
posterior), and its verdict against 0 ("resolved", or "not resolved at this scale" with the seeds that
would resolve it; one seed resolves nothing).

Seeds evaluated in another sitting join a paired estimate through their cells' counts
(``paired_seed_counts`` writes them, ``ablation_estimates(..., earlier=...)`` reads them back): a grid
run's paired head-to-head needs only its own two sides' games, not the other runs' members.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from skyduel.errors import ConfigError
from skyduel.reports.claims_statistics import DRAWS, OUTCOMES, Statistic, difference, estimate, win_share

__all__ = ["ABLATION_COLUMNS", "SEED_COUNT_COLUMNS", "ablation_estimates", "head_to_head_cells",
           "paired_seed_counts"]

ABLATION_COLUMNS: tuple[str, ...] = ("gamma", "eta", "seeds", "delta_vs_amspb", "low", "high", "verdict",
                                     "seeds_needed", "vs_baselines")
"""The columns of ``ablation_estimates``' frame, in order."""
_REQUIRED_RUN_COLUMNS = ("run", "method", "seed", "pursuer", "evader", "gamma", "eta")
SEED_COUNT_COLUMNS: tuple[str, ...] = ("gamma", "eta", "seed", "run", "side", "reference", *OUTCOMES)
"""The columns of ``paired_seed_counts``: one row per grid run, side (``pursuer``: the run's pursuer
against the reference run's evader; ``evader``: the reference pursuer against the run's evader) and
reference run, with that matchup's outcome counts."""


def _counts(outcomes: pd.DataFrame, pursuer: str, evader: str) -> np.ndarray:
    """The outcome counts (``OUTCOMES`` order) of one matchup of a cross evaluation."""
    row = outcomes[(outcomes["pursuer"] == pursuer) & (outcomes["evader"] == evader)]
    if row.empty:
        raise ConfigError(f"the cross evaluation has no games of {pursuer} against {evader}")
    return row[list(OUTCOMES)].sum().to_numpy(dtype=np.int64)


def head_to_head_cells(outcomes: pd.DataFrame, run: pd.Series,
                       reference: pd.DataFrame) -> tuple[np.ndarray, Statistic]:
    """One grid run's cells against the reference runs and the statistic ``delta`` over them.

    Cells: the run's pursuer against each reference evader, then each reference pursuer against the run's
    evader; ``delta`` weighs the first half's pursuer wins and the second half's evader wins 1/2 each.
    """
    first = [_counts(outcomes, run["pursuer"], evader) for evader in reference["evader"]]
    second = [_counts(outcomes, pursuer, run["evader"]) for pursuer in reference["pursuer"]]
    return _sides(first, second)


def _sides(first: Sequence[np.ndarray], second: Sequence[np.ndarray]) -> tuple[np.ndarray, Statistic]:
    """The cells of the pursuer side then the evader side, and ``delta`` over them (each side's cells
    weighted equally, each side 1/2)."""
    if not first or len(first) != len(second):
        raise ConfigError(f"a head-to-head needs as many pursuer-side as evader-side cells, at least one "
                          f"(got {len(first)} and {len(second)})")
    size = len(first)
    pursuer_weights = [0.5 / size] * size + [0.0] * size
    evader_weights = [0.0] * size + [0.5 / size] * size
    pursuer_share, evader_share = win_share("pursuer", pursuer_weights), win_share("evader", evader_weights)

    def statistic(counts: np.ndarray) -> np.ndarray:
        return pursuer_share(counts) + evader_share(counts) - 0.5

    return np.vstack([*first, *second]), statistic


def _same_seed_references(baseline: pd.DataFrame, run: pd.Series, reference: str) -> pd.DataFrame:
    """The reference runs of ``run``'s seed (the paired design); none is an error that names the run."""
    against = baseline[baseline["seed"] == int(run["seed"])]
    if against.empty:
        raise ConfigError(f"paired: no {reference!r} run of seed {int(run['seed'])} for {run['run']}")
    return against


def paired_seed_counts(outcomes: pd.DataFrame, runs: pd.DataFrame, reference: str = "amspb") -> pd.DataFrame:
    """The paired head-to-head's cells of every grid run (``SEED_COUNT_COLUMNS``): what a later sitting
    needs to add these seeds to its own (``ablation_estimates(..., earlier=...)``)."""
    baseline = runs[runs["method"] == reference]
    rows = []
    for _, run in runs[runs["method"] != reference].iterrows():
        for _, other in _same_seed_references(baseline, run, reference).iterrows():
            for side, pursuer, evader in (("pursuer", run["pursuer"], other["evader"]),
                                          ("evader", other["pursuer"], run["evader"])):
                counts = dict(zip(OUTCOMES, _counts(outcomes, pursuer, evader).tolist(), strict=True))
                rows.append({"gamma": float(run["gamma"]), "eta": float(run["eta"]), "seed": int(run["seed"]),
                             "run": run["run"], "side": side, "reference": other["run"], **counts})
    return pd.DataFrame(rows, columns=list(SEED_COUNT_COLUMNS))


def _earlier_cells(earlier: pd.DataFrame, gamma: float,
                   eta: float) -> dict[int, tuple[np.ndarray, Statistic]]:
    """The cells and statistic of each seed of grid point (gamma, eta) in ``earlier``."""
    missing = [column for column in SEED_COUNT_COLUMNS if column not in earlier.columns]
    if missing:
        raise ConfigError(f"earlier seed counts lack the columns {missing}")
    own = earlier[np.isclose(earlier["gamma"], gamma) & np.isclose(earlier["eta"], eta)]
    cells = {}
    for run_seed, rows in own.groupby("seed", sort=True):
        unknown = sorted(set(rows["side"]) - {"pursuer", "evader"})
        if unknown:
            raise ConfigError(f"earlier seed counts: unknown side(s) {unknown} (pursuer or evader)")
        if rows["run"].nunique() != 1:
            raise ConfigError(f"earlier seed counts: gamma={gamma:g}, eta={eta:g} seed {run_seed} has two "
                              f"runs ({sorted(rows['run'].unique())})")
        sides = [list(rows[rows["side"] == side][list(OUTCOMES)].to_numpy(dtype=np.int64))
                 for side in ("pursuer", "evader")]
        cells[int(run_seed)] = _sides(*sides)
    return cells


def ablation_estimates(outcomes: pd.DataFrame, runs: pd.DataFrame, scores: pd.DataFrame | None = None, *,
                       reference: str = "amspb", paired: bool = False, earlier: pd.DataFrame | None = None,
                       draws: int = DRAWS, level: float = 0.95, seed: int = 0) -> pd.DataFrame:
    """Per grid point (gamma, eta): seeds, mean ``delta`` over seeds with its interval and verdict against 0,
    and ``vs_baselines`` (the mean of the runs' ``P vs traj.``, ``P vs APF`` and ``E vs FRPN`` scores).

    ``outcomes``: a cross evaluation's counts (``skyduel compare``); ``runs``: one row per run with columns
    run, method, seed, pursuer, evader, gamma, eta (the reference runs' method is ``reference``); ``scores``:
    ``cross_method_scores``' long frame (run, metric, value), or None for no ``vs_baselines``; ``paired``:
    each grid run against the reference runs of its own seed (a seed without one is an error);
    ``earlier``: ``paired_seed_counts`` of seeds evaluated in another sitting, added to their grid points
    (paired only; a seed in both is an error). ``vs_baselines`` stays the mean over ``runs`` alone.
    """
    missing = [column for column in _REQUIRED_RUN_COLUMNS if column not in runs.columns]
    if missing:
        raise ConfigError(f"ablation_estimates: runs lack the columns {missing}")
    baseline = runs[runs["method"] == reference]
    grid = runs[runs["method"] != reference]
    if baseline.empty or grid.empty:
        raise ConfigError(f"ablation_estimates: needs {reference!r} runs and grid runs "
                          f"(got {len(baseline)} and {len(grid)})")
    if earlier is not None and not paired:
        raise ConfigError("ablation_estimates: earlier seeds join the paired estimate only (paired=True)")
    rows = []
    for (gamma, eta), point in grid.groupby(["gamma", "eta"], sort=True):
        repeated = point["seed"][point["seed"].duplicated()].tolist()
        if repeated:
            raise ConfigError(f"grid point gamma={gamma:g}, eta={eta:g} has two runs of seed(s) {repeated}")
        cells, statistics = {}, {}
        for _, run in point.iterrows():
            run_seed = int(run["seed"])
            against = _same_seed_references(baseline, run, reference) if paired else baseline
            cells[run_seed], statistics[run_seed] = head_to_head_cells(outcomes, run, against)
        for run_seed, (counts, statistic) in (_earlier_cells(earlier, gamma, eta) if earlier is not None
                                              else {}).items():
            if run_seed in cells:
                raise ConfigError(f"grid point gamma={gamma:g}, eta={eta:g}: seed {run_seed} is both in the "
                                  "runs and in the earlier seed counts")
            cells[run_seed], statistics[run_seed] = counts, statistic
        label = f"hedge-g{gamma:g}-e{eta:g}"
        estimated = estimate(label, "delta vs " + reference, cells, statistics, draws=draws, level=level,
                             seed=seed)
        versus_zero = difference(estimated, 0.0)
        rows.append({"gamma": float(gamma), "eta": float(eta), "seeds": len(cells),
                     "delta_vs_amspb": estimated.mean, "low": versus_zero.low, "high": versus_zero.high,
                     "verdict": versus_zero.verdict.replace(f"{label} > 0", "better than " + reference)
                     .replace(f"{label} < 0", "worse than " + reference),
                     "seeds_needed": versus_zero.seeds_needed,
                     "vs_baselines": _baseline_score(scores, point["run"])})
    return pd.DataFrame(rows, columns=list(ABLATION_COLUMNS))


def _baseline_score(scores: pd.DataFrame | None, names: Sequence[str]) -> float:
    """The mean of the runs' scores against the handcrafted baselines (NaN without scores)."""
    if scores is None:
        return float("nan")
    handcrafted = scores["metric"].isin(["P vs traj.", "P vs APF", "E vs FRPN"])
    own = scores[scores["run"].isin(list(names)) & handcrafted]
    return float(own["value"].mean()) if not own.empty else float("nan")
