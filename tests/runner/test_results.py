"""Claims over constructed run directories: finding runs by method and seed, reading outcomes, exploits and
a comparison, and ``papers/amspbh/scripts/results.py`` writing RESULTS.md with its figures."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skyduel.errors import ConfigError
from skyduel.oracles.heldout import HELDOUT_POOL
from skyduel.policy import Role
from skyduel.reports.claims import CrossEvaluation, measure_claims
from skyduel.runner.cross_method import cross_method_scores
from skyduel.runner.results import find_runs, read_comparison, read_run, read_runs
from skyduel.runner.rundir import RunDirectory
from tests.papers import load_script
from tests.runner.conftest import build_toy_config

GAMES = 200


def _row(pursuer: str, evader: str, pursuer_rate: float, games: int = GAMES) -> dict:
    """Outcome counts of one matchup: the pursuer captures ``pursuer_rate`` of the games."""
    capture = round(pursuer_rate * games)
    return {"pursuer": pursuer, "evader": evader, "condition": "evaluation", "capture": capture,
            "escape": games - capture, "pursuer_oob": 0, "evader_oob": 0, "episodes": games}


def make_run(root: Path, method: str, seed: int, *, apf: float = 0.5, new: float = 0.8,
             generations: int = 2, heldout: bool = True) -> Path:
    """A finished run directory with a hand-written final evaluation: every later learned member beats
    the earlier ones with win rate ``new``, the final pursuer beats APF with ``apf``."""
    folder = root / f"{method}-s{seed}"
    RunDirectory.create(folder, build_toy_config(method, generations, seed))
    (folder / "progress.json").write_text(json.dumps({"completed": ["final/evaluate"]}))
    rows = []
    for i in range(generations + 1):
        for j in range(generations + 1):
            rate = 0.5 if i == j else (new if i > j else 1.0 - new)
            rows.append(_row(f"P-gen{i:02d}", f"E-gen{j:02d}", rate))
        rows.append(_row(f"P-gen{i:02d}", "apf", apf if i == generations else 0.3))
        if heldout:
            for k, name in enumerate(HELDOUT_POOL[Role.PURSUER]):
                rows.append(_row(f"P-gen{i:02d}", name, 0.9 if (i + k) % 2 else 0.1))
            for name in HELDOUT_POOL[Role.EVADER]:
                rows.append(_row(name, f"E-gen{i:02d}", 0.4))
    pd.DataFrame(rows).to_parquet(folder / "game" / "outcomes.parquet", index=False)
    return folder


def make_exploit(folder: Path, target: str, role: str, frames: int, rates: list[float],
                 members: list[str] | None = None, games: int = 100,
                 mixture: list[float] | None = None) -> Path:
    """A cached ``skyduel exploit`` target folder as ``exploit_in_world`` writes it (the manifest of
    ``skyduel.runner.exploit._manifest``, ``scores.csv``): one exploiter per rate, which wins that share of
    its ``games`` against every target member (default: the target itself, or for an agent the final
    member of ``role``)."""
    path = folder / "exploit" / f"{target}-{frames}" / "target"
    path.mkdir(parents=True)
    members = members or ([target] if "-gen" in target or target == "frpn"
                          else ["P-gen02" if role == "pursuer" else "E-gen02"])
    manifest = {"target": target, "role": role, "members": members,
                "mixture": mixture or [1.0 / len(members)] * len(members), "digests": [""] * len(members),
                "frames": frames, "games": games, "oracle": "ppo", "world": "quadrotor", "seed_of_games": 0}
    (path / "manifest.json").write_text(json.dumps(manifest, indent=2))
    pd.DataFrame([{"seed": k, "exploiter": f"X-seed{k}", "member": member, "wins": round(games * rate),
                   "games": games} for k, rate in enumerate(rates) for member in members]
                 ).to_csv(path / "scores.csv", index=False)
    return path


def _apf(claims, method: str = "amspbh") -> pd.Series:
    """The ``P vs APF`` estimate row of ``method``."""
    rows = claims.estimates
    return rows[(rows["method"] == method) & (rows["metric"] == "P vs APF")].iloc[0]


def test_bootstrap_over_run_directories_gives_the_mean_and_shrinks_with_seeds(tmp_path: Path) -> None:
    rates = [0.4, 0.6, 0.5, 0.7, 0.3, 0.5]
    for seed, rate in enumerate(rates):
        make_run(tmp_path, "amspbh", seed, apf=rate)
    few = measure_claims(read_runs(find_runs(tmp_path, ["amspbh"], [0, 1])), draws=1000)
    many = measure_claims(read_runs(find_runs(tmp_path, ["amspbh"], list(range(6)))), draws=1000)
    assert _apf(few)["mean"] == pytest.approx(0.5) and _apf(many)["mean"] == pytest.approx(0.5)
    assert _apf(few)["seeds"] == 2 and _apf(many)["seeds"] == 6
    assert _apf(many)["high"] - _apf(many)["low"] < _apf(few)["high"] - _apf(few)["low"]
    assert _apf(many)["low"] < 0.5 < _apf(many)["high"]
    generation = many.estimates.set_index(["method", "metric"])
    assert generation.loc[("amspbh", "P new vs earlier, gen 2"), "mean"] == pytest.approx(0.8)
    assert generation.loc[("amspbh", "E new vs earlier, mean"), "mean"] == pytest.approx(0.8)
    # pursuer profiles alternate capture / escape per held-out evader: two distinct ones
    assert generation.loc[("amspbh", "P distinct held-out profiles"), "mean"] == 2
    assert generation.loc[("amspbh", "E distinct held-out profiles"), "mean"] == 1


def test_method_difference_verdict_flips_with_the_data(tmp_path: Path) -> None:
    for seed in range(3):
        make_run(tmp_path / "ahead", "amspbh", seed, apf=0.8 + 0.05 * seed)
        make_run(tmp_path / "ahead", "amsdrl", seed, apf=0.2 + 0.05 * seed)
        make_run(tmp_path / "tied", "amspbh", seed, apf=0.45 + 0.05 * seed)
        make_run(tmp_path / "tied", "amsdrl", seed, apf=0.45 + 0.05 * (2 - seed))
    verdicts = {}
    for case in ("ahead", "tied"):
        claims = measure_claims(read_runs(find_runs(tmp_path / case, ["amspbh", "amsdrl"], [0, 1, 2])),
                                draws=1000)
        frame = claims.differences_frame().set_index(["metric", "comparison"])
        verdicts[case] = frame.loc[("P vs APF", "amspbh - amsdrl")]
    assert verdicts["ahead"]["verdict"] == "resolved: amspbh > amsdrl"
    assert verdicts["ahead"]["difference"] == pytest.approx(0.6)
    assert verdicts["tied"]["verdict"] == "not resolved at this scale"
    assert verdicts["tied"]["low"] < 0 < verdicts["tied"]["high"]


def test_missing_method_or_seed_is_named(tmp_path: Path) -> None:
    for seed in range(3):
        make_run(tmp_path, "amspbh", seed)
    make_run(tmp_path, "amsdrl", 0)
    make_run(tmp_path, "amsdrl", 1)
    with pytest.raises(ConfigError, match=r"amsdrl seed 2, amspb seed 0, amspb seed 1, amspb seed 2"):
        find_runs(tmp_path, ["amspbh", "amsdrl", "amspb"], [0, 1, 2])
    shutil.copytree(tmp_path / "amspbh-s0", tmp_path / "amspbh-s0-again")
    with pytest.raises(ConfigError, match="two runs of amspbh seed 0"):
        find_runs(tmp_path, ["amspbh"], [0])
    unfinished = make_run(tmp_path / "other", "amspb", 0)
    (unfinished / "progress.json").write_text(json.dumps({"completed": []}))
    with pytest.raises(ConfigError, match=r"amspb seed 0 .* has not finished"):
        read_run(unfinished)


def test_explicit_runs_take_the_given_label(tmp_path: Path) -> None:
    a, b = make_run(tmp_path, "amspbh", 0), make_run(tmp_path, "amspbh", 1)
    found = find_runs(None, ["hedge-g0.5"], [0, 1], {"hedge-g0.5": [a, b]})
    assert found == {"hedge-g0.5": {0: a, 1: b}}
    assert {run.method for run in read_runs(found)["hedge-g0.5"]} == {"hedge-g0.5"}


def test_exploits_are_read_per_generation_and_the_fall_is_judged(tmp_path: Path) -> None:
    for seed in range(3):
        folder = make_run(tmp_path, "amspbh", seed)
        make_exploit(folder, "P-gen00", "pursuer", 1000, [0.9, 0.85, 0.95])
        make_exploit(folder, "pursuer-agent", "pursuer", 1000, [0.2 + 0.05 * seed, 0.25, 0.3])
        make_exploit(folder, "frpn", "pursuer", 1000, [0.5])  # a handcrafted target: not a generation
    run = read_run(tmp_path / "amspbh-s0")
    assert set(zip(run.exploits["generation"], run.exploits["kind"], strict=True)) == {(0, "member"),
                                                                                       (2, "agent")}
    claims = measure_claims(read_runs(find_runs(tmp_path, ["amspbh"], [0, 1, 2])), draws=1000)
    rows = claims.estimates.set_index("metric")
    assert rows.loc["P exploited, gen 0 member (1000 frames)", "mean"] == pytest.approx(0.9)
    assert rows.loc["P exploited, gen 2 agent (1000 frames)", "mean"] == pytest.approx(0.8 / 3)
    fall = [d for d in claims.differences if d.metric.startswith("P exploited:")]
    assert len(fall) == 1 and fall[0].verdict == "resolved: amspbh gen 2 < amspbh gen 0"


def test_a_hardened_agent_replaces_the_runs_agent_and_its_exploits(tmp_path: Path) -> None:
    """Where ``skyduel harden`` wrote ``agents/pursuer-hardened``, the claims read that agent's mixture and
    its exploits as the run's agent; the run agent's own exploits are left out, and so is an exploit of
    another mixture than the hardened agent's (stale after the agent was chosen again)."""
    from skyduel.egta.deployable import DeployableAgent

    folder = make_run(tmp_path, "amspbh", 0)
    hardened = DeployableAgent("pursuer", ("frpn", "P-gen02"), (0.4, 0.6), 0.3, "E-gen01", "P-gen02", 0.2,
                               ("E-gen00", "E-gen01"), ("frpn",))
    (folder / "agents" / "pursuer-hardened").mkdir(parents=True)
    (folder / "agents" / "pursuer-hardened" / "agent.json").write_text(json.dumps(hardened.to_dict()))
    make_exploit(folder, "pursuer-agent", "pursuer", 1000, [0.9])
    path = make_exploit(folder, "pursuer-hardened", "pursuer", 1000, [0.3], members=["frpn", "P-gen02"],
                        mixture=[0.4, 0.6])
    make_exploit(folder, "evader-agent", "evader", 1000, [0.1])
    run = read_run(folder)
    assert run.agents["pursuer"] == {"frpn": 0.4, "P-gen02": 0.6}
    agent_rows = run.exploits[run.exploits["kind"] == "agent"]
    assert set(agent_rows["role"]) == {"pursuer", "evader"}
    pursuer = agent_rows[agent_rows["role"] == "pursuer"]
    assert set(pursuer["member"]) == {"frpn", "P-gen02"} and (pursuer["wins"] == 30).all()
    manifest = json.loads((path / "manifest.json").read_text())  # an exploit of an earlier hardened mixture
    (path / "manifest.json").write_text(json.dumps({**manifest, "mixture": [0.5, 0.5]}))
    stale = read_run(folder).exploits
    assert set(stale.loc[stale["kind"] == "agent", "role"]) == {"evader"}


