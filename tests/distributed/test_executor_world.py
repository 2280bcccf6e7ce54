"""ExecutorWorld without Ray: chunked evaluation and job-based training equal the in-process world."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from skyduel.distributed import ExecutorWorld, TrainRequest, train_all
from skyduel.distributed.artifacts import pack_folder, pack_members, unpack_folder
from skyduel.egta.executor import LocalExecutor
from skyduel.errors import ConfigError
from skyduel.policy import Role
from skyduel.runner import Member, make_world, start_run
from tests.distributed.conftest import handcrafted_pairs, tiny_toy_config


@pytest.mark.parametrize("chunk_size", [1, 5, 100])
def test_chunked_evaluation_equals_one_call(tmp_path, chunk_size: int) -> None:
    config = tiny_toy_config()
    pairs = handcrafted_pairs()
    expected = make_world(config, tmp_path).evaluate(pairs, 200, "training", 1234)
    world = ExecutorWorld(config, tmp_path, LocalExecutor(), chunk_size=chunk_size)
    assert len(world.evaluation_jobs(pairs, 200, "training", 1234)) == -(-len(pairs) // chunk_size)
    pd.testing.assert_frame_equal(world.evaluate(pairs, 200, "training", 1234), expected)


def test_run_through_executor_backend_equals_local_run(tmp_path) -> None:
    config = tiny_toy_config(generations=2)
    local = start_run(config, tmp_path / "local", report=False)
    world = ExecutorWorld(config, tmp_path / "jobs" / "members", LocalExecutor(), chunk_size=2)
    jobs = start_run(config, tmp_path / "jobs", report=False, world=world)
    pd.testing.assert_frame_equal(local.outcomes.frame, jobs.outcomes.frame)
    pd.testing.assert_frame_equal(local.mixtures.frame, jobs.mixtures.frame)
    for role in ("pursuer", "evader"):
        for folder in sorted((local.root / "members" / role).iterdir()):
            assert pack_folder(folder) == pack_folder(jobs.root / "members" / role / folder.name)


def test_shared_filesystem_mode_reads_members_in_place(tmp_path) -> None:
    config = tiny_toy_config(generations=1)
    directory = start_run(config, tmp_path / "run", report=False)
    members = directory.root / "members"
    pairs = [(Member(Role.PURSUER, "P-gen01", "learned", 1), Member.handcrafted(Role.EVADER, "apf"))]
    shipped = ExecutorWorld(config, members, chunk_size=1).evaluate(pairs, 50, "evaluation", 7)
    shared = ExecutorWorld(config, members, chunk_size=1, shared_filesystem=True)
    assert shared.evaluation_jobs(pairs, 50, "evaluation", 7)[0].members == {}
    pd.testing.assert_frame_equal(shared.evaluate(pairs, 50, "evaluation", 7), shipped)


def test_train_all_trains_both_roles_like_sequential_calls(tmp_path) -> None:
    config = tiny_toy_config()
    opponents = {Role.PURSUER: (Member.handcrafted(Role.EVADER, "apf"),
                                Member.handcrafted(Role.EVADER, "circle")),
                 Role.EVADER: (Member.handcrafted(Role.PURSUER, "frpn"),)}
    def requests(root):
        return [TrainRequest(role, opponents[role], np.full(len(opponents[role]), 1 / len(opponents[role])),
                             100_000, None, 11 + index, root / role.value)
                for index, role in enumerate((Role.PURSUER, Role.EVADER))]
    sequential = train_all(make_world(config, tmp_path), requests(tmp_path / "a"))
    parallel = train_all(ExecutorWorld(config, tmp_path), requests(tmp_path / "b"))
    for left, right in zip(sequential, parallel, strict=True):
        pd.testing.assert_frame_equal(left, right)
    for role in ("pursuer", "evader"):
        first = json.loads((tmp_path / "a" / role / "policy.json").read_text())
        assert first == json.loads((tmp_path / "b" / role / "policy.json").read_text())


def test_artifacts_round_trip_and_refuse_escaping_paths(tmp_path) -> None:
    source = tmp_path / "source"
    (source / "sub").mkdir(parents=True)
    (source / "a.bin").write_bytes(b"\x00\x01")
    (source / "sub" / "b.txt").write_text("hello")
    packed = pack_folder(source)
    assert packed == {"a.bin": b"\x00\x01", "sub/b.txt": b"hello"}
    unpack_folder(packed, tmp_path / "copy")
    assert pack_folder(tmp_path / "copy") == packed
    with pytest.raises(ValueError, match="leaves"):
        unpack_folder({"../evil": b"x"}, tmp_path / "copy")
    with pytest.raises(FileNotFoundError, match="P-gen05"):
        pack_members([Member(Role.PURSUER, "P-gen05", "learned", 5)], tmp_path)
    assert pack_members([Member.handcrafted(Role.PURSUER, "frpn")], tmp_path) == {}


def test_bad_chunk_size_is_a_config_error(tmp_path) -> None:
    with pytest.raises(ConfigError, match="chunk_size"):
        ExecutorWorld(tiny_toy_config(), tmp_path, chunk_size=0)


def test_process_world_is_local_for_one_worker_and_closes_its_pool_for_more(tmp_path, monkeypatch) -> None:
    from skyduel.distributed.executor_world import process_world
    from skyduel.egta.executor import ProcessExecutor

    config = tiny_toy_config()
    with process_world(config, tmp_path / "members", 1) as world:
        assert not isinstance(world, ExecutorWorld)
    closed = []
    monkeypatch.setattr(ProcessExecutor, "close", lambda self: closed.append(self.max_workers))
    with process_world(config, tmp_path / "members", 2) as world:
        assert isinstance(world, ExecutorWorld) and world.shared_filesystem
        assert world.executor.max_workers == 2
    assert closed == [2]
    for workers in (0, True, 1.5):
        with pytest.raises(ConfigError, match="workers"), process_world(config, tmp_path, workers):
            pass
