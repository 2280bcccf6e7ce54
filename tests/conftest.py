"""Suite-wide fixtures: every test leaves the name registries (oracles, policies, meta-solvers) as it found
them, so a plugin one test registers never shows up in another test's listing, whatever the order or the
worker that runs them (`pytest -n 2 --dist worksteal` moves tests between workers); and one local Ray
instance per test process serves every test that asks for ``ray_instance``."""

from __future__ import annotations

import sys
from collections.abc import Iterator

import pytest

from skyduel import plugins
from skyduel.meta_solvers import solvers
from skyduel.oracles import registry


@pytest.fixture(autouse=True)
def _restore_name_registries() -> Iterator[None]:
    """Snapshot the registries before the test and put the snapshot back after it; plugin modules the test
    imported are forgotten too, so the next test that names one imports it and registers it again."""
    saved = [(table, table.copy()) for table in (solvers._REGISTRY, solvers._SOURCES, registry._ORACLES,
                                                  registry._REGISTRY, plugins._LOADED_GROUPS)]
    modules = set(plugins._LOADED_MODULES)
    yield
    for table, snapshot in saved:
        table.clear()
        table.update(snapshot)
    for name in plugins._LOADED_MODULES - modules:
        sys.modules.pop(name, None)
    plugins._LOADED_MODULES.intersection_update(modules)


@pytest.fixture(scope="session")
def _ray_for_the_session() -> Iterator[None]:
    """Shut down, after the last test of this process, the Ray instance that ``ray_instance`` started."""
    yield
    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        ray.shutdown()


@pytest.fixture
def ray_instance(_ray_for_the_session: None) -> object:
    """A local Ray instance of 2 CPUs, started once per test process (~5 s) and started again if a test shut
    it down; skipped without the ray extra."""
    ray = pytest.importorskip("ray")
    if not ray.is_initialized():
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    return ray