def test_exploits_cached_on_some_seeds_are_judged_on_those_seeds_named(tmp_path: Path) -> None:
    for seed in range(5):
        folder = make_run(tmp_path, "amspbh", seed)
        make_exploit(folder, "pursuer-agent", "pursuer", 1000, [0.2, 0.25])
        if seed >= 2:  # the generation-0 member's exploits only on seeds 2-4
            make_exploit(folder, "P-gen00", "pursuer", 1000, [0.9, 0.95])
    claims = measure_claims(read_runs(find_runs(tmp_path, ["amspbh"], list(range(5)))), draws=500)
    rows = claims.estimates.set_index("metric")
    named = "P exploited, gen {} ({} frames, seeds 2, 3, 4)"
    assert rows.loc[named.format("0 member", 1000), "seeds"] == 3  # not dropped for seeds 0 and 1
    assert rows.loc[named.format("2 agent", 1000), "mean"] == pytest.approx(0.225)
    assert not any(metric.startswith("P exploited") and "seeds" not in metric for metric in rows.index)
    fall = [d for d in claims.differences if d.metric.startswith("P exploited:")]
    assert len(fall) == 1 and "seeds 2, 3, 4" in fall[0].metric  # paired on the same three seeds
    folder = tmp_path / "amspbh-s1"
    make_exploit(folder, "P-gen00", "pursuer", 1000, [0.9, 0.95])
    rows = measure_claims(read_runs(find_runs(tmp_path, ["amspbh"], list(range(5)))),
                          draws=500).estimates.set_index("metric")
    assert rows.loc[named.format("0 member", 1000).replace("2, 3, 4", "1, 2, 3, 4"), "seeds"] == 4


