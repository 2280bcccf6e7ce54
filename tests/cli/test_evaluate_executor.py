"""``skyduel evaluate --executor process|ray``: each batch is one matchup block and one job; the report equals
the local one."""

from __future__ import annotations

import json

import pytest

from skyduel.cli import main
from skyduel.egta.executor import LocalExecutor, ProcessExecutor
from skyduel.game import Matchup, play_matchup
from skyduel.game.matchups import _play_block
from skyduel.oracles import make_policy

ARGV = ["evaluate", "--pursuer", "frpn", "--evader", "apf", "--episodes", "20", "--batch-size", "8",
        "--seed", "5", "--condition", "training", "--json"]


class RecordingExecutor(LocalExecutor):
    """A local executor that remembers the jobs it ran."""

    def __init__(self) -> None:
        self.jobs: list = []

    def map(self, fn, jobs):  # type: ignore[no-untyped-def]
        self.jobs.extend(jobs)
        return super().map(fn, jobs)


def _evaluate(capsys: pytest.CaptureFixture[str], *extra: str) -> dict:
    assert main([*ARGV, *extra]) == 0
    return json.loads(capsys.readouterr().out)


def test_batches_are_matchup_blocks_with_first_episode_offsets() -> None:
    executor = RecordingExecutor()
    result = play_matchup(make_policy("frpn", 8, None, 0), make_policy("circle", 8, None, 1), 20, seed=3,
                          condition="training", batch_size=8, executor=executor)
    assert [job.matchup for job in executor.jobs] == [Matchup("frpn", "circle", 8, 0),
                                                      Matchup("frpn", "circle", 8, 8),
                                                      Matchup("frpn", "circle", 4, 16)]
    assert {job.seed for job in executor.jobs} == {3}
    assert sum(result.counts.values()) == 20
    last = _play_block(executor.jobs[-1])  # a block replayed alone gives the same games
    again = _play_block(executor.jobs[-1])
    assert last.outcome.tolist() == again.outcome.tolist() and last.outcome.size == 4


def test_process_executor_gives_the_local_json(capsys: pytest.CaptureFixture[str]) -> None:
    local = _evaluate(capsys)
    assert sum(local["counts"].values()) == 20
    assert _evaluate(capsys, "--executor", "process", "--workers", "2") == local


def test_play_matchup_on_a_pool_equals_local() -> None:
    def players():
        return make_policy("pure_pursuit", 6, None, 2), make_policy("trajectories", 6, None, 3)

    local = play_matchup(*players(), 14, seed=9, condition="training", batch_size=6)
    pool = ProcessExecutor(max_workers=2)
    try:
        remote = play_matchup(*players(), 14, seed=9, condition="training", batch_size=6, executor=pool)
    finally:
        pool.close()
    assert repr(remote.to_dict()) == repr(local.to_dict())  # repr: NaN statistics compare equal


def test_ray_address_without_ray_executor_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*ARGV, "--executor", "process", "--ray-address", "auto"]) == 2
    assert "--ray-address needs --executor ray" in capsys.readouterr().err


@pytest.mark.ray
def test_ray_executor_gives_the_local_json(ray_instance, capsys: pytest.CaptureFixture[str]) -> None:
    local = _evaluate(capsys)
    assert _evaluate(capsys, "--executor", "ray") == local
    assert ray_instance.is_initialized()  # the verb joined the running instance and left it running
