"""The generation loop on the toy world: populations, opponents per method, mixtures, final evaluation."""

from __future__ import annotations

import dataclasses
import json
import time

import numpy as np
import pytest

from skyduel.meta_solvers import hedge
from skyduel.runner import start_run
from skyduel.runner.loop import GenerationLoop
from tests.runner.conftest import build_toy_config


def _member_json(root, role: str, name: str) -> dict:
    return json.loads((root / "members" / role / name / "member.json").read_text())


def test_amspbh_trains_against_previous_generation_populations(tmp_path) -> None:
    directory = start_run(build_toy_config("amspbh", generations=2), tmp_path / "run", report=False)
    gen2 = _member_json(directory.root, "pursuer", "P-gen02")
    assert gen2["opponents"] == ["trajectories", "E-gen00", "E-gen01"]  # never E-gen02
    assert gen2["warm_start"] == "P-gen01"
    evader2 = _member_json(directory.root, "evader", "E-gen02")
    assert evader2["opponents"] == ["frpn", "P-gen00", "P-gen01"]
    assert _member_json(directory.root, "pursuer", "P-gen00")["opponents"] == ["trajectories"]
    assert _member_json(directory.root, "evader", "E-gen00")["opponents"] == ["frpn"]
    mixture = directory.mixtures.get(2, "pursuer")
    expected = hedge(mixture["win_rate"].to_numpy(), gamma=0.7, eta=2.0)  # paper eq. 2 on the stored rates
    np.testing.assert_allclose(mixture["probability"], expected)
    assert np.all(mixture["probability"] >= 0.7 / 3 - 1e-12)  # the exploration floor gamma / N


def test_amsdrl_trains_against_the_latest_opponent_including_the_same_generation(tmp_path) -> None:
    directory = start_run(build_toy_config("amsdrl", generations=2), tmp_path / "run", report=False)
    root = directory.root
    assert _member_json(root, "pursuer", "P-gen02")["opponents"] == ["E-gen01"]
    assert _member_json(root, "evader", "E-gen02")["opponents"] == ["P-gen02"]
    assert _member_json(root, "evader", "E-gen01")["probabilities"] == [1.0]


def test_amspb_mixture_is_uniform_and_final_evaluation_is_complete(tmp_path) -> None:
    config = build_toy_config("amspb", generations=2)
    directory = start_run(config, tmp_path / "run", report=False)
    np.testing.assert_allclose(directory.mixtures.get(2, "evader")["probability"], 1 / 3)
    loop = GenerationLoop(directory, None)  # type: ignore[arg-type]
    pairs = loop.final_pairs()
    final = directory.outcomes.frame[directory.outcomes.frame["condition"] == "evaluation"]
    assert len(final) == len(pairs)
    assert set(final["episodes"]) == {config.evaluation.final_episodes}
    counts = final[["capture", "escape", "pursuer_oob", "evader_oob"]].sum(axis=1)
    assert (counts == final["episodes"]).all()
    pursuers = {p.name for p, _ in pairs}
    evaders = {e.name for _, e in pairs}
    assert {"P-gen00", "P-gen02", "frpn"} <= pursuers
    assert {"E-gen02", "trajectories", "hover", "circle", "apf"} <= evaders


@pytest.mark.parametrize("method", ["nash", pytest.param("prd", marks=pytest.mark.slow)])
def test_matrix_meta_solvers_get_the_whole_population_table(tmp_path, method: str) -> None:
    directory = start_run(build_toy_config(method, generations=2), tmp_path / "run", report=False)
    training = directory.outcomes.frame[directory.outcomes.frame["condition"] == "training"]
    assert {"P-gen00", "P-gen01", "frpn"} <= set(training["pursuer"])  # the full trainee population
    mixture = directory.mixtures.get(2, "pursuer")
    assert mixture["probability"].sum() == pytest.approx(1.0)


def test_same_seed_same_run(tmp_path) -> None:
    first = start_run(build_toy_config(), tmp_path / "a", report=False)
    second = start_run(build_toy_config(), tmp_path / "b", report=False)
    assert first.outcomes.frame.equals(second.outcomes.frame)
    other = start_run(build_toy_config(seed=1), tmp_path / "c", report=False)
    assert not first.outcomes.frame.equals(other.outcomes.frame)


def test_progress_records_the_wall_time_of_each_train_step(tmp_path, monkeypatch) -> None:
    from skyduel.runner.toy import ToyWorld

    original = ToyWorld.train

    def slow_train(self, *args, **kwargs):
        time.sleep(0.05)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(ToyWorld, "train", slow_train)
    directory = start_run(build_toy_config("amspbh", generations=1), tmp_path / "run", report=False)
    times = directory.progress.times
    train_steps = [step for step in directory.progress.completed if step.endswith("/train")]
    assert train_steps
    # Both roles of a generation train in one call: each records at least its own 0.05 s of training.
    assert all(times[step] >= 0.05 for step in train_steps), {step: times[step] for step in train_steps}


def test_zero_generations_run_the_pretraining_alone_and_evaluate_it(tmp_path) -> None:
    directory = start_run(build_toy_config("amspbh", generations=0), tmp_path / "run", report=False)
    assert list(directory.progress.completed) == [
        "gen00/pursuer/mixture", "gen00/evader/mixture", "gen00/pursuer/train", "gen00/evader/train",
        "final/evaluate", "final/agents"]
    final = directory.outcomes.frame[directory.outcomes.frame["condition"] == "evaluation"]
    assert {"P-gen00", "frpn"} <= set(final["pursuer"]) and "E-gen00" in set(final["evader"])
    assert not (directory.root / "members" / "pursuer" / "P-gen01").exists()


def test_an_anchor_weight_keeps_the_handcrafted_opponents_weight_in_the_run(tmp_path) -> None:
    config = build_toy_config("amspbh", generations=2)
    config = dataclasses.replace(config, method=dataclasses.replace(config.method, anchor_weight=0.6))
    directory = start_run(config, tmp_path / "run", report=False)
    for generation in (1, 2):
        for role, anchor in (("pursuer", "trajectories"), ("evader", "frpn")):
            mixture = directory.mixtures.get(generation, role).set_index("opponent")["probability"]
            assert mixture[anchor] >= 0.6 - 1e-9 and abs(mixture.sum() - 1.0) < 1e-9
    member = _member_json(directory.root, "evader", "E-gen02")
    assert member["probabilities"][0] >= 0.6 - 1e-9  # the member trained against the floored mixture
