"""RunConfig: presets, TOML round trip, and refusal of unknown names and keys."""

from __future__ import annotations

import pytest

from skyduel.config import to_dict
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.runner import OpponentMode, RunConfig, load_run_config, method_preset, quick_default


def test_presets_match_the_paper() -> None:
    amspbh = method_preset("amspbh")
    assert (amspbh.meta_solver, amspbh.params, amspbh.opponents) == ("hedge", {"gamma": 0.7, "eta": 2.0},
                                                                     OpponentMode.POPULATION)
    assert method_preset("amspb").meta_solver == "uniform"
    amsdrl = method_preset("amsdrl")
    assert amsdrl.meta_solver == "latest" and amsdrl.opponents is OpponentMode.LATEST_SEQUENTIAL
    assert method_preset("nash").meta_solver == "nash"
    assert method_preset("amspbh", gamma=0.5).params == {"gamma": 0.5, "eta": 2.0}


def test_paper_scale_defaults() -> None:
    config = RunConfig()
    assert (config.generations, config.frames_per_oracle, config.num_envs) == (13, 50_000_000, 6144)
    assert (config.evaluation.training_episodes, config.evaluation.final_episodes) == (600, 1024)
    assert config.pretrain.pursuer_opponents == ("trajectories",)
    assert config.pretrain.evader_opponents == ("frpn",)


def test_toml_round_trip(tmp_path) -> None:
    config = quick_default("amsdrl", seed=4)
    path = tmp_path / "run.toml"
    path.write_text(config.to_toml())
    assert load_run_config(path) == config


def test_method_given_as_a_preset_name(tmp_path) -> None:
    path = tmp_path / "run.toml"
    path.write_text('method = "amspb"\ngenerations = 2\n')
    config = load_run_config(path)
    assert config.method.meta_solver == "uniform" and config.generations == 2
    path.write_text('generations = 2\n[method]\nname = "amspbh"\nparams = {gamma = 0.5}\n')
    assert load_run_config(path).method.params == {"gamma": 0.5, "eta": 2.0}


@pytest.mark.parametrize(("text", "needle"), [
    ('method = "bogus"\n', "bogus"),
    ('[method]\nname = "x"\nmeta_solver = "bogus"\n', "bogus"),
    ('[method]\nname = "x"\nmeta_solver = "hedge"\nparams = {gama = 0.5}\n', "gama"),
    ('[method]\nname = "x"\nmeta_solver = "hedge"\nparams = {gamma = 1.5}\n', "gamma"),
    ('generation = 3\n', "generation"),
    ('[pretrain]\npursuer_opponents = ["teleporter"]\n', "teleporter"),
    ('[evaluation]\nfinal_opponents = ["hover", "ghost"]\n', "ghost"),
    ('[evaluation]\nepisodes = 3\n', "evaluation.episodes"),
    ('generations = 0\n', "generations"),
    ('backend = "mujoco"\n', "mujoco"),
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


def test_quadrotor_backend_checks_the_game_and_ppo_tables(tmp_path) -> None:
    from skyduel.runner.quadrotor import QuadrotorBackend

    good = quick_default().with_changes(ppo={"actor_hidden": [32]}, game={"capture_radius": 0.2})
    backend = QuadrotorBackend(good, tmp_path)
    assert backend.ppo_config.actor_hidden == (32,) and backend.ppo_config.num_envs == good.num_envs
    assert backend.game_config.capture_radius == 0.2
    for changes, needle in (({"game": {"capture_radus": 0.2}}, "capture_radus"),
                            ({"ppo": {"learning_rat": 1e-3}}, "learning_rat"),
                            ({"ppo": {"num_envs": 8}}, "ppo.num_envs")):
        with pytest.raises(ConfigError, match=needle):
            QuadrotorBackend(quick_default().with_changes(**changes), tmp_path)


def test_every_paper_config_loads() -> None:
    from pathlib import Path

    folder = Path(__file__).parents[2] / "papers" / "amspbh" / "configs"
    paths = sorted(folder.rglob("*.toml"))
    assert len(paths) >= 2 * (3 + 12)
    for path in paths:
        config = load_run_config(path)
        if "full" in path.parts:
            assert (config.generations, config.frames_per_oracle, config.num_envs) == (13, 50_000_000, 6144)
            assert config.evaluation.final_episodes == 1024
