"""Sweep files: grid expansion, Hedge aliases, errors, and local runs that resume run by run."""

from __future__ import annotations

import json
import re

import pandas as pd
import pytest

from skyduel.cli import main
from skyduel.distributed.sweep import load_sweep, point_status, total_steps
from skyduel.distributed.sweep_runner import run_sweep
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.meta_solvers import Hedge, Uniform
from skyduel.runner import RunDirectory, start_run
from tests.distributed.conftest import EXAMPLE_SWEEP


def test_example_grid_expands_with_hedge_parameters_for_hedge_methods_only(tmp_path) -> None:
    sweep = load_sweep(EXAMPLE_SWEEP, tmp_path)
    names = [point.name for point in sweep.points]
    assert names == ["amspbh-g0.5-e2-seed0", "amspbh-g0.7-e2-seed0", "amspbh-g0.5-e2-seed1",
                     "amspbh-g0.7-e2-seed1", "amspb-seed0", "amspb-seed1"]
    point = sweep.points[1]
    assert point.config.method.meta_solver == Hedge(gamma=0.7, eta=2.0)
    assert point.config.world == "toy" and point.config.generations == 2
    assert point.config.evaluation.training_episodes == 64
    assert point.out == tmp_path / "amspbh-g0.7-e2-seed0"
    assert sweep.points[-1].config.method.meta_solver == Uniform()
    assert sweep.points[-1].config.seed == 1
    assert (sweep.num_cpus, sweep.num_gpus, sweep.max_retries) == (1.0, 0.0, 3)


def test_dotted_grid_keys_and_base_file(tmp_path) -> None:
    base = tmp_path / "base.toml"
    start = load_sweep(EXAMPLE_SWEEP, tmp_path).points[0].config
    base.write_text(start.to_toml())
    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text('[sweep]\nbase = "base.toml"\n[grid]\n"evaluation.training_episodes" = [32, 48]\n')
    sweep = load_sweep(sweep_file)
    assert sweep.name == "sweep"
    assert [p.config.evaluation.training_episodes for p in sweep.points] == [32, 48]
    assert [p.name for p in sweep.points] == ["amspbh-training_episodes32-seed0",
                                             "amspbh-training_episodes48-seed0"]
    assert all(p.config.method.meta_solver == Hedge(gamma=0.5, eta=2.0) for p in sweep.points)


