"""The ablation grid's estimates over seeds on constructed cross evaluations: values, intervals, verdicts."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest

from skyduel.errors import ConfigError
from skyduel.reports import ablation_figure
from skyduel.reports.ablation import ABLATION_COLUMNS, ablation_estimates, paired_seed_counts

GAMES = 256


def _runs(grid_seeds: dict[tuple[float, float], list[int]], reference_seeds: list[int]) -> pd.DataFrame:
    """Run rows as ``skyduel compare`` names them: AMSPB runs, then each grid point's runs."""
    rows = [{"run": f"amspb-{seed}", "method": "amspb", "seed": seed, "gamma": np.nan, "eta": np.nan}
            for seed in reference_seeds]
    rows += [{"run": f"g{gamma}-e{eta}-{seed}", "method": "hedge", "seed": seed, "gamma": gamma, "eta": eta}
             for (gamma, eta), seeds in grid_seeds.items() for seed in seeds]
    frame = pd.DataFrame(rows)
    frame["pursuer"] = frame["run"] + ".P"
    frame["evader"] = frame["run"] + ".E"
    return frame


def _outcomes(runs: pd.DataFrame, pursuer_wins: dict[str, float], evader_wins: dict[str, float],
              oob: bool = False) -> pd.DataFrame:
    """Every pursuer against every evader; a grid run's pursuer catches AMSPB's evaders in
    ``pursuer_wins[run]`` of the games and its evader escapes AMSPB's pursuers in ``evader_wins[run]``
    (half of the wins by the loser's flight out when ``oob``); AMSPB against itself is even."""
    rows = []
    for pursuer_run in runs.itertuples():
        for evader_run in runs.itertuples():
            if pursuer_run.method != "amspb" and evader_run.method == "amspb":
                wins = round(pursuer_wins[pursuer_run.run] * GAMES)
            elif pursuer_run.method == "amspb" and evader_run.method != "amspb":
                wins = GAMES - round(evader_wins[evader_run.run] * GAMES)
            else:
                wins = GAMES // 2
            by_oob = wins // 2 if oob else 0
            lost_oob = (GAMES - wins) // 2 if oob else 0
            rows.append({"pursuer": pursuer_run.pursuer, "evader": evader_run.evader,
                         "capture": wins - by_oob, "evader_oob": by_oob,
                         "escape": GAMES - wins - lost_oob, "pursuer_oob": lost_oob, "episodes": GAMES})
    return pd.DataFrame(rows)


def test_three_seeds_that_win_resolve_and_one_seed_never_does() -> None:
    runs = _runs({(0.5, 4.0): [0, 1, 2], (0.7, 2.0): [2]}, [0, 1, 2])
    wins = {"g0.5-e4.0-0": 0.80, "g0.5-e4.0-1": 0.90, "g0.5-e4.0-2": 0.85, "g0.7-e2.0-2": 0.90}
    table = ablation_estimates(_outcomes(runs, wins, wins, oob=True), runs)
    assert list(table.columns) == list(ABLATION_COLUMNS)
    best = table[table["gamma"] == 0.5].iloc[0]
    assert best["seeds"] == 3
    # delta = 1/2 (P win + E win) - 1/2: each seed's own rate, on both sides
    assert best["delta_vs_amspb"] == pytest.approx(np.mean([0.80, 0.90, 0.85]) - 0.5, abs=2e-3)
    assert best["low"] < best["delta_vs_amspb"] < best["high"]
    assert best["verdict"] == "resolved: better than amspb"
    lone = table[table["gamma"] == 0.7].iloc[0]
    assert lone["seeds"] == 1 and lone["verdict"].startswith("not resolved")
    assert np.isnan(lone["vs_baselines"])


def test_the_verdict_flips_with_the_spread_over_seeds() -> None:
    runs = _runs({(0.5, 1.0): [0, 1, 2]}, [0, 1, 2])
    close = {"g0.5-e1.0-0": 0.58, "g0.5-e1.0-1": 0.60, "g0.5-e1.0-2": 0.62}
    spread = {"g0.5-e1.0-0": 0.20, "g0.5-e1.0-1": 0.60, "g0.5-e1.0-2": 1.00}
    resolved = ablation_estimates(_outcomes(runs, close, close), runs).iloc[0]
    unresolved = ablation_estimates(_outcomes(runs, spread, spread), runs).iloc[0]
    assert resolved["delta_vs_amspb"] == pytest.approx(unresolved["delta_vs_amspb"], abs=2e-3)
    assert resolved["verdict"] == "resolved: better than amspb"
    assert unresolved["verdict"].startswith("not resolved at this scale")
    assert unresolved["seeds_needed"] is None or unresolved["seeds_needed"] > 3
    figure = ablation_figure(ablation_estimates(_outcomes(runs, spread, spread), runs))
    assert "3 seeds" in " ".join(text.get_text() for text in figure.axes[0].texts)


