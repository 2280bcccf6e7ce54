"""A user's oracle in ``skyduel run`` with two worker processes (and on Ray): installed as a package with an
entry point, or named by the run config's ``plugins`` key without installation; an unregistered name fails
with the registered ones and their sources before the run directory exists.

The plugin is a small package written into a temporary folder and put on ``PYTHONPATH`` with a hand-written
``*.dist-info`` (what ``pip install`` leaves), which ``importlib.metadata.entry_points`` finds. Its oracle
writes ``made_by.json`` (its name, process id and folder name) beside each member it makes.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import tomli_w

from skyduel import config as config_io
from tests.runner.conftest import build_toy_config

REPO = Path(__file__).resolve().parents[2]

ORACLE_MODULE = '''
"""A toy-world oracle: the best style against the mixture's most probable opponent, one skill step up."""

import json
import math
import os

import numpy as np

from skyduel.runner.toy import ToyStrategy


class StyleMatcher:
    """Matches (pursuer) or avoids (evader) the style of the opponent played most."""

    def __init__(self, name):
        self.name = name
        self.log = []

    def best_response(self, role, opponents, mixture, *, budget=None, warm_start=None, seed=0, folder=None,
                      generation=0):
        top = opponents[int(np.argmax(mixture))]
        style = top.style if role == "pursuer" else top.style + math.pi
        skill = (warm_start.skill if warm_start is not None else 0.0) + 1.0
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "made_by.json").write_text(json.dumps({"oracle": self.name, "pid": os.getpid(),
                                                          "folder": folder.name}))
        self.log = [{"frames": int(budget or 0), "skill": skill}]
        return ToyStrategy(folder.name, role, skill, style)


def build(argument, context):
    """The entry point's factory."""
    return StyleMatcher("style-matcher")
'''

LOCAL_MODULE = '''
"""The same oracle, not installed: it registers itself on import (a run config's ``plugins``)."""

from skyduel.oracles import register_oracle
from skyduel_demo_plugin.oracle import StyleMatcher


@register_oracle("style-matcher-local", "the demo oracle, registered by a plugin module")
def build(argument, context):
    return StyleMatcher("style-matcher-local")
