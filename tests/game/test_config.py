"""GameConfig: paper defaults, TOML round trip, errors that name the bad key."""

from __future__ import annotations

import pytest

from skyduel.config import from_dict, load_toml, replace, save_toml, to_dict
from skyduel.errors import ConfigError
from skyduel.game import GameConfig


def test_defaults_are_the_papers() -> None:
    config = GameConfig()
    assert config.arena_size == (4.0, 5.0, 2.0)
    assert config.arena_low == (-2.0, -2.5, 0.0) and config.arena_high == (2.0, 2.5, 2.0)
    assert config.capture_radius == 0.1 and config.horizon_s == 10.0
    assert (config.policy_hz, config.physics_hz) == (50, 500)
    assert config.horizon_steps == 500
    coefficients = (config.kappa_br, config.kappa_sm, config.kappa_b, config.kappa_c, config.kappa_app,
                    config.kappa_s, config.v_safe, config.alpha_close)
    assert coefficients == (0.001, 0.002, 10.0, 10.0, 0.25, 0.0025, 2.0, 3.0)
    spawn = config.training_spawn
    assert (spawn.roll_pitch_max_deg, spawn.yaw_max_deg, spawn.velocity_max) == (5.0, 180.0, 0.1)
    assert (spawn.min_separation, spawn.wall_clearance) == (0.5, 0.5)
    evaluation = config.evaluation_spawn
    assert evaluation.pursuer_position == (0.0, -1.5, 1.0) and evaluation.evader_position == (0.0, 1.5, 1.0)
    assert evaluation.position_radius == 0.1
    assert config.domain_randomization is True


def test_toml_round_trip(tmp_path) -> None:
    config = replace(GameConfig(), capture_radius=0.2, domain_randomization=False,
                     training_spawn={"min_separation": 1.0})
    path = tmp_path / "game.toml"
    save_toml(config, path)
    loaded = load_toml(GameConfig, path)
    assert loaded == config
    assert loaded.training_spawn.min_separation == 1.0 and loaded.training_spawn.wall_clearance == 0.5
    assert to_dict(loaded)["evaluation_spawn"]["pursuer_position"] == [0.0, -1.5, 1.0]


def test_unknown_keys_are_named() -> None:
    with pytest.raises(ConfigError, match="capture_radiuss"):
        from_dict(GameConfig, {"capture_radiuss": 0.1})
    with pytest.raises(ConfigError, match=r"training_spawn\.yaw"):
        from_dict(GameConfig, {"training_spawn": {"yaw": 10.0}})


@pytest.mark.parametrize(("changes", "field"), [
    ({"capture_radius": -0.1}, "capture_radius"),
    ({"horizon_s": 0.0}, "horizon_s"),
    ({"kappa_b": float("nan")}, "kappa_b"),
    ({"physics_hz": 510}, "physics_hz"),
    ({"arena_size": [4.0, 0.0, 2.0]}, "arena_size"),
    ({"training_spawn": {"wall_clearance": 1.5}}, "wall_clearance"),
    ({"training_spawn": {"roll_pitch_max_deg": 95.0}}, "roll_pitch_max_deg"),
    ({"evaluation_spawn": {"pursuer_position": [0.0, -2.45, 1.0]}}, "pursuer_position"),
])
def test_out_of_range_values_are_named(changes: dict, field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        from_dict(GameConfig, changes)
