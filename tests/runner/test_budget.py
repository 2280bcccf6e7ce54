"""``skyduel run --minutes``: the cost model, the sizing to a target, the probe and the verb's refusals."""

from __future__ import annotations

import json
import math

import pytest

from skyduel.cli import main
from skyduel.errors import ConfigError
from skyduel.runner import budget, quick_default
from skyduel.runner.budget import REFERENCE_PROBE_RATE, plan_seconds, probe_rates, size_to_minutes
from tests.runner.conftest import build_toy_config

REFERENCE = dict(REFERENCE_PROBE_RATE)


def _rates(factor: float) -> dict[str, float]:
    return {role: rate * factor for role, rate in REFERENCE.items()}


def test_plan_scales_with_the_machine_the_frames_and_the_workers() -> None:
    config = quick_default()
    reference = plan_seconds(config, REFERENCE, workers=2)
    # the reference machine plans the quick default near what it measured: 17.2 min for the generations,
    # plus the hardening of the pursuer agent (two rounds of a 4M-frame evader) and the final evaluation
    assert 20 * 60 < reference < 35 * 60
    assert plan_seconds(config, _rates(2.0), workers=2) == pytest.approx(reference / 2.0)
    assert plan_seconds(config, REFERENCE, workers=2, scale=2.0) > 1.5 * reference
    assert plan_seconds(config, REFERENCE, workers=1) > 1.5 * reference  # the roles one after the other
    unhardened = config.with_changes(evaluation={"hardening_rounds": 0})
    assert plan_seconds(unhardened, REFERENCE, workers=2) < reference - 5 * 60
    with pytest.raises(ConfigError, match="no positive probed rate for the evader"):
        plan_seconds(config, {"pursuer": 1.0}, workers=2)


@pytest.mark.parametrize("minutes", [15.0, 30.0, 90.0])
def test_sizing_meets_the_target_in_whole_rollouts(minutes) -> None:
    config = quick_default()
    sized, plan = size_to_minutes(config, minutes, workers=2, probe=lambda _: _rates(0.5))
    assert plan.planned_minutes == pytest.approx(minutes, rel=0.01)
    assert sized.frames_per_oracle == plan.frames_per_oracle and sized.pretrain_frames == plan.pretrain_frames
    for role in ("pursuer", "evader"):
        rollout = config.oracles.num_envs(role, config.num_envs) * config.ppo.rollout_steps
        assert sized.frames_per_oracle % rollout == 0 and sized.pretrain_frames % rollout == 0
    # one factor for every budget: the pretraining keeps its share of a generation
    assert sized.pretrain_frames / sized.frames_per_oracle == pytest.approx(
        config.pretrain_frames / config.frames_per_oracle, rel=0.05)
    assert (sized.generations, sized.seed, sized.ppo.selection_points) == (config.generations, config.seed,
                                                                           config.ppo.selection_points)
    record = plan.record(600.0)
    assert record["taken_minutes"] == 10.0 and json.loads(json.dumps(record)) == record
    assert "planned" in plan.describe()


def test_more_minutes_or_a_faster_machine_buy_more_frames() -> None:
    config = quick_default()
    frames = [size_to_minutes(config, minutes, 2, probe=lambda _, f=factor: _rates(f))[0].frames_per_oracle
              for minutes, factor in ((20, 1.0), (40, 1.0), (40, 2.0))]
    assert frames[0] < frames[1] < frames[2]


def test_too_few_minutes_name_the_minimum() -> None:
    with pytest.raises(ConfigError, match=r"--minutes 1: this run needs at least \d+\.\d min"):
        size_to_minutes(quick_default(), 1, workers=2, probe=lambda _: REFERENCE)
    for bad in (0.0, -3.0, math.nan):
        with pytest.raises(ConfigError, match="must be a positive number"):
            size_to_minutes(quick_default(), bad, workers=2, probe=lambda _: REFERENCE)


def test_the_probe_times_a_learner_of_the_run_shapes() -> None:
    config = quick_default().with_changes(num_envs=32, oracles={"evader_num_envs": 16},
                                          ppo={"compile_update": False})
    rates = probe_rates(config, rollouts=1, warmup=1)
    assert set(rates) == {"pursuer", "evader"}
    assert all(math.isfinite(rate) and rate > 0 for rate in rates.values())
    with pytest.raises(ConfigError, match="the toy world has none"):
        probe_rates(build_toy_config())


def test_the_run_verb_sizes_saves_and_refuses(tmp_path, monkeypatch, capsys) -> None:
    config = tmp_path / "toy.toml"
    config.write_text(build_toy_config().to_toml())
    calls = []
    monkeypatch.setattr(budget, "probe_rates", lambda c: calls.append(c) or _rates(10.0))  # a fast machine
    run = tmp_path / "run"
    assert main(["run", str(config), "--out", str(run), "--quiet", "--no-report", "--minutes", "1.5"]) == 0
    printed = capsys.readouterr().out
    assert "planned 1.5 min on this machine" in printed and "took" in printed
    plan = json.loads((run / "minutes_plan.json").read_text())
    assert plan["minutes"] == 1.5 and plan["taken_minutes"] > 0
    saved = (run / "config.toml").read_text()
    assert f"frames_per_oracle = {plan['frames_per_oracle']}" in saved  # the run repeats from its config
    probed = len(calls)
    assert main(["run", str(config), "--out", str(run), "--quiet", "--minutes", "1.5"]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err and len(calls) == probed  # before the probe
    (tmp_path / "a-file").write_text("mine")
    assert main(["run", str(config), "--out", str(tmp_path / "a-file"), "--quiet", "--minutes", "1.5"]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err and len(calls) == probed
    assert main(["run", "--resume", str(run), "--quiet", "--minutes", "1.5"]) == 2
    assert "keeps the frames it started with" in capsys.readouterr().err
