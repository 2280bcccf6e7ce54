"""Pre-flight: a run that cannot start is refused in one line before anything is written, and leaves
nothing behind (not even the parent folders it would have created)."""

from __future__ import annotations

import errno
import os

import pytest

from skyduel.cli import main
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.io import AtomicWriteError
from skyduel.runner import PretrainConfig, start_run
from skyduel.runner import preflight as preflight_module
from skyduel.runner.preflight import check_device
from tests.runner.conftest import build_toy_config


def _write(tmp_path, config) -> str:
    path = tmp_path / "config.toml"
    path.write_text(config.to_toml())
    return str(path)


def test_an_unavailable_cuda_device_is_one_line_and_leaves_nothing(tmp_path, capsys) -> None:
    out = tmp_path / "new" / "run"
    # cuda:99 exists on no machine, with or without a GPU; plain cuda is checked where there is none
    devices = ["cuda:99"]
    import torch

    if not torch.cuda.is_available():
        devices.append("cuda")
    for device in devices:
        code = main(["run", _write(tmp_path, build_toy_config()), "--device", device, "--out", str(out),
                     "--quiet"])
        err = capsys.readouterr().err
        assert code == 2 and f"device: {device!r} is not available here" in err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
        assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("device", ["gpu", "cuda:x", "tpu"])
def test_a_device_torch_does_not_know_is_refused(device: str) -> None:
    with pytest.raises(ConfigError, match="device"):
        check_device(device)


def test_a_missing_extra_is_named(tmp_path, monkeypatch) -> None:
    real = preflight_module.importlib.util.find_spec
    monkeypatch.setattr(preflight_module.importlib.util, "find_spec",
                        lambda name, *args: None if name == "onnx" else real(name, *args))
    config = build_toy_config().with_changes(world="quadrotor")
    with pytest.raises(ConfigError, match=r"needs the package 'onnx'.*skyduel\[export\]"):
        start_run(config, tmp_path / "run")
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(("changes", "error", "needle"), [
    ({"pretrain": PretrainConfig(pursuer_opponents=("frpn",))}, ConfigError,
     "pretrain.pursuer_opponents: 'frpn' plays the pursuer"),
    ({"world": "quadrotor", "ppo": {"bogus": 1}}, ConfigError, "bogus"),
    ({"world": "quadrotor", "game": {"capture_radius": "far"}}, ConfigError, "capture_radius"),
])
def test_bad_opponents_and_backend_tables_fail_before_the_directory(tmp_path, changes, error, needle) -> None:
    with pytest.raises(error, match=needle):  # the typed game/ppo tables refuse it when the config is made
        start_run(build_toy_config().with_changes(**changes), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_an_unknown_opponent_is_refused(tmp_path) -> None:
    with pytest.raises(UnknownNameError, match="nosuch"):
        build_toy_config().with_changes(pretrain=PretrainConfig(evader_opponents=("nosuch",)))


def test_an_output_below_a_file_is_refused(tmp_path) -> None:
    (tmp_path / "file").write_text("keep me")
    with pytest.raises(ConfigError, match="is a file, not a folder"):
        start_run(build_toy_config(), tmp_path / "file" / "run")
    assert (tmp_path / "file").read_text() == "keep me"


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_an_unwritable_folder_is_refused(tmp_path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    try:
        with pytest.raises(ConfigError, match="not writable"):
            start_run(build_toy_config(), locked / "run")
    finally:
        locked.chmod(0o700)


def test_a_full_disk_while_creating_the_directory_leaves_nothing(tmp_path, monkeypatch) -> None:
    def full(source, target):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("skyduel.io._replace", full)
    with pytest.raises(AtomicWriteError, match=r"config.toml failed \(No space left on device\)"):
        start_run(build_toy_config(), tmp_path / "a" / "run")
    assert not (tmp_path / "a").exists()
    (tmp_path / "mine").mkdir()  # an empty folder the user made is kept, and emptied of what the run wrote
    with pytest.raises(AtomicWriteError):
        start_run(build_toy_config(), tmp_path / "mine")
    assert list((tmp_path / "mine").iterdir()) == []


def test_a_failing_backend_leaves_nothing(tmp_path, monkeypatch) -> None:
    def broken(*args, **kwargs):
        raise ConfigError("world: broken on purpose")

    monkeypatch.setattr("skyduel.runner.api.make_world", broken)
    with pytest.raises(ConfigError, match="broken on purpose"):
        start_run(build_toy_config(), tmp_path / "run")
    assert not (tmp_path / "run").exists()
