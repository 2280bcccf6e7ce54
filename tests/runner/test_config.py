"""RunConfig: presets, typed nested configs, TOML round trip, older files, refusal of bad names and keys."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import pytest

from skyduel.config import to_dict
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.game import GameConfig
from skyduel.meta_solvers import Hedge, Latest, Nash, Uniform
from skyduel.oracles.ppo_config import PPOConfig
from skyduel.runner import (
    EvaluationConfig,
    OpponentMode,
    RunConfig,
    load_run_config,
    method_preset,
    quick_default,
)
from tests.runner.conftest import build_toy_config

REPO = Path(__file__).parents[2]
SAVED = Path(__file__).parent / "data" / "saved_before_typed"
"""config.toml files written by the code before the typed configs (main at 1294a3a): a toy run's
directory, ``quick_default("amsdrl", seed=3)`` and a toy config with game, ppo and Hedge overrides."""


def test_presets_match_the_paper() -> None:
    amspbh = method_preset("amspbh")
    assert (amspbh.meta_solver, amspbh.opponents) == (Hedge(gamma=0.7, eta=2.0), OpponentMode.POPULATION)
    assert method_preset("amspb").meta_solver == Uniform()
    amsdrl = method_preset("amsdrl")
    assert amsdrl.meta_solver == Latest() and amsdrl.opponents is OpponentMode.LATEST_SEQUENTIAL
    assert method_preset("nash").meta_solver == Nash()
    assert method_preset("amspbh", gamma=0.5).meta_solver == Hedge(gamma=0.5, eta=2.0)
    with pytest.raises(ConfigError, match="no parameter beta; accepted: gamma, eta"):
        method_preset("amspbh", beta=1.0)


def test_paper_scale_defaults() -> None:
    config = RunConfig()
    assert (config.generations, config.frames_per_oracle, config.num_envs) == (13, 50_000_000, 6144)
    assert (config.evaluation.training_episodes, config.evaluation.final_episodes) == (600, 1024)
    assert config.pretrain.pursuer_opponents == ("trajectories",)
    assert config.pretrain.evader_opponents == ("frpn",)
    assert config.ppo == PPOConfig.paper() and config.game == GameConfig()


def test_game_and_ppo_are_typed_and_the_top_level_owns_the_learner_keys() -> None:
    config = build_toy_config()
    assert isinstance(config.game, GameConfig) and isinstance(config.ppo, PPOConfig)
    assert config.ppo.actor_hidden == PPOConfig.cpu().actor_hidden  # ppo_preset = "cpu"
    assert (config.ppo.num_envs, config.ppo.device, config.ppo.frames) == (8, "cpu", 200_000)
    changed = config.with_changes(num_envs=16, frames_per_oracle=1000)
    assert (changed.ppo.num_envs, changed.ppo.frames) == (16, 1000)
    assert changed.ppo.actor_hidden == config.ppo.actor_hidden
    assert config.with_changes(ppo_preset="paper").ppo.actor_hidden == PPOConfig.paper().actor_hidden


def test_toml_round_trip(tmp_path) -> None:
    for config in (quick_default("amsdrl", seed=4), build_toy_config("alpharank"),
                   build_toy_config().with_changes(method=method_preset("amspbh", gamma=0.9, eta=0.5))):
        path = tmp_path / "run.toml"
        path.write_text(config.to_toml())
        assert load_run_config(path) == config
        assert load_run_config(path).to_toml() == config.to_toml()


def test_method_given_as_a_preset_name(tmp_path) -> None:
    path = tmp_path / "run.toml"
    path.write_text('method = "amspb"\ngenerations = 2\n')
    config = load_run_config(path)
    assert config.method.meta_solver == Uniform() and config.generations == 2
    path.write_text('generations = 2\n[method]\nname = "amspbh"\nparams = {gamma = 0.5}\n')
    assert load_run_config(path).method.meta_solver == Hedge(gamma=0.5, eta=2.0)
    path.write_text('[method]\nname = "amspbh"\n[method.meta_solver]\ngamma = 0.5\n')
    assert load_run_config(path).method.meta_solver == Hedge(gamma=0.5, eta=2.0)
    path.write_text('[method]\nname = "mine"\nmeta_solver = "prd"\n')
    assert load_run_config(path).method.meta_solver.name == "prd"


@pytest.mark.parametrize(("text", "needle"), [
    ('method = "bogus"\n', "bogus"),
    ('[method]\nname = "x"\nmeta_solver = "bogus"\n', "method.meta_solver.name: unknown meta-solver 'bogus'"),
    ('[method]\nname = "x"\nmeta_solver = "hedge"\nparams = {gama = 0.5}\n', r"method\.params\.gama"),
    ('[method]\nname = "x"\nmeta_solver = "hedge"\nparams = {gamma = 1.5}\n',
     r"method\.params\.gamma: must be >= 0\.0 and <= 1\.0, got 1\.5"),
    ('[method.meta_solver]\nname = "hedge"\ngamma = -1\n', r"method\.meta_solver\.gamma: must be >= 0\.0"),
    ('[method.meta_solver]\nname = "hedge"\ngama = 1\n',
     r"method\.meta_solver\.gama.*known keys: eta, gamma"),
    ('generation = 3\n', "generation"),
    ('[pretrain]\npursuer_opponents = ["teleporter"]\n', "teleporter"),
    ('[pretrain]\nframes = -1\n', r"pretrain\.frames: must be >= 0, got -1"),
    ('[oracles.imitation]\nrounds = 0\n', r"oracles\.imitation\.rounds: must be >= 1, got 0"),
    ('[evaluation]\nfinal_opponents = ["hover", "ghost"]\n', "ghost"),
    ('[evaluation]\nepisodes = 3\n', "evaluation.episodes"),
    ('generations = -1\n', "generations: must be >= 0, got -1"),
    ('backend = "mujoco"\n', "mujoco"),
    ('ppo_preset = "gpu"\n', "ppo_preset: unknown value 'gpu'"),
    ('[game]\ncapture_radus = 0.2\n', "capture_radus"),
    ('[game]\ncapture_radius = -0.2\n', r"game\.capture_radius: must be > 0, got -0\.2"),
    ('[game.training_spawn]\nyaw_max_deg = 200\n',
     r"game\.training_spawn\.yaw_max_deg: must be >= 0 and <= 180"),
    ('[ppo]\nlearning_rat = 1e-3\n', "learning_rat"),
    ('[ppo]\nlearning_rate = 0\n', r"ppo\.learning_rate: must be > 0, got 0"),
    ('[ppo]\nnum_envs = 8\n', "ppo.num_envs: set it as the run's top-level 'num_envs' instead"),
    ('[ppo]\nframes = 8\n', "ppo.frames: set it as the run's top-level 'frames_per_oracle' instead"),
])
def test_bad_input_is_refused_by_name(tmp_path, text: str, needle: str) -> None:
    path = tmp_path / "run.toml"
    path.write_text(text)
    with pytest.raises((ConfigError, UnknownNameError), match=needle):
        load_run_config(path)


def test_unknown_method_lists_the_known_ones() -> None:
    with pytest.raises(UnknownNameError, match="amspbh"):
        method_preset("fictitious")


def test_missing_file_is_named(tmp_path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        load_run_config(tmp_path / "nope.toml")


def test_config_is_frozen_and_fully_written() -> None:
    config = quick_default()
    with pytest.raises(AttributeError):
        config.generations = 5  # type: ignore[misc]
    written = to_dict(config)
    assert {"method", "generations", "pretrain", "evaluation", "ppo", "game"} <= set(written)
    assert written["ppo"] == to_dict(config.ppo) and written["game"] == to_dict(GameConfig())
    assert written["method"]["meta_solver"] == {"name": "hedge", "gamma": 0.7, "eta": 2.0}


def test_with_changes_checks_the_game_and_ppo_tables() -> None:
    good = quick_default().with_changes(ppo={"actor_hidden": [32]}, game={"capture_radius": 0.2})
    assert good.ppo.actor_hidden == (32,) and good.ppo.num_envs == good.num_envs
    assert good.ppo.learning_rate == PPOConfig.cpu().learning_rate  # the table overrides the cpu preset
    assert good.game.capture_radius == 0.2
    for changes, needle in (({"game": {"capture_radus": 0.2}}, "capture_radus"),
                            ({"ppo": {"learning_rat": 1e-3}}, "learning_rat"),
                            ({"ppo": {"num_envs": 8}}, "ppo.num_envs")):
        with pytest.raises(ConfigError, match=needle):
            quick_default().with_changes(**changes)


def test_the_config_module_imports_no_torch(tmp_path) -> None:
    import subprocess

    code = "import sys, skyduel.runner.config; print('torch' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO,
                            check=True)
    assert result.stdout.strip() == "False"


# ----- files written before the typed configs --------------------------------------------------------------

def test_configs_saved_before_the_typed_form_load_as_the_same_config() -> None:
    assert load_run_config(SAVED / "toy_amspbh.toml") == build_toy_config("amspbh")
    # Written when the quick default still kickstarted every generation, its evader trained on the run's
    # 512 games and its update was not compiled, with 4 checkpoints by mixture win rate on 128 games and no
    # finalists scored again, its pursuer pretrained against APF too, and without the held-out pool in its
    # final evaluation and without hardening the pursuer agent (the default it had then: one exploiter a
    # round, where hardening ran).
    then = quick_default("amsdrl", seed=3)
    pretrain = dataclasses.replace(then.pretrain, pursuer_opponents=("trajectories", "apf"))
    then = then.with_changes(pretrain=pretrain, oracles=dataclasses.replace(
        then.oracles, evader_num_envs=0,
        imitation=dataclasses.replace(then.oracles.imitation, kickstart_members="all")),
        ppo=dataclasses.replace(then.ppo, compile_update=False, selection_points=4, selection_games=128,
                                selection_rule="mixture", selection_tolerance=0.03, selection_finalists=0),
        evaluation=dataclasses.replace(then.evaluation, final_opponents=EvaluationConfig().final_opponents,
                                       hardening_rounds=0, hardening_roles=("pursuer", "evader"),
                                       hardening_exploiters=1))
    assert load_run_config(SAVED / "quick_default_amsdrl.toml") == then
    custom = load_run_config(SAVED / "toy_custom.toml")
    assert custom.method.meta_solver == Hedge(gamma=0.5, eta=2.0)
    assert custom.ppo == dataclasses.replace(PPOConfig.cpu(), actor_hidden=(32,), num_envs=8, frames=200_000)
    assert custom.game == GameConfig(capture_radius=0.2)


def test_a_run_directory_saved_before_the_typed_form_resumes(tmp_path) -> None:
    from skyduel.runner import RunDirectory, resume_run, start_run

    config = build_toy_config("amspbh", generations=1)
    start_run(config, tmp_path / "run", report=False)
    old = (SAVED / "toy_amspbh.toml").read_text().replace("generations = 2", "generations = 1")
    (tmp_path / "run" / "config.toml").write_text(old)
    assert RunDirectory.open(tmp_path / "run", config).config == config
    resume_run(tmp_path / "run", config, report=False)  # nothing left to do, and nothing refused


def test_every_toml_file_in_the_repository_loads() -> None:
    """Run configs of papers/ (incl. saved results), benchmarks/, docs/ and tests/, the sweep files, and the
    ``skyduel train`` configs ([ppo] and [game] tables, with the command's [train] table once written)."""
    from skyduel.config import from_dict, read_toml
    from skyduel.distributed.sweep import load_sweep

    paths = sorted(path for folder in ("papers", "benchmarks", "docs", "tests")
                   for path in (REPO / folder).rglob("*.toml"))
    assert len(paths) >= 2 * (3 + 12) + 5
    for path in paths:
        text = path.read_text()
        if "[grid]" in text:
            assert load_sweep(path, REPO / "runs" / "unused").points
            continue
        document = read_toml(path)
        if "ppo" in document and set(document) <= {"train", "ppo", "game"}:  # a skyduel train config
            from_dict(PPOConfig, document["ppo"], "ppo")
            from_dict(GameConfig, document.get("game", {}), "game")
            continue
        config = load_run_config(path)
        if "full" in path.parts:
            assert (config.generations, config.frames_per_oracle, config.num_envs) == (13, 50_000_000, 6144)
            assert config.evaluation.final_episodes == 1024
