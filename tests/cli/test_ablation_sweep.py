"""``papers/amspbh/ablation.toml``: the paper's Hedge ablation grid over the full-scale AMSPBH config."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from skyduel.cli import main
from skyduel.distributed.sweep import load_sweep
from skyduel.runner import load_run_config

PAPER = Path(__file__).resolve().parents[2] / "papers" / "amspbh"


def test_ablation_sweep_is_the_hedge_grid_over_the_full_config() -> None:
    sweep = load_sweep(PAPER / "ablation.toml")
    base = load_run_config(PAPER / "configs" / "full" / "amspbh.toml")
    assert (sweep.name, sweep.num_cpus, sweep.num_gpus, sweep.max_retries) == ("amspbh-ablation", 8, 1, 3)
    grid = {(p.config.seed, p.config.method.meta_solver.gamma, p.config.method.meta_solver.eta)
            for p in sweep.points}
    assert grid == {(s, g, e) for s in (0, 1, 2) for g in (0.5, 0.7, 0.9) for e in (0.5, 1.0, 2.0, 4.0)}
    assert len(sweep.points) == 36
    for point in sweep.points:
        assert point.config.method.meta_solver.name == "hedge"
        swept = dataclasses.replace(point.config.method, meta_solver=base.method.meta_solver)
        assert point.config.with_changes(method=swept, seed=base.seed) == base  # nothing else differs


def test_ablation_sweep_lists(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", str(PAPER / "ablation.toml"), "--list"]) == 0
    printed = capsys.readouterr().out
    assert "36 runs" in printed and "amspbh-g0.9-e4-seed2" in printed
