"""The registries and their plugins: each registry module imports alone (no cycle with the built-in oracles),
the built-in oracles implement the ``skyduel.egta.Oracle`` signature exactly, and installed entry points
add meta-solvers and policies with their sources (a dist-info on ``PYTHONPATH`` stands for ``pip install``).
"""

from __future__ import annotations

import ast
import inspect
import os
import subprocess
import sys
import typing
from pathlib import Path

import pytest

import skyduel
from skyduel.egta.oracle import Oracle
from skyduel.oracles import make_oracle

REPO = Path(skyduel.__file__).resolve().parents[1]


def _python(code: str, python_path: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter with this tree (and ``python_path``) importable."""
    paths = [str(python_path)] if python_path is not None else []
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([*paths, str(REPO)]), "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("module", ["skyduel.plugins", "skyduel.oracles.registry",
                                    "skyduel.oracles.best_responses", "skyduel.meta_solvers.solvers"])
def test_each_registry_module_imports_alone_in_a_fresh_process(module: str) -> None:
    """Importing one registry module first leaves every built-in oracle and meta-solver registered."""
    done = _python(f"import {module}\n"
                   "from skyduel.oracles.registry import oracle_names\n"
                   "from skyduel.meta_solvers.solvers import names\n"
                   "assert oracle_names() == ['frozen', 'imitation', 'ppo'], oracle_names()\n"
                   "assert 'hedge' in names()\n")
    assert done.returncode == 0, done.stderr[-2000:]


def test_the_oracle_registry_imports_no_built_in_oracle() -> None:
    """``registry.py`` names no module of the built-in oracles, lazily or not (the cycle is gone)."""
    tree = ast.parse((REPO / "skyduel" / "oracles" / "registry.py").read_text(encoding="utf-8"))
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    imported |= {f"{node.module}.{alias.name}" for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                 for alias in node.names}
    assert not any("best_responses" in name for name in imported if name)


def _parameters(function: typing.Callable[..., typing.Any]) -> list[tuple[str, object, object, object]]:
    """(name, kind, default, resolved type) of each parameter but ``self``."""
    hints = typing.get_type_hints(function)
    return [(name, parameter.kind, parameter.default, hints.get(name))
            for name, parameter in inspect.signature(function).parameters.items() if name != "self"]


def _learner(name: str) -> object:
    """The PPO and imitation learners themselves (they import torch)."""
    from skyduel.oracles.imitation import ImitationOracle
    from skyduel.oracles.ppo import PPOOracle

    return {"PPOOracle": PPOOracle, "ImitationOracle": ImitationOracle}[name]()


@pytest.mark.parametrize("spec", ["ppo", "imitation:frpn", "frozen:apf", "PPOOracle", "ImitationOracle"])
def test_built_in_oracles_have_the_oracle_signature_exactly(spec: str) -> None:
    """Same parameter names, kinds, defaults and resolved types as ``Oracle.best_response`` (not only the
    method name a ``runtime_checkable`` check looks at), and a return type that is a policy: the registered
    oracles and the two learners they drive."""
    oracle = _learner(spec) if spec.endswith("Oracle") else make_oracle(spec)
    assert isinstance(oracle, Oracle)
    method = type(oracle).best_response
    assert _parameters(method) == _parameters(Oracle.best_response)
    assert typing.get_type_hints(method)["return"] is skyduel.policy.Policy


def _install(root: Path) -> Path:
    """A package with a meta-solver and a policy, declared as entry points in a hand-written dist-info."""
    root.mkdir()
    (root / "demo_plugin.py").write_text('''
"""Demo meta-solver and policy."""
import dataclasses

import numpy as np

from skyduel.config import Checked


@dataclasses.dataclass(frozen=True)
class Flat(Checked):
    """Uniform over the opponents, by another name."""

    def __call__(self, game, role):
        other = next(r for r in game.roles if r != role)
        count = len(game.members(other))
        return np.full(count, 1.0 / count)


class Still:
    """An evader that does not move."""

    role = "evader"

    def __init__(self, num_envs=None, config=None, seed=None):
        self.name = "still-demo"

    def act(self, obs, index=None):
        return np.zeros((len(obs), 4), dtype=np.float32)

    def reset(self, mask=None, rng=None):
        pass
''')
    info = root / "demo_plugin-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: demo-plugin\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[skyduel.meta_solvers]\nflat-demo = demo_plugin:Flat\n\n"
                                           "[skyduel.policies]\nstill-demo = demo_plugin:Still\n")
    return root


def test_entry_points_add_meta_solvers_and_policies_with_their_source(tmp_path: Path) -> None:
    """The registries load their groups on first use; unknown names list the plugin's with its source."""
    code = '''
from skyduel.errors import UnknownNameError
from skyduel.meta_solvers import get, sources
from skyduel.oracles import make_policy, policy_entry

assert type(get("flat-demo")).__name__ == "Flat"
assert sources()["flat-demo"] == "entry point flat-demo = demo_plugin:Flat (demo-plugin 1.0)", sources()
assert sources()["hedge"] == "built-in"
assert make_policy("still-demo").name == "still-demo"
assert policy_entry("still-demo").role.value == "evader"
try:
    get("nope")
except UnknownNameError as error:
    assert "flat-demo (entry point flat-demo = demo_plugin:Flat (demo-plugin 1.0))" in str(error), error
    assert "hedge (built-in)" in str(error)
else:
    raise AssertionError("no error")
try:
    policy_entry("nope")
except UnknownNameError as error:
    assert "still-demo (entry point still-demo = demo_plugin:Still (demo-plugin 1.0))" in str(error), error
'''
    done = _python(code, _install(tmp_path / "site"))
    assert done.returncode == 0, done.stderr[-2000:]


def test_a_broken_entry_point_names_itself(tmp_path: Path) -> None:
    """An entry point that cannot be imported fails with a ``ConfigError`` naming the plugin."""
    root = tmp_path / "site"
    info = root / "broken-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: broken\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[skyduel.oracles]\nbroken = no_such_module:build\n")
    done = _python("from skyduel.errors import ConfigError\n"
                   "from skyduel.oracles import oracle_names\n"
                   "try:\n    oracle_names()\n"
                   "except ConfigError as error:\n    print(error)\n", root)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "plugin entry point broken = no_such_module:build (broken 0.1): cannot load it" in done.stdout