def test_exploits_are_read_with_the_exploit_cache_checks(tmp_path: Path) -> None:
    folder = make_run(tmp_path, "amspbh", 0)
    path = make_exploit(folder, "pursuer-agent", "pursuer", 1000, [0.2, 0.4],
                        members=["P-gen01", "P-gen02"])
    make_exploit(folder, "frpn", "pursuer", 1000, [0.5])  # handcrafted: read (checked) but left out
    scores = pd.read_csv(path / "scores.csv")
    # a third exploiter scored against P-gen01 only (killed before P-gen02): it does not count
    partial = pd.DataFrame([{"seed": 2, "exploiter": "X-seed2", "member": "P-gen01", "wins": 100,
                             "games": 100}])
    pd.concat([scores, partial]).to_csv(path / "scores.csv", index=False)
    reference = folder / "exploit" / "pursuer-agent-1000" / "reference"
    reference.mkdir()  # the reference exploit of the same cache folder is not a generation's target
    (reference / "manifest.json").write_text((path / "manifest.json").read_text())
    exploits = read_run(folder).exploits
    assert sorted(exploits["exploiter"].unique()) == [0, 1]
    assert set(exploits["kind"]) == {"agent"} and set(exploits["generation"]) == {2}
    assert exploits.groupby("exploiter")["wins"].sum().to_dict() == {0: 40, 1: 80}
    assert set(exploits["member"]) == {"P-gen01", "P-gen02"} and set(exploits["games"]) == {100}
    manifest = json.loads((path / "manifest.json").read_text())
    del manifest["members"]
    (path / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ConfigError, match=r"pursuer-agent-1000/target/manifest.json: damaged exploit "
                                          r"manifest \(no members\)"):
        read_run(folder)


