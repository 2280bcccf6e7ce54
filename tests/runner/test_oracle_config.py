"""Each role's oracle in the run config: ``[oracles]``, the keys it replaced, and bad names."""

from __future__ import annotations

from pathlib import Path

import pytest

from skyduel.errors import ConfigError, UnknownNameError
from skyduel.runner import RunConfig, load_run_config, quick_default


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "run.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_quick_default_clones_frpn_into_the_pursuer() -> None:
    config = quick_default()
    assert (config.oracles.pursuer, config.oracles.evader) == ("imitation:frpn", "ppo")
    assert config.oracles.imitation.kickstart_steps == 8


def test_oracles_table_round_trips(tmp_path: Path) -> None:
    path = _write(tmp_path, '[oracles]\npursuer = "frozen:frpn"\nevader = "imitation:apf"\n')
    config = load_run_config(path)
    assert (config.oracles.of("pursuer"), config.oracles.of("evader")) == ("frozen:frpn", "imitation:apf")
    again = _write(tmp_path, config.to_toml())
    assert load_run_config(again) == config


def test_configs_written_before_the_oracles_table_keep_loading(tmp_path: Path) -> None:
    """A run directory's config.toml of the earlier layout (pretrain.*_oracle, [pretrain.imitation])."""
    old = ('[pretrain]\npursuer_oracle = "imitation:frpn"\nevader_oracle = "ppo"\n'
           '[pretrain.imitation]\nkickstart_steps = 3\nrounds = 2\n')
    config = load_run_config(_write(tmp_path, old))
    assert config.oracles.pursuer == "imitation:frpn" and config.oracles.evader == "ppo"
    assert config.oracles.imitation.kickstart_steps == 3 and config.oracles.imitation.rounds == 2
    assert config == RunConfig.from_mapping({"oracles": {"pursuer": "imitation:frpn",
                                                         "imitation": {"kickstart_steps": 3, "rounds": 2}}})


@pytest.mark.parametrize(("text", "error", "needle"), [
    ('[oracles]\npursuer = "sac"\n', UnknownNameError,
     "oracles.pursuer: unknown oracle 'sac'; known oracles:"),
    ('[oracles]\nevader = "frozen:frpn"\n', ConfigError,
     "oracles.evader: the policy 'frpn' plays the pursuer, but this oracle makes evader members"),
    ('[oracles]\npursuer = "imitation:apf"\n', ConfigError,
     "oracles.pursuer: the teacher 'apf' plays the evader"),
    ('[oracles]\npursuer = "imitation"\n', UnknownNameError, "needs an argument: imitation:<teacher>"),
    ('[pretrain]\npursuer_oracle = "ppo"\n[oracles]\npursuer = "frozen:frpn"\n', ConfigError,
     "pretrain.pursuer_oracle and oracles.pursuer disagree"),
])
def test_bad_oracles_are_refused_by_key(tmp_path: Path, text: str, error: type, needle: str) -> None:
    with pytest.raises(error, match=needle):
        load_run_config(_write(tmp_path, text))


def test_a_role_can_train_on_its_own_game_count(tmp_path: Path) -> None:
    """``oracles.evader_num_envs`` sizes the evader's PPO rollouts; the pursuer keeps the run's count."""
    from skyduel.policy import Role
    from skyduel.runner.quadrotor import QuadrotorWorld

    config = load_run_config(_write(tmp_path, 'num_envs = 32\nppo_preset = "cpu"\n'
                                              '[oracles]\nevader_num_envs = 16\n'))
    assert load_run_config(_write(tmp_path, config.to_toml())) == config
    world = QuadrotorWorld(config, tmp_path / "members")
    assert world.oracle_context(Role.EVADER).ppo.num_envs == 16
    assert world.oracle_context(Role.PURSUER).ppo.num_envs == 32
    assert world.oracle_context().ppo.num_envs == 32
    with pytest.raises(ConfigError, match=r"oracles\.evader_num_envs: must be >= 0, got -1"):
        load_run_config(_write(tmp_path, '[oracles]\nevader_num_envs = -1\n'))


def test_the_evader_trains_on_its_own_game_count_in_a_run(tmp_path: Path) -> None:
    """A tiny real-game pretraining run: the evader's rollouts hold 16 games x 8 steps, the pursuer's
    32 x 8."""
    import pandas as pd

    from skyduel.runner import start_run

    config = load_run_config(_write(tmp_path, (
        'generations = 0\nframes_per_oracle = 512\nnum_envs = 32\nppo_preset = "cpu"\n'
        '[pretrain]\nframes = 512\n[oracles]\nevader_num_envs = 16\n'
        '[evaluation]\ntraining_episodes = 4\nfinal_episodes = 4\nnum_envs = 64\ntrajectory_plots = 0\n'
        'final_opponents = ["hover", "frpn"]\n'
        '[ppo]\nactor_hidden = [16]\ncritic_hidden = [16]\nrollout_steps = 8\nnum_mini_batches = 2\n')))
    directory = start_run(config, tmp_path / "run", report=False)
    for role, name, games in (("pursuer", "P-gen00", 32), ("evader", "E-gen00", 16)):
        log = pd.read_csv(directory.root / "members" / role / name / "train_log.csv")
        assert log["frames"].iloc[0] == games * 8, (role, log["frames"].tolist())


def test_the_geofence_goes_to_the_named_roles_only_and_survives_the_saved_config(tmp_path: Path) -> None:
    """``[oracles.geofence] roles = ["pursuer"]``: the pursuer's PPO settings carry the filter, the
    evader's do not; the config written beside a run reads back equal; a bad key is named."""
    from skyduel.policy import Role
    from skyduel.runner.quadrotor import QuadrotorWorld

    config = load_run_config(_write(tmp_path, 'ppo_preset = "cpu"\n[oracles.geofence]\nroles = ["pursuer"]\n'
                                              'lag = 0.25\n'))
    assert load_run_config(_write(tmp_path, config.to_toml())) == config
    world = QuadrotorWorld(config, tmp_path / "members")
    assert world.oracle_context(Role.PURSUER).ppo.geofence.lag == 0.25
    assert world.oracle_context(Role.EVADER).ppo.geofence is None
    assert config.ppo.geofence is None  # the run's shared [ppo] table stays the paper's
    with pytest.raises(ConfigError, match="geofence"):
        load_run_config(_write(tmp_path, '[oracles.geofence]\nlagg = 0.2\n'))
