"""A RayExecutor that starts its own local instance shuts it down; the CLI does the same (slow: ~20 s)."""

from __future__ import annotations

import re

import pytest

ray = pytest.importorskip("ray")

from skyduel.cli import main  # noqa: E402
from skyduel.distributed import RayExecutor  # noqa: E402
from tests.distributed.conftest import EXAMPLE_SWEEP  # noqa: E402

pytestmark = [pytest.mark.ray, pytest.mark.slow]


def _square(value: int) -> int:
    return value * value


def test_own_instance_is_started_and_shut_down(tmp_path, capsys) -> None:
    if ray.is_initialized():
        ray.shutdown()
    with RayExecutor(local_num_cpus=2, max_retries=1) as executor:
        assert executor.cluster_resources()["CPU"] == 2
        assert executor.map(_square, [1, 2, 3]) == [1, 4, 9]
        assert "max_retries=1" in repr(executor)
    assert not ray.is_initialized()
    code = main(["sweep", str(EXAMPLE_SWEEP), "--out", str(tmp_path), "--only", "amspb-seed0",
                 "--executor", "ray", "--task-cpus", "1", "--poll", "0.5"])
    assert code == 0 and not ray.is_initialized()
    assert re.search(r"amspb-seed0\s+14/14\s+finished", capsys.readouterr().out)