def test_damaged_outcomes_and_compare_record_are_named(tmp_path: Path) -> None:
    folder = make_run(tmp_path, "amspbh", 0)
    found = find_runs(tmp_path, ["amspbh"], [0])
    compare = _comparison(tmp_path, found)
    (compare / "compare.json").write_text("{\"runs\": [")
    with pytest.raises(ConfigError, match=r"compare/compare.json: unreadable compare record"):
        read_comparison(compare, found)
    (compare / "compare.json").write_text(json.dumps({"folders": []}))
    with pytest.raises(ConfigError, match=r"compare/compare.json: damaged compare record \(no list of runs"):
        read_comparison(compare, found)
    (compare / "compare.json").write_text(json.dumps({"runs": [{"run": "a", "method": "amspbh"}]}))
    with pytest.raises(ConfigError, match=r"run 0 has no seed, pursuer, evader, folder"):
        read_comparison(compare, found)
    (folder / "game" / "outcomes.parquet").write_bytes(b"PAR1 not a parquet file")
    with pytest.raises(ConfigError, match=r"amspbh-s0/game/outcomes.parquet: unreadable outcomes"):
        read_run(folder)
    (folder / "game" / "outcomes.parquet").unlink()
    with pytest.raises(ConfigError, match=r"amspbh-s0/game/outcomes.parquet: no outcomes file"):
        read_run(folder)