@pytest.mark.parametrize(("text", "message"), [
    ("[grid]\nseed = []\n", "grid.seed"),
    ("[grid]\nseed = 3\n", "grid.seed"),
    ("[sweep]\nworkers = 3\n[grid]\nseed = [0]\n", "unknown sweep keys workers"),
    ("[grids]\nseed = [0]\n", "unknown tables grids"),
    ("[sweep]\n", r"\[grid\]"),
    ('[grid]\nmethod = ["nope"]\n', "nope"),
    ("[grid]\ngenerations = [-1]\n", "generations"),
    ('[sweep]\nbase = "missing.toml"\n[grid]\nseed = [0]\n', "missing.toml"),
])
def test_bad_sweep_files_name_the_problem(tmp_path, text: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_sweep(path)


def _two_point_sweep(tmp_path):
    sweep = load_sweep(EXAMPLE_SWEEP, tmp_path / "runs")
    return sweep, [sweep.points[0].name, sweep.points[-1].name]


def test_local_sweep_runs_normal_run_directories_and_resumes(tmp_path) -> None:
    sweep, names = _two_point_sweep(tmp_path)
    lines: list[str] = []
    results = run_sweep(sweep, only=names, echo=lines.append)
    assert [r["status"] for r in results] == ["finished", "finished"]
    first = next(point for point in sweep.points if point.name == names[0])
    assert point_status(first)[0] == total_steps(first) == 14
    assert any(line.startswith(f"[{names[0]}] done gen02/evader/train") for line in lines)
    # the run directory is a normal run: the same as `skyduel run` of that config
    direct = start_run(first.config, tmp_path / "direct", report=False)
    pd.testing.assert_frame_equal(RunDirectory.open(first.out).outcomes.frame,
                                  RunDirectory.open(direct.root).outcomes.frame)
    # rerun: finished runs are skipped
    again = run_sweep(sweep, only=names, echo=lines.append)
    assert [r["seconds"] for r in again] == [0.0, 0.0]
    # a run interrupted after some steps resumes from its progress
    progress = first.out / "progress.json"
    data = json.loads(progress.read_text())
    data["completed"] = data["completed"][:-1]
    progress.write_text(json.dumps(data))
    before = RunDirectory.open(first.out).outcomes.frame
    resumed = run_sweep(sweep, only=[names[0]], echo=lines.append)
    assert resumed[0]["status"] == "finished" and point_status(first)[0] == 14
    pd.testing.assert_frame_equal(RunDirectory.open(first.out).outcomes.frame, before)


def test_failed_run_is_reported_and_others_continue(tmp_path) -> None:
    sweep, names = _two_point_sweep(tmp_path)
    broken = next(point for point in sweep.points if point.name == names[0]).out
    broken.mkdir(parents=True)
    (broken / "stray.txt").write_text("not a run")
    results = run_sweep(sweep, only=names, echo=lambda line: None)
    assert results[0]["status"].startswith("failed: ConfigError") and "not empty" in results[0]["status"]
    assert results[1]["status"] == "finished"
    with pytest.raises(UnknownNameError, match="no-such-run"):
        run_sweep(sweep, only=["no-such-run"], echo=lambda line: None)


def test_sweep_cli_lists_and_runs(tmp_path, capsys) -> None:
    _, names = _two_point_sweep(tmp_path)
    out = str(tmp_path / "runs")
    assert main(["sweep", str(EXAMPLE_SWEEP), "--out", out, "--list"]) == 0
    listed = capsys.readouterr().out
    assert "6 runs" in listed and "0/14" in listed and names[0] in listed
    assert main(["sweep", str(EXAMPLE_SWEEP), "--out", out, "--only", names[1]]) == 0
    assert f"{names[1]}" in capsys.readouterr().out
    assert main(["sweep", str(EXAMPLE_SWEEP), "--out", out, "--list"]) == 0
    assert re.search(rf"{names[1]}\s+14/14\s+finished", capsys.readouterr().out)


def test_a_sweep_sharing_pretraining_forks_each_seeds_generation_zero(tmp_path) -> None:
    text = EXAMPLE_SWEEP.read_text().replace("report = false", "report = false\nshare_pretraining = true")
    shared_file = tmp_path / "shared.toml"
    shared_file.write_text(text)
    shared = load_sweep(shared_file, tmp_path / "shared")
    sources = {point.name: point.fork_from and point.fork_from.name for point in shared.points}
    assert sources == {"amspbh-g0.5-e2-seed0": None, "amspbh-g0.5-e2-seed1": None,  # one pretraining per seed
                       "amspbh-g0.7-e2-seed0": "amspbh-g0.5-e2-seed0", "amspb-seed0": "amspbh-g0.5-e2-seed0",
                       "amspbh-g0.7-e2-seed1": "amspbh-g0.5-e2-seed1", "amspb-seed1": "amspbh-g0.5-e2-seed1"}
    assert [point.fork_from is None for point in shared.points] == [True, True, False, False, False, False]
    names = ["amspbh-g0.5-e2-seed0", "amspb-seed0"]
    results = run_sweep(shared, only=names, echo=lambda line: None)
    assert [r["status"] for r in results] == ["finished", "finished"]
    forked = tmp_path / "shared" / "amspb-seed0"
    assert json.loads((forked / "fork.json").read_text())["source"].endswith("amspbh-g0.5-e2-seed0")
    plain = run_sweep(load_sweep(EXAMPLE_SWEEP, tmp_path / "plain"), only=["amspb-seed0"],
                      echo=lambda line: None)
    assert plain[0]["status"] == "finished"
    assert not (tmp_path / "plain" / "amspb-seed0" / "fork.json").exists()
    columns = ["pursuer", "evader", "condition"]
    pd.testing.assert_frame_equal(  # sharing the pretraining changes nothing the run measures
        RunDirectory.open(forked).outcomes.frame.sort_values(columns).reset_index(drop=True),
        RunDirectory.open(tmp_path / "plain" / "amspb-seed0").outcomes.frame.sort_values(columns)
        .reset_index(drop=True))