def test_bad_input_names_the_problem() -> None:
    runs = _runs({(0.5, 1.0): [0, 0]}, [0])
    wins = {"g0.5-e1.0-0": 0.5}
    with pytest.raises(ConfigError, match="two runs of seed"):
        ablation_estimates(_outcomes(runs.drop_duplicates("run"), wins, wins), runs)
    with pytest.raises(ConfigError, match="needs 'amspb' runs"):
        ablation_estimates(pd.DataFrame(columns=runs.columns), runs[runs["method"] != "amspb"])
    with pytest.raises(ConfigError, match="lack the columns"):
        ablation_estimates(pd.DataFrame(), runs.drop(columns=["gamma"]))
    partial = _runs({(0.5, 1.0): [0]}, [0])
    outcomes = _outcomes(partial, wins, wins)
    with pytest.raises(ConfigError, match="no games of"):
        ablation_estimates(outcomes[outcomes["evader"] != "amspb-0.E"], partial)


def test_paired_compares_each_seed_with_its_own_reference_run() -> None:
    runs = _runs({(0.5, 2.0): [0, 1]}, [0, 1])
    wins = {"g0.5-e2.0-0": 0.75, "g0.5-e2.0-1": 0.75}
    outcomes = _outcomes(runs, wins, wins)
    # the seed-0 grid pursuer never catches seed 0's reference evader and catches seed 1's in 0.75
    never = (outcomes["evader"] == "amspb-0.E") & (outcomes["pursuer"] == "g0.5-e2.0-0.P")
    outcomes.loc[never, ["capture", "evader_oob", "escape", "pursuer_oob"]] = [0, 0, GAMES, 0]
    pooled = ablation_estimates(outcomes, runs).iloc[0]
    paired = ablation_estimates(outcomes, runs, paired=True).iloc[0]
    # paired: seed 0 1/2 (0.00 + 0.75) - 1/2, seed 1 1/2 (0.75 + 0.75) - 1/2; pooled: seed 0's P is 0.375
    assert paired["delta_vs_amspb"] == pytest.approx(0.5 * (-0.125 + 0.25), abs=2e-3)
    assert pooled["delta_vs_amspb"] == pytest.approx(0.5 * (0.0625 + 0.25), abs=2e-3)
    seed_one_only = runs[~((runs["method"] == "amspb") & (runs["seed"] == 0))]
    with pytest.raises(ConfigError, match="no 'amspb' run of seed 0"):
        ablation_estimates(outcomes, seed_one_only, paired=True)


def test_seeds_from_another_sitting_join_the_paired_estimate_as_if_played_together() -> None:
    """Seeds 0-1 evaluated in one sitting and seed 2 in another (only its counts kept) give the paired
    estimate of all three played together; the counts round-trip through CSV; misuse names the problem."""
    runs = _runs({(0.5, 4.0): [0, 1, 2]}, [0, 1, 2])
    wins = {"g0.5-e4.0-0": 0.80, "g0.5-e4.0-1": 0.55, "g0.5-e4.0-2": 0.95}
    outcomes = _outcomes(runs, wins, wins, oob=True)
    together = ablation_estimates(outcomes, runs, paired=True).iloc[0]
    later = runs[runs["seed"] != 2]
    counts = paired_seed_counts(outcomes, runs[runs["seed"] == 2])
    games = counts[["capture", "escape", "pursuer_oob", "evader_oob"]].sum(axis=1)
    assert sorted(counts["side"]) == ["evader", "pursuer"] and (games == GAMES).all()
    apart = ablation_estimates(outcomes, later, paired=True,
                               earlier=pd.read_csv(io.StringIO(counts.to_csv(index=False)))).iloc[0]
    assert apart["seeds"] == together["seeds"] == 3
    for column in ("delta_vs_amspb", "low", "high", "verdict"):
        assert apart[column] == together[column], column
    without = ablation_estimates(outcomes, later, paired=True).iloc[0]
    assert without["seeds"] == 2 and without["delta_vs_amspb"] != together["delta_vs_amspb"]
    with pytest.raises(ConfigError, match="seed 2 is both in the runs and in the earlier"):
        ablation_estimates(outcomes, runs, paired=True, earlier=counts)
    with pytest.raises(ConfigError, match="paired estimate only"):
        ablation_estimates(outcomes, later, earlier=counts)
    with pytest.raises(ConfigError, match="lack the columns"):
        ablation_estimates(outcomes, later, paired=True, earlier=counts.drop(columns=["side"]))
    with pytest.raises(ConfigError, match="unknown side"):
        ablation_estimates(outcomes, later, paired=True, earlier=counts.replace({"side": {"evader": "both"}}))