def test_runs_are_identified_by_their_config_alone(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import skyduel.runner.results as results

    make_run(tmp_path, "amspbh", 3)
    monkeypatch.setattr(results, "load_run_summary", lambda *a, **k: pytest.fail("read the whole run"))
    assert find_runs(tmp_path, ["amspbh"], [3]) == {"amspbh": {3: tmp_path / "amspbh-s3"}}
    (tmp_path / "amspbh-s3" / "config.toml").write_text("seed = [")
    with pytest.raises(ConfigError, match=r"amspbh-s3/config.toml is not valid TOML"):
        find_runs(tmp_path, ["amspbh"], [3])


def test_bootstrap_draws_must_be_positive(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    make_run(tmp_path, "amspbh", 0)
    runs = read_runs(find_runs(tmp_path, ["amspbh"], [0]))
    with pytest.raises(ConfigError, match=r"--draws.*at least 1 draw per estimate, got 0"):
        measure_claims(runs, draws=0)
    assert _script().main([str(tmp_path), "--methods", "amspbh", "--seeds", "0", "--draws", "-5",
                           "--out", str(tmp_path / "RESULTS.md")]) == 2
    assert "at least 1 draw per estimate, got -5" in capsys.readouterr().err
    assert not (tmp_path / "RESULTS.md").exists()


def test_deployable_agent_is_scored_by_its_mixture(tmp_path: Path) -> None:
    from skyduel.egta.deployable import DeployableAgent
    from skyduel.runner.agents import agent_folder

    for seed in range(2):
        folder = make_run(tmp_path, "amspbh", seed, apf=0.9)
        agent = DeployableAgent("pursuer", ("P-gen00", "P-gen01", "P-gen02"), (0.0, 0.5, 0.5), 0.5, "E-gen02",
                                "P-gen02", 0.5, ("E-gen00", "E-gen01", "E-gen02"))
        agent_folder(folder, "pursuer").mkdir(parents=True)
        (agent_folder(folder, "pursuer") / "agent.json").write_text(json.dumps(agent.to_dict()))
    claims = measure_claims(read_runs(find_runs(tmp_path, ["amspbh"], [0, 1])), draws=500)
    rows = claims.estimates.set_index("metric")
    assert rows.loc["P agent vs APF", "mean"] == pytest.approx(0.5 * 0.3 + 0.5 * 0.9)
    # P-gen01 and P-gen02 alternate 0.9 / 0.1 over jink, sidestep, wall_runner: means 0.633 and 0.367
    assert rows.loc["P agent vs held-out", "mean"] == pytest.approx(0.5)
    assert "E agent vs held-out" not in rows.index  # no evader agent written
    assert any("'E agent vs held-out' not measured" in note for note in claims.notes)


def _committed_run(source: Path, folder: Path) -> Path:
    """A run directory rebuilt from the slimmed copy of a real quick run under ``papers/amspbh/results``."""
    (folder / "game").mkdir(parents=True)
    for name in ("config.toml", "progress.json", "mixtures.parquet"):
        shutil.copy(source / name, folder / name)
    shutil.copy(source / "outcomes.parquet", folder / "game" / "outcomes.parquet")
    for role in ("pursuer", "evader"):
        (folder / "agents" / role).mkdir(parents=True)
        shutil.copy(source / "agents" / f"{role}.json", folder / "agents" / role / "agent.json")
    for cached in (source / "exploit").glob("*-target"):
        shutil.copytree(cached, folder / "exploit" / cached.name.removesuffix("-target") / "target")
    return folder


def _rate(counts: pd.DataFrame, pursuer: str, evader: str, role: str) -> float:
    """``role``'s win rate in one matchup of summed outcome counts: the pursuer wins by capture or evader
    OOB, the evader by escape or pursuer OOB."""
    row = counts.loc[(pursuer, evader)]
    wins = row["capture"] + row["evader_oob"] if role == "pursuer" else row["escape"] + row["pursuer_oob"]
    return float(wins / row.sum())


def _profiles(counts: pd.DataFrame, role: str) -> int:
    """Distinct rows of majority outcomes (ties: the first column) of ``role``'s three learned members
    against each held-out opponent."""
    rows = set()
    for g in range(3):
        member = f"{role[0].upper()}-gen{g:02d}"
        pairs = [(member, o) if role == "pursuer" else (o, member) for o in HELDOUT_POOL[Role(role)]]
        rows.add(tuple(counts.loc[pair].idxmax() for pair in pairs))
    return len(rows)


def _exploited(cached: Path) -> float:
    """Mean over exploiters scored against every target member of their win rate, from the files."""
    members = set(json.loads((cached / "manifest.json").read_text())["members"])
    scores = pd.read_csv(cached / "scores.csv")
    complete = [rows for _, rows in scores.groupby("seed") if members <= set(rows["member"])]
    return float(np.mean([rows["wins"].sum() / rows["games"].sum() for rows in complete]))


def _committed_expectations(sources: list[Path]) -> dict[str, float]:
    """The claims' means recomputed by hand from the committed quick runs' own files (outcome counts,
    exploit ``scores.csv``), mean over the runs."""
    columns = ["capture", "escape", "pursuer_oob", "evader_oob"]
    values: dict[str, list[float]] = {}
    for source in sources:
        frame = pd.read_parquet(source / "outcomes.parquet")
        counts = frame[frame["condition"] == "evaluation"].groupby(["pursuer", "evader"])[columns].sum()
        found = {
            "P new vs earlier, gen 2": np.mean([_rate(counts, "P-gen02", f"E-gen{j:02d}", "pursuer")
                                                for j in range(2)]),
            "E new vs earlier, gen 1": _rate(counts, "P-gen00", "E-gen01", "evader"),
            "E vs held-out": np.mean([_rate(counts, name, "E-gen02", "evader")
                                      for name in HELDOUT_POOL[Role.EVADER]]),
            "P vs held-out": np.mean([_rate(counts, "P-gen02", name, "pursuer")
                                      for name in HELDOUT_POOL[Role.PURSUER]]),
            "P distinct held-out profiles": _profiles(counts, "pursuer"),
            "E distinct held-out profiles": _profiles(counts, "evader"),
            **{f"{role[0].upper()} exploited, gen 2 agent (4M frames)":
               _exploited(source / "exploit" / f"{role}-agent-4000000-target")
               for role in ("pursuer", "evader")},
        }
        for metric, value in found.items():
            values.setdefault(metric, []).append(float(value))
    return {metric: float(np.mean(found)) for metric, found in values.items()}


def test_claims_on_the_committed_quick_runs(tmp_path: Path) -> None:
    from skyduel.runner.store import pursuer_win_rate

    results = Path(__file__).resolve().parents[2] / "papers" / "amspbh" / "results"
    sources = [results / f"quick-paper-pretraining-seed{seed}" for seed in (0, 1)]
    if not all((source / "outcomes.parquet").is_file() for source in sources):
        pytest.skip("the committed quick runs are not in this checkout")
    for seed, source in enumerate(sources):
        _committed_run(source, tmp_path / f"amspbh-s{seed}")
    runs = read_runs(find_runs(tmp_path, ["amspbh"], [0, 1]))
    claims = measure_claims(runs, draws=500)
    rows = claims.estimates.set_index("metric")
    expected = []
    for run in runs["amspbh"]:
        apf = run.outcomes[(run.outcomes["pursuer"] == "P-gen02") & (run.outcomes["evader"] == "apf")]
        expected.append(float(pursuer_win_rate(apf).iloc[0]))
    assert rows.loc["P vs APF", "mean"] == pytest.approx(np.mean(expected))
    assert rows.loc["P agent vs APF", "mean"] == pytest.approx(np.mean(expected))  # agent: P-gen02 alone
    for metric, value in _committed_expectations(sources).items():
        assert rows.loc[metric, "mean"] == pytest.approx(value), metric
    assert claims.notes == ("no cross-method evaluation (skyduel compare): P/E vs learned not measured",)
    out = tmp_path / "paper" / "RESULTS.md"
    assert _script().main([str(tmp_path), "--methods", "amspbh", "--seeds", "0", "1", "--out", str(out),
                           "--draws", "300"]) == 0
    assert "E exploited, gen 2 agent (4M frames)" in out.read_text()


def _comparison(tmp_path: Path, found: dict) -> Path:
    """A hand-written ``skyduel compare`` folder over ``found``'s runs: amspbh's final pursuer captures
    amsdrl's final evader in 0.9 of the games, amsdrl's captures amspbh's in 0.2."""
    folder = tmp_path / "compare"
    folder.mkdir()
    runs, rows = [], []
    for method, seeds in found.items():
        for seed, path in seeds.items():
            runs.append({"run": f"{method}-s{seed}-{len(runs)}", "method": method, "seed": seed,
                         "pursuer": f"{method}-s{seed}.P-gen02", "evader": f"{method}-s{seed}.E-gen02",
                         "folder": str(path)})
    for mine in runs:
        for theirs in runs:
            rate = 0.9 if mine["method"] == "amspbh" else 0.2
            rows.append(_row(mine["pursuer"], theirs["evader"], 0.5 if mine is theirs else rate))
    (folder / "compare.json").write_text(json.dumps({"runs": runs}))
    pd.DataFrame(rows).to_parquet(folder / "outcomes.parquet", index=False)
    return folder


def test_cross_method_scores_agree_with_compare(tmp_path: Path) -> None:
    for seed in range(2):
        make_run(tmp_path, "amspbh", seed)
        make_run(tmp_path, "amsdrl", seed)
    found = find_runs(tmp_path, ["amspbh", "amsdrl"], [0, 1])
    cross = read_comparison(_comparison(tmp_path, found), found)
    assert isinstance(cross, CrossEvaluation) and len(cross.runs) == 4
    claims = measure_claims(read_runs(found), cross, draws=500)
    ours = claims.estimates.set_index(["method", "metric"])["mean"]
    scores = cross_method_scores(cross.outcomes, cross.runs)
    theirs = scores.groupby(["method", "metric"])["value"].mean()
    for metric in ("P vs learned", "E vs learned"):
        for method in ("amspbh", "amsdrl"):
            assert ours[(method, metric)] == pytest.approx(theirs[(method, metric)])
    assert ours[("amspbh", "P vs learned")] == pytest.approx(0.9)
    assert ours[("amspbh", "balanced")] == pytest.approx(0.8)  # E vs learned: 1 - 0.2


def test_a_compare_folder_of_other_run_directories_is_not_used_for_them(tmp_path: Path) -> None:
    for seed in range(2):
        make_run(tmp_path / "old", "amspbh", seed)
        make_run(tmp_path / "old", "amsdrl", seed)
        make_run(tmp_path / "new", "amspbh", seed)
    old = find_runs(tmp_path / "old", ["amspbh", "amsdrl"], [0, 1])
    compare = _comparison(tmp_path, old)  # played the old amspbh runs' members
    found = {"amspbh": find_runs(tmp_path / "new", ["amspbh"], [0, 1])["amspbh"], "amsdrl": old["amsdrl"]}
    cross = read_comparison(compare, found)
    assert set(zip(cross.runs["method"], cross.runs["seed"], strict=True)) == {("amsdrl", 0), ("amsdrl", 1)}
    assert len(cross.notes) == 1 and f"the compare folder {compare} evaluated other run directories" in \
        cross.notes[0]
    for seed in (0, 1):
        assert f"amspbh seed {seed} ({tmp_path / 'new' / f'amspbh-s{seed}'})" in cross.notes[0]
    claims = measure_claims(read_runs(found), cross, draws=200)
    assert cross.notes[0] in claims.notes
    measured = set(zip(claims.estimates["method"], claims.estimates["metric"], strict=True))
    assert ("amspbh", "P vs learned") not in measured and ("amspbh", "balanced") not in measured
    assert read_comparison(compare, old).notes == ()  # the runs it did evaluate: nothing to say


def _script():
    """The script as a module."""
    return load_script("results")


def test_script_writes_results_with_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    runs = tmp_path / "runs"
    rng = np.random.default_rng(0)
    for method, apf in (("amspbh", 0.8), ("amspb", 0.6), ("amsdrl", 0.3), ("nash", 0.7)):
        for seed in range(3):
            make_run(runs, method, seed, apf=float(np.clip(apf + rng.normal(0, 0.05), 0, 1)),
                     new=0.6 + 0.1 * seed)
    found = find_runs(runs, ["amspbh", "amspb", "amsdrl", "nash"], [0, 1, 2])
    _comparison(runs, found)
    for seed in range(3):
        make_exploit(runs / f"amspbh-s{seed}", "pursuer-agent", "pursuer", 1000, [0.3, 0.4])
    out = tmp_path / "paper" / "RESULTS.md"
    assert _script().main([str(runs), "--out", str(out), "--draws", "300"]) == 0
    text = out.read_text()
    for heading in ("## (i) Each generation", "## (ii) Final members against unseen opponents",
                    "## (iii) Behavioural diversity"):
        assert heading in text
    assert "resolved: amspbh > amsdrl" in text
    assert "results/results_generations.png" in text and "results/results_cross_method.png" in text
    for name in ("results_generations.png", "results_cross_method.png"):
        assert (out.parent / "results" / name).read_bytes()[:4] == b"\x89PNG"
    assert (out.parent / "results" / "results_differences.csv").is_file()
    assert _script().main([str(runs), "--out", str(out), "--seeds", "0", "1", "2", "3"]) == 2
    assert "amspbh seed 3" in capsys.readouterr().err
    # A second output beside the first gets its own figures and tables; the first's stay as they were.
    before = {path.name: path.read_bytes() for path in (out.parent / "results").iterdir()}
    second = out.parent / "RESULTS-seeds0-1.md"
    assert _script().main([str(runs), "--out", str(second), "--seeds", "0", "1", "--draws", "300"]) == 0
    assert "results/results-seeds0-1_generations.png" in second.read_text()
    assert "results/results_generations.png" in out.read_text()
    for name, content in before.items():
        assert (out.parent / "results" / name).read_bytes() == content
    for name in ("generations.png", "cross_method.png", "estimates.csv", "differences.csv"):
        assert (out.parent / "results" / f"results-seeds0-1_{name}").is_file()


def test_script_writes_each_file_atomically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    import errno

    import skyduel.io

    runs = tmp_path / "runs"
    make_run(runs, "amspbh", 0)
    out = tmp_path / "paper" / "RESULTS.md"
    arguments = [str(runs), "--methods", "amspbh", "--seeds", "0", "--out", str(out), "--draws", "100"]
    assert _script().main(arguments) == 0
    def files() -> dict[str, bytes]:
        return {path.name: path.read_bytes() for path in [out, *(out.parent / "results").iterdir()]}

    before = files()
    assert set(before) == {"RESULTS.md", "results_generations.png", "results_cross_method.png",
                           "results_estimates.csv", "results_differences.csv"}
    replace = skyduel.io._replace
    failing: list[str] = []

    def full_disk(source, target):  # the rename onto a file named in ``failing`` fails, as on a full disk
        if Path(target).name in failing:
            raise OSError(errno.ENOSPC, "No space left on device")
        replace(source, target)

    monkeypatch.setattr(skyduel.io, "_replace", full_disk)
    failing[:] = list(before)  # the first file written fails: nothing is touched
    assert _script().main([*arguments, "--seed", "1"]) == 1
    assert "No space left on device" in capsys.readouterr().err
    assert files() == before  # the previous files, whole; no temporary file left beside them
    failing[:] = ["RESULTS.md"]  # the tables are rewritten (another bootstrap seed), RESULTS.md fails last
    assert _script().main([*arguments, "--seed", "1"]) == 1
    after = files()
    assert set(after) == set(before) and after["RESULTS.md"] == before["RESULTS.md"]
    assert after["results_estimates.csv"] != before["results_estimates.csv"]


def test_script_plays_a_missing_comparison_only_with_evaluate(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    import skyduel.runner.cross_method as cross_method

    runs = tmp_path / "runs"
    for method in ("amspbh", "amsdrl"):
        for seed in range(2):
            make_run(runs, method, seed)
    found = find_runs(runs, ["amspbh", "amsdrl"], [0, 1])
    calls = []

    def fake_compare(folders, out, episodes=None, bar=False):  # the games, written as compare_runs would
        calls.append(([Path(f).resolve() for f in folders], Path(out), episodes))
        _comparison(Path(out).parent, found)

    monkeypatch.setattr(cross_method, "compare_runs", fake_compare)
    out = tmp_path / "RESULTS.md"
    arguments = [str(runs), "--methods", "amspbh", "amsdrl", "--seeds", "0", "1", "--out", str(out),
                 "--draws", "200"]
    assert _script().main(arguments) == 0
    assert not calls and "P/E vs learned not measured" in out.read_text()
    assert _script().main([*arguments, "--evaluate", "--episodes", "64"]) == 0
    assert len(calls) == 1 and calls[0][1] == runs / "compare" and calls[0][2] == 64
    assert set(calls[0][0]) == {path.resolve() for seeds in found.values() for path in seeds.values()}
    assert "| P vs learned |" in out.read_text()
    assert _script().main([*arguments, "--evaluate"]) == 0
    assert len(calls) == 1  # the comparison covers these runs: not played again
