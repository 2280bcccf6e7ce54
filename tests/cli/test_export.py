"""``skyduel export POLICY --c DIR``: a checkpoint becomes C files (or a firmware app) that compile."""

from __future__ import annotations

import json
import shutil

import pytest

from skyduel.cli import main
from skyduel.oracles.ppo import PPO, PPOConfig, save_agent
from skyduel.oracles.ppo.c_export import C_FILES
from skyduel.oracles.ppo.c_policy import c_compiler


@pytest.fixture
def checkpoint(tmp_path):
    """A freshly initialized CPU-preset pursuer saved as policy.pt."""
    path = tmp_path / "p0" / "policy.pt"
    path.parent.mkdir()
    save_agent(path, PPO(24, 4, PPOConfig.cpu(), seed=3), "pursuer", name="p0")
    return path


@pytest.mark.skipif(c_compiler() is None, reason="no C compiler (gcc or $CC) installed")
def test_export_writes_a_firmware_app_and_checks_it(checkpoint, tmp_path, capsys) -> None:
    """--firmware-app puts the C files in DIR/src; --check compiles them (and reports the M4F footprint)."""
    out = tmp_path / "app"
    assert main(["export", str(checkpoint), "--c", str(out), "--firmware-app", "--check"]) == 0
    printed = capsys.readouterr().out
    for name in (*C_FILES, "skyduel_app.c", "skyduel_app_config.h"):
        assert (out / "src" / name).is_file(), name
    manifest = json.loads((out / "src" / "skyduel_policy.json").read_text())
    assert manifest["role"] == "pursuer" and manifest["layers"] == [24, 128, 128, 4]
    assert "host: compiled with -std=c99 -Wall -Wextra -Werror -O2" in printed
    if shutil.which("arm-none-eabi-gcc"):
        assert "cortex-m4f: flash" in printed and (out / "footprint.json").is_file()


def test_export_of_a_missing_policy_is_a_one_line_error(tmp_path, capsys) -> None:
    """A path that is no checkpoint exits 2 with a message naming it."""
    assert main(["export", str(tmp_path / "none.pt"), "--c", str(tmp_path / "c")]) == 2
    assert "does not exist" in capsys.readouterr().err
