"""Without Ray: nothing outside skyduel.distributed imports it, and asking for it names the extra."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

import pytest

import skyduel
from skyduel.cli import main
from skyduel.distributed import RAY_EXTRA_HINT, RayExecutor, RayNotInstalledError, require_ray
from skyduel.distributed.cli_options import add_executor_arguments, executor_name, make_executor
from skyduel.egta.executor import LocalExecutor, ProcessExecutor
from skyduel.errors import ConfigError, SkyduelError
from tests.distributed.conftest import EXAMPLE_SWEEP


@pytest.fixture
def no_ray(monkeypatch) -> None:
    """Make ``import ray`` fail as if the extra were not installed."""
    for name in list(sys.modules):
        if name == "ray" or name.startswith("ray."):
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "ray", None)


def test_asking_for_ray_without_it_names_the_extra(no_ray) -> None:
    with pytest.raises(RayNotInstalledError, match=re.escape(RAY_EXTRA_HINT)):
        require_ray()
    with pytest.raises(RayNotInstalledError, match=r"skyduel\[ray\]"):
        RayExecutor(num_cpus=1)
    error = RayNotInstalledError("x")
    assert isinstance(error, SkyduelError) and isinstance(error, ImportError)
    args = argparse.Namespace(executor="ray", ray_address=None, task_cpus=None, task_gpus=None)
    with pytest.raises(RayNotInstalledError, match=r"pip install 'skyduel\[ray\]'"):
        make_executor(args)


def test_cli_reports_the_missing_extra_cleanly(no_ray, tmp_path, capsys) -> None:
    code = main(["sweep", str(EXAMPLE_SWEEP), "--out", str(tmp_path), "--executor", "ray"])
    assert code == 2
    assert "pip install 'skyduel[ray]'" in capsys.readouterr().err


def test_library_imports_without_loading_ray() -> None:
    code = ("import sys, skyduel.distributed, skyduel.distributed.sweep_runner, skyduel.cli.sweep, "
            "skyduel.egta, skyduel.runner; from skyduel.cli import build_parser; build_parser(); "
            "assert 'ray' not in sys.modules, 'ray was imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_only_the_distributed_package_mentions_ray_imports() -> None:
    root = Path(skyduel.__file__).parent
    pattern = re.compile(r"^\s*(import ray\b|from ray\b)|import_module\([\"']ray[\"']", re.MULTILINE)
    offenders = [str(path.relative_to(root)) for path in root.rglob("*.py")
                 if pattern.search(path.read_text(encoding="utf-8"))
                 and path.parent.name != "distributed"]
    assert offenders == []


def test_executor_options() -> None:
    parser = argparse.ArgumentParser()
    add_executor_arguments(parser)
    assert executor_name(parser.parse_args([])) == "local"
    assert executor_name(parser.parse_args(["--ray-address", "auto"])) == "ray"
    with pytest.raises(ConfigError, match="--ray-address needs --executor ray"):
        executor_name(parser.parse_args(["--executor", "local", "--ray-address", "auto"]))
    assert isinstance(make_executor(parser.parse_args([])), LocalExecutor)
    pool = make_executor(parser.parse_args(["--executor", "process", "--workers", "1"]))
    assert isinstance(pool, ProcessExecutor)
    pool.close()
