"""The held-out pool is absent from every training path: configs naming it are refused, and a toy run whose
final evaluation plays it never puts it in a mixture, a member's training record or a selection record."""

from __future__ import annotations

import dataclasses
import json
import re

import pandas as pd
import pytest

from skyduel.cli import main
from skyduel.errors import ConfigError
from skyduel.oracles.heldout import HELDOUT_NAMES, HELDOUT_POOL
from skyduel.policy import Role
from skyduel.runner import PretrainConfig, RunConfig, quick_default, start_run
from skyduel.runner.config import HELDOUT_OPPONENTS
from skyduel.runner.oracle_config import OracleConfig
from skyduel.runner.toy import TOY_HANDCRAFTED
from tests.runner.conftest import build_toy_config

REFUSED = "is in the held-out pool (skyduel.oracles.heldout); held-out opponents never train"


@pytest.mark.parametrize(("build", "field", "name"), [
    (lambda: PretrainConfig(pursuer_opponents=("trajectories", "jink")), "pretrain.pursuer_opponents",
     "jink"),
    (lambda: PretrainConfig(evader_opponents=("intercept",)), "pretrain.evader_opponents", "intercept"),
    (lambda: OracleConfig(evader="frozen:wall_runner"), "oracles.evader", "wall_runner"),
    (lambda: OracleConfig(pursuer="imitation:pure_pursuit_fast"), "oracles.pursuer", "pure_pursuit_fast"),
    (lambda: RunConfig.from_mapping({"pretrain": {"pursuer_opponents": ["sidestep"]}}),
     "pretrain.pursuer_opponents", "sidestep"),
])
def test_a_config_naming_a_held_out_opponent_for_training_is_refused(build, field: str, name: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(f"{field}: '{name}' {REFUSED}")):
        build()


def test_skyduel_train_refuses_a_held_out_opponent_without_the_flag(tmp_path, capsys) -> None:
    code = main(["train", "--role", "pursuer", "--against", "hover,jink", "--out", str(tmp_path / "p")])
    assert code != 0 and f"--against: 'jink' {REFUSED}" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()
    from skyduel.cli.train import build_opponents

    allowed = build_opponents("hover,jink", Role.PURSUER, 4, None, 0, allow_heldout=True)  # --allow-heldout
    assert [policy.name for policy in allowed] == ["hover", "jink"]


def test_the_quick_default_evaluates_the_whole_held_out_pool() -> None:
    pool = {*HELDOUT_POOL[Role.PURSUER], *HELDOUT_POOL[Role.EVADER]}
    assert set(HELDOUT_OPPONENTS) == HELDOUT_NAMES == pool
    assert set(quick_default().evaluation.final_opponents) >= pool and set(TOY_HANDCRAFTED) >= pool


def _strings(value: object) -> set[str]:
    """Every string anywhere in a JSON value."""
    if isinstance(value, str):
        return {value}
    if isinstance(value, dict):
        return set().union(*(_strings(k) | _strings(v) for k, v in value.items()))
    if isinstance(value, list):
        return set().union(*(_strings(item) for item in value))
    return set()


def test_a_run_plays_the_held_out_pool_in_its_final_evaluation_only(tmp_path) -> None:
    config = build_toy_config("amspbh", generations=2)
    final_opponents = (*config.evaluation.final_opponents, *sorted(HELDOUT_NAMES))
    evaluation = dataclasses.replace(config.evaluation, final_opponents=final_opponents)
    config = config.with_changes(evaluation=evaluation)
    directory = start_run(config, tmp_path / "run", report=False)
    outcomes = directory.outcomes.frame
    final = outcomes[outcomes["condition"] == "evaluation"]
    assert set(final["pursuer"]) | set(final["evader"]) >= HELDOUT_NAMES  # scored against them ...
    training = outcomes[outcomes["condition"] == "training"]
    assert not HELDOUT_NAMES & (set(training["pursuer"]) | set(training["evader"]))  # ... never measured
    mixtures = pd.read_parquet(directory.root / "mixtures.parquet")
    assert not mixtures.empty and not HELDOUT_NAMES & set(mixtures["opponent"])
    members = pd.read_parquet(directory.root / "game" / "members.parquet")
    assert not HELDOUT_NAMES & set(members["name"])
    records = sorted((directory.root / "members").rglob("*.json"))
    assert records
    for path in records:  # member.json: training opponents and probabilities (and any selection record)
        assert not HELDOUT_NAMES & _strings(json.loads(path.read_text())), path


def test_a_leaky_run_is_stopped_before_it_trains_against_a_held_out_opponent(tmp_path) -> None:
    config = build_toy_config("amspbh", generations=1)
    leaky = dataclasses.replace(config.pretrain)
    object.__setattr__(leaky, "pursuer_opponents", ("trajectories", "jink"))  # past the config's check
    object.__setattr__(config, "pretrain", leaky)
    refusal = re.escape(f"the pursuer mixture of generation 0: 'jink' {REFUSED}")
    with pytest.raises(ConfigError, match=refusal):
        start_run(config, tmp_path / "run", report=False)
    assert not list((tmp_path / "run" / "members").rglob("policy.json"))


def test_the_report_marks_the_held_out_rows_of_the_final_scores() -> None:
    from skyduel.reports.writer import _merged_scores

    scores = pd.DataFrame({"role": ["pursuer", "pursuer", "evader"], "opponent": ["apf", "jink", "intercept"],
                           "win_rate": [0.9, 0.8, 0.5], "episodes": [256, 256, 256]})
    assert list(_merged_scores(scores)["opponent"]) == ["apf", "jink (held out)", "intercept (held out)"]
