"""``evaluation.adaptive``: a run spends its evaluation episodes where a decision is still open, stores the
pooled counts after every round, and resumes to the same table after a kill."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

import pandas as pd

from skyduel.egta.adaptive import AdaptiveEvaluationConfig
from skyduel.runner import RunDirectory, load_run_config, resume_run, start_run
from skyduel.runner.loop import KILL_ENV
from tests.runner.conftest import build_toy_config

ADAPTIVE = AdaptiveEvaluationConfig(initial_episodes=32, batch_episodes=32, round_episodes=256,
                                    budget_per_matchup=128, max_episodes=384, target_half_width=0.05,
                                    sequential_correction=False)


def _config():
    config = build_toy_config("amspbh", generations=2, seed=3)
    return config.with_changes(evaluation=dataclasses.replace(config.evaluation, adaptive=ADAPTIVE))


def _outcomes(directory: RunDirectory) -> pd.DataFrame:
    return directory.outcomes.frame.sort_values(["condition", "pursuer", "evader"]).reset_index(drop=True)


def test_adaptive_runs_spend_the_budget_unevenly_and_resume_exactly(tmp_path) -> None:
    config = _config()
    whole = start_run(config, tmp_path / "whole", report=False)
    final = _outcomes(whole)
    final = final[final["condition"] == "evaluation"]
    matchups = len(final)
    # Within the budget (128 per matchup on average), at least the first round's 32 each, and uneven:
    # the clear matchups stopped early while the close ones got more.
    assert final["episodes"].sum() <= 128 * matchups and final["episodes"].min() >= 32
    assert final["episodes"].max() > final["episodes"].min()
    mixtures = whole.mixtures.frame
    assert (mixtures[mixtures["generation"] > 0]["episodes"] >= 32).all()
    assert load_run_config(whole.root / "config.toml").evaluation.adaptive == ADAPTIVE

    # Kill after the generation-1 evader's mixture step wrote its counts, resume: the same tables.
    path = tmp_path / "killed.toml"
    path.write_text(config.to_toml())
    env = {**os.environ, KILL_ENV: "gen01/evader/mixture:written", "OMP_NUM_THREADS": "1"}
    command = "import sys; from skyduel.cli import main; sys.exit(main(sys.argv[1:]))"
    killed = subprocess.run([sys.executable, "-c", command, "run", str(path), "--out",
                             str(tmp_path / "killed"), "--quiet", "--no-report", "--workers", "1"], env=env,
                            capture_output=True, text=True, timeout=120)
    assert killed.returncode == -9, killed.stderr
    resume_run(tmp_path / "killed", report=False)
    resumed, whole = RunDirectory.open(tmp_path / "killed"), RunDirectory.open(tmp_path / "whole")  # disk
    pd.testing.assert_frame_equal(_outcomes(resumed), _outcomes(whole))
    pd.testing.assert_frame_equal(resumed.mixtures.frame, whole.mixtures.frame)
