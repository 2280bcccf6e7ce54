"""``skyduel train`` end to end on a tiny budget: outputs exist, load back, bad input fails cleanly."""

from __future__ import annotations

import csv
import sys

import pytest

from skyduel.cli import main
from skyduel.config import load_toml
from skyduel.oracles.ppo import PPOConfig, load_policy

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def test_train_writes_policy_onnx_config_and_log(tmp_path, capsys):
    out = tmp_path / "p0"
    code = main(["train", "--role", "pursuer", "--against", "hover,circle", "--frames", "1",
                 "--num-envs", "16", "--seed", "3", "--out", str(out), "--no-progress"])
    assert code == 0
    for name in ("policy.pt", "policy.onnx", "config.toml", "train_log.csv"):
        assert (out / name).is_file(), name
    policy = load_policy(out, role="pursuer")
    assert policy.name == "p0"
    document = tomllib.loads((out / "config.toml").read_text())
    assert document["train"]["against"] == "hover,circle" and document["ppo"]["num_envs"] == 16
    with open(out / "train_log.csv") as stream:
        assert len(list(csv.DictReader(stream))) == 1
    assert "trained pursuer" in capsys.readouterr().out

    # the trained pursuer's folder is a valid opponent for an evader
    code = main(["train", "--role", "evader", "--against", str(out), "--frames", "1", "--num-envs", "16",
                 "--out", str(tmp_path / "e0"), "--no-progress"])
    assert code == 0 and (tmp_path / "e0" / "policy.pt").is_file()


def test_train_config_file_overrides_preset(tmp_path):
    (tmp_path / "ppo.toml").write_text("[ppo]\nactor_hidden = [16]\ncritic_hidden = [16]\nnum_envs = 8\n")
    out = tmp_path / "run"
    assert main(["train", "--role", "pursuer", "--against", "hover", "--frames", "1", "--config",
                 str(tmp_path / "ppo.toml"), "--out", str(out), "--no-progress"]) == 0
    import tomli_w
    document = tomllib.loads((out / "config.toml").read_text())
    assert document["ppo"]["actor_hidden"] == [16]
    (tmp_path / "only_ppo.toml").write_text(tomli_w.dumps(document["ppo"]))
    assert load_toml(PPOConfig, tmp_path / "only_ppo.toml").num_envs == 8


def test_train_scores_checkpoints_when_the_config_asks(tmp_path):
    from skyduel.oracles.ppo.checkpoint import load_checkpoint

    (tmp_path / "ppo.toml").write_text("[ppo]\nactor_hidden = [8]\ncritic_hidden = [8]\nnum_envs = 8\n"
                                       "rollout_steps = 4\nselection_points = 2\nselection_games = 4\n"
                                       "selection_finalists = 0\n")
    out = tmp_path / "selected"
    assert main(["train", "--role", "evader", "--against", "frpn", "--frames", "64", "--config",
                 str(tmp_path / "ppo.toml"), "--out", str(out), "--no-progress"]) == 0
    selection = load_checkpoint(out)["metadata"]["selection"]
    assert len(selection["candidates"]) == 2 and selection["frames"] in (32, 64)


@pytest.mark.parametrize(("arguments", "message"), [
    (["--against", "frpn"], "is a pursuer policy"),
    (["--against", "nonexistent"], "unknown policy"),
    (["--against", "hover", "--preset", "cpu", "--num-envs", "0"], "num_envs"),
])
def test_train_bad_input_is_a_clean_error(tmp_path, capsys, arguments, message):
    code = main(["train", "--role", "pursuer", *arguments, "--frames", "1", "--out", str(tmp_path / "x"),
                 "--no-progress"])
    assert code == 2
    assert message in capsys.readouterr().err