'''


def write_plugin(root: Path, installed: bool) -> Path:
    """Write the plugin package under ``root`` (with a dist-info declaring its entry point when
    ``installed``) and return the folder to put on ``PYTHONPATH``."""
    package = root / "skyduel_demo_plugin"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text('"""Demo skyduel plugin."""\n')
    (package / "oracle.py").write_text(ORACLE_MODULE)
    (root / "my_local_oracles.py").write_text(LOCAL_MODULE)
    (root / "pyproject.toml").write_text(textwrap.dedent('''
        [project]
        name = "skyduel-demo-plugin"
        version = "0.1"
        [project.entry-points."skyduel.oracles"]
        style-matcher = "skyduel_demo_plugin.oracle:build"
        '''))
    if installed:  # what `pip install .` of that pyproject.toml leaves beside the package
        info = root / "skyduel_demo_plugin-0.1.dist-info"
        info.mkdir()
        (info / "METADATA").write_text("Metadata-Version: 2.1\nName: skyduel-demo-plugin\nVersion: 0.1\n")
        (info / "entry_points.txt").write_text("[skyduel.oracles]\n"
                                               "style-matcher = skyduel_demo_plugin.oracle:build\n")
    return root


def write_config(path: Path, pursuer: str, plugins: tuple[str, ...] = ()) -> Path:
    """A one-generation toy run whose pursuers come from ``pursuer`` (evaders: the toy's PPO)."""
    data = config_io.to_dict(build_toy_config(generations=1))
    data["oracles"]["pursuer"] = pursuer
    data["plugins"] = list(plugins)
    path.write_text(tomli_w.dumps(data))
    return path


def run_cli(arguments: list[str], cwd: Path, python_path: Path) -> tuple[subprocess.CompletedProcess, int]:
    """``python -m skyduel.cli ARGS`` with the plugin folder on ``PYTHONPATH``; return it and its pid."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(python_path), str(REPO)]),
           "OMP_NUM_THREADS": "1", "OMP_WAIT_POLICY": "PASSIVE"}
    process = subprocess.Popen([sys.executable, "-m", "skyduel.cli", *arguments], cwd=cwd, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    stdout, stderr = process.communicate(timeout=300)
    return subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr), process.pid


def assert_made_by(run: Path, oracle: str, parent_pid: int, workers: bool = True) -> None:
    """Every pursuer member of ``run`` was made by ``oracle`` (in another process than the CLI's)."""
    for generation in (0, 1):
        folder = run / "members" / "pursuer" / f"P-gen{generation:02d}"
        assert json.loads((folder / "member.json").read_text())["oracle"] == oracle
        made = json.loads((folder / "made_by.json").read_text())
        assert made["oracle"] == oracle and made["folder"] == folder.name  # the member's name, in workers too
        if workers:
            assert made["pid"] != parent_pid  # a worker process made it, with the plugin loaded there
        assert (folder / "policy.json").is_file() and (folder / "train_log.csv").is_file()
        evader = run / "members" / "evader" / f"E-gen{generation:02d}"
        assert json.loads((evader / "member.json").read_text())["oracle"] == "ppo"


def test_installed_plugin_oracle_runs_in_two_workers(tmp_path: Path) -> None:
    """An entry point names the oracle; ``skyduel run --workers 2`` builds it in the worker processes."""
    plugin = write_plugin(tmp_path / "site", installed=True)
    config = write_config(tmp_path / "run.toml", "style-matcher")
    done, pid = run_cli(["run", str(config), "--out", "runs/a", "--workers", "2", "--no-report", "--quiet"],
                        tmp_path, plugin)
    assert done.returncode == 0, done.stderr[-3000:]
    assert_made_by(tmp_path / "runs" / "a", "style-matcher", pid)


def test_plugins_key_loads_an_uninstalled_module_in_every_worker(tmp_path: Path) -> None:
    """Without a dist-info the entry point is absent; ``plugins`` imports the module in parent and workers,
    and the resolved config written beside the results keeps the key."""
    plugin = write_plugin(tmp_path / "code", installed=False)
    config = write_config(tmp_path / "run.toml", "style-matcher-local", plugins=("my_local_oracles",))
    done, pid = run_cli(["run", str(config), "--out", "runs/b", "--workers", "2", "--no-report", "--quiet"],
                        tmp_path, plugin)
    assert done.returncode == 0, done.stderr[-3000:]
    run = tmp_path / "runs" / "b"
    assert_made_by(run, "style-matcher-local", pid)
    assert config_io.read_toml(run / "config.toml")["plugins"] == ["my_local_oracles"]


@pytest.mark.ray
@pytest.mark.slow  # ~18 s; plugins in worker processes stay in the default run (two-worker tests above)
def test_plugin_oracle_runs_on_ray(tmp_path: Path) -> None:
    """The same run on a local Ray instance the CLI starts: Ray workers load the plugin too."""
    pytest.importorskip("ray")
    plugin = write_plugin(tmp_path / "site", installed=True)
    config = write_config(tmp_path / "run.toml", "style-matcher-local", plugins=("my_local_oracles",))
    arguments = ["run", str(config), "--out", "runs/c", "--executor", "ray", "--no-report", "--quiet"]
    done, pid = run_cli(arguments, tmp_path, plugin)
    assert done.returncode == 0, done.stderr[-3000:]
    assert_made_by(tmp_path / "runs" / "c", "style-matcher-local", pid)


def test_unregistered_oracle_fails_in_one_line_before_the_run_directory(tmp_path: Path) -> None:
    """The error names the unknown oracle and every registered one with its source, the plugin's too."""
    plugin = write_plugin(tmp_path / "site", installed=True)
    config = write_config(tmp_path / "run.toml", "no-such-oracle")
    done, _ = run_cli(["run", str(config), "--out", "runs/d", "--workers", "2"], tmp_path, plugin)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    line = lines[0]
    assert "oracles.pursuer" in line and "'no-such-oracle'" in line
    assert "ppo (built-in)" in line and "frozen:<policy> (built-in)" in line
    assert ("style-matcher (entry point style-matcher = skyduel_demo_plugin.oracle:build "
            "(skyduel-demo-plugin 0.1))") in line
    assert not (tmp_path / "runs").exists()


def test_missing_plugin_module_is_a_config_error(tmp_path: Path) -> None:
    """A ``plugins`` module that cannot be imported fails in one line naming it."""
    config = write_config(tmp_path / "run.toml", "ppo", plugins=("no_such_plugin_module",))
    done, _ = run_cli(["run", str(config), "--out", "runs/e"], tmp_path, tmp_path)
    assert done.returncode == 2
    assert "plugins: cannot import 'no_such_plugin_module'" in done.stderr
    assert not (tmp_path / "runs").exists()


def test_plugins_key_registers_before_the_names_are_checked(tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """In this process: one plugin module registers an oracle and a meta-solver that the same mapping names;
    both keep the plugin module as their source, and the key round-trips through TOML."""
    from skyduel.meta_solvers import sources
    from skyduel.oracles import oracle_entry
    from skyduel.runner import RunConfig, load_run_config

    (tmp_path / "inprocess_plugin_29.py").write_text(textwrap.dedent('''
        import dataclasses

        import numpy as np

        from skyduel.meta_solvers import register_meta_solver
        from skyduel.oracles import register_oracle


        @register_oracle("inprocess-29", "an oracle of this test")
        def build(argument, context):
            raise NotImplementedError


        @dataclasses.dataclass(frozen=True)
        class Even29:
            def __call__(self, game, role):
                other = next(r for r in game.roles if r != role)
                return np.full(len(game.members(other)), 1.0 / len(game.members(other)))


        register_meta_solver("even-29", Even29)
        '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    data = config_io.to_dict(build_toy_config())
    data.update(plugins=["inprocess_plugin_29"], oracles={**data["oracles"], "pursuer": "inprocess-29"},
                method={"name": "even", "meta_solver": {"name": "even-29"}})
    config = RunConfig.from_mapping(data)
    assert config.plugins == ("inprocess_plugin_29",) and config.oracles.pursuer == "inprocess-29"
    assert oracle_entry("inprocess-29")[0].source == "plugin module inprocess_plugin_29"
    assert sources()["even-29"] == "plugin module inprocess_plugin_29"
    (tmp_path / "run.toml").write_text(config.to_toml())
    assert load_run_config(tmp_path / "run.toml") == config


@pytest.mark.parametrize("value", ["my_module", [""], [3]])
def test_plugins_key_must_list_module_names(value: object) -> None:
    """A string instead of a list, an empty name or a number fails naming the key."""
    from skyduel.errors import ConfigError
    from skyduel.runner import RunConfig

    with pytest.raises(ConfigError, match="plugins: expected"):
        RunConfig.from_mapping({**config_io.to_dict(build_toy_config()), "plugins": value})
