"""On a local Ray instance (2 CPUs): the same tables as local execution; retries without double counts."""

from __future__ import annotations

import os

import pandas as pd
import pytest

ray = pytest.importorskip("ray")

from skyduel.distributed import ExecutorWorld, RayExecutor, TrainRequest, train_all  # noqa: E402
from skyduel.distributed.artifacts import pack_folder  # noqa: E402
from skyduel.distributed.executor_world import evaluate_job  # noqa: E402
from skyduel.distributed.sweep import load_sweep  # noqa: E402
from skyduel.distributed.sweep_runner import run_sweep  # noqa: E402
from skyduel.distributed.testing import KillOnFirstAttempt  # noqa: E402
from skyduel.egta import EmpiricalGame  # noqa: E402
from skyduel.egta.evaluation import evaluate_missing  # noqa: E402
from skyduel.game import PURSUIT_EVASION, MatchupPlayer  # noqa: E402
from skyduel.policy import Role  # noqa: E402
from skyduel.runner import Member, RunDirectory, make_world, start_run  # noqa: E402
from tests.distributed.conftest import (  # noqa: E402
    EXAMPLE_SWEEP,
    as_empirical_game,
    handcrafted_pairs,
    tiny_toy_config,
)

pytestmark = pytest.mark.ray


def _sorted(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.sort_values(["pursuer", "evader"]).reset_index(drop=True)


def test_evaluation_through_ray_equals_the_local_table(ray_instance, tmp_path) -> None:
    config = tiny_toy_config()
    pairs = handcrafted_pairs()
    local = make_world(config, tmp_path).evaluate(pairs, 300, "training", 99)
    executor = RayExecutor()
    assert not executor._owns_ray  # joined the fixture's instance
    world = ExecutorWorld(config, tmp_path, executor, chunk_size=5)
    through_ray = world.evaluate(pairs, 300, "training", 99)
    pd.testing.assert_frame_equal(through_ray, local)


def test_egta_engine_through_ray_equals_the_local_table(ray_instance) -> None:
    from tests.egta.fake_env import FakePolicy, fake_env_factory, fake_initial_conditions

    policies = {**{f"P{k}": FakePolicy(f"P{k}", "pursuer", s) for k, s in enumerate((-0.3, 0.0, 0.3))},
                **{f"E{k}": FakePolicy(f"E{k}", "evader", s) for k, s in enumerate((-0.2, 0.2))}}
    games = []
    for executor in (None, RayExecutor()):
        game = EmpiricalGame(scheme=PURSUIT_EVASION)
        for name, policy in policies.items():
            game.add_member(name=name, role=policy.role, kind="handcrafted")
        play = MatchupPlayer(fake_env_factory, fake_initial_conditions)
        evaluate_missing(game, play, policies, episodes=40, seed=5, max_games=80, executor=executor)
        games.append(game)
    pd.testing.assert_frame_equal(_sorted(games[0].entries()), _sorted(games[1].entries()))


def test_two_generation_run_through_ray_equals_the_local_run(ray_instance, tmp_path) -> None:
    config = tiny_toy_config(generations=2)
    local = start_run(config, tmp_path / "local", report=False)
    world = ExecutorWorld(config, tmp_path / "ray" / "members", RayExecutor(), chunk_size=3)
    remote = start_run(config, tmp_path / "ray", report=False, world=world)
    local, remote = RunDirectory.open(local.root), RunDirectory.open(remote.root)
    pd.testing.assert_frame_equal(local.outcomes.frame, remote.outcomes.frame)
    pd.testing.assert_frame_equal(local.mixtures.frame, remote.mixtures.frame)
    assert local.progress.completed == remote.progress.completed
    for role in ("pursuer", "evader"):
        names = sorted(path.name for path in (local.root / "members" / role).iterdir())
        assert names == sorted(path.name for path in (remote.root / "members" / role).iterdir())
        for name in names:
            assert pack_folder(local.root / "members" / role / name) == \
                pack_folder(remote.root / "members" / role / name)


def test_killed_worker_is_retried_and_nothing_is_counted_twice(ray_instance, tmp_path) -> None:
    config = tiny_toy_config()
    pairs = handcrafted_pairs()
    world = ExecutorWorld(config, tmp_path, chunk_size=4)
    jobs = world.evaluation_jobs(pairs, 250, "training", 3)
    marker = tmp_path / "killed-once"
    executor = RayExecutor(max_retries=2)
    frames = executor.map(KillOnFirstAttempt(evaluate_job, str(marker)), jobs)
    killed_pid = int(marker.read_text())
    assert killed_pid != os.getpid()  # a worker process died after evaluating its chunk
    merged = as_empirical_game(pd.concat(frames, ignore_index=True))
    expected = as_empirical_game(make_world(config, tmp_path).evaluate(pairs, 250, "training", 3))
    pd.testing.assert_frame_equal(_sorted(merged.entries()), _sorted(expected.entries()))
    assert (merged.episode_counts().to_numpy() == 250).all()  # no chunk recorded twice
    # Without retries the same death is an error, so it was the retry that completed the table.
    with pytest.raises(ray.exceptions.RayError):
        RayExecutor(max_retries=0).map(KillOnFirstAttempt(evaluate_job, str(tmp_path / "again")), jobs[:1])


def test_both_roles_train_as_parallel_ray_tasks(ray_instance, tmp_path) -> None:
    config = tiny_toy_config()
    opponents = {Role.PURSUER: (Member.handcrafted(Role.EVADER, "apf"),),
                 Role.EVADER: (Member.handcrafted(Role.PURSUER, "frpn"),
                               Member.handcrafted(Role.PURSUER, "mpc_pursuer"))}

    def requests(root):
        return [TrainRequest(role, opponents[role], [1 / len(opponents[role])] * len(opponents[role]),
                             150_000, None, 21, root / role.value) for role in (Role.PURSUER, Role.EVADER)]

    local = train_all(make_world(config, tmp_path), requests(tmp_path / "local"))
    executor = RayExecutor().options(num_cpus=1)
    remote = train_all(ExecutorWorld(config, tmp_path, executor), requests(tmp_path / "ray"))
    for left, right in zip(local, remote, strict=True):
        pd.testing.assert_frame_equal(left, right)
    for role in ("pursuer", "evader"):
        assert pack_folder(tmp_path / "local" / role) == pack_folder(tmp_path / "ray" / role)


def test_sweep_runs_concurrently_on_ray_with_progress(ray_instance, tmp_path) -> None:
    sweep = load_sweep(EXAMPLE_SWEEP, tmp_path / "ray")
    names = [sweep.points[0].name, sweep.points[-1].name]
    lines: list[str] = []
    results = run_sweep(sweep, RayExecutor(), only=names, echo=lines.append, poll_seconds=0.5)
    assert [result["status"] for result in results] == ["finished", "finished"]
    assert any(names[0] in line and "14/14" in line for line in lines)
    local = load_sweep(EXAMPLE_SWEEP, tmp_path / "local")
    run_sweep(local, only=names, echo=lambda line: None)
    for name in names:
        pd.testing.assert_frame_equal(RunDirectory.open(tmp_path / "ray" / name).outcomes.frame,
                                      RunDirectory.open(tmp_path / "local" / name).outcomes.frame)


def test_quadrotor_evaluation_through_ray_equals_the_local_table(ray_instance) -> None:
    from skyduel import oracles
    from skyduel.game import pursuit_evasion_player

    play = pursuit_evasion_player(condition="training")
    games = []
    for executor in (None, RayExecutor()):
        policies = {name: oracles.make_policy(name) for name in ("frpn", "pure_pursuit", "hover", "apf")}
        game = EmpiricalGame(scheme=PURSUIT_EVASION)
        for name, policy in policies.items():
            game.add_member(name=name, role=str(policy.role), kind="handcrafted")
        evaluate_missing(game, play, policies, episodes=3, seed=8, max_games=6, executor=executor)
        games.append(game)
    pd.testing.assert_frame_equal(_sorted(games[0].entries()), _sorted(games[1].entries()))
    assert (games[1].episode_counts().to_numpy() == 3).all()


def _double_in_place(array):
    array *= 2  # needs a writable job, as with a process pool
    return array


def test_jobs_and_results_are_writable_and_in_order_with_progress(ray_instance) -> None:
    import numpy as np

    seen: list[tuple[int, int]] = []
    executor = RayExecutor(progress=lambda done, total: seen.append((done, total)))
    results = executor.map(_double_in_place, [np.full(3, k, dtype=np.float32) for k in range(5)])
    assert [float(result[0]) for result in results] == [0.0, 2.0, 4.0, 6.0, 8.0]
    assert all(result.flags.writeable for result in results)
    assert seen[-1] == (5, 5) and [done for done, _ in seen] == sorted(done for done, _ in seen)
    assert executor.map(_double_in_place, []) == []
    with pytest.raises(ValueError, match="num_gpus"):
        executor.options(num_gpus=-1)


def test_quadrotor_backend_chunks_through_ray_equal_the_local_backend(ray_instance, tmp_path) -> None:
    from skyduel.runner import EvaluationConfig, quick_default

    config = quick_default().with_changes(evaluation=EvaluationConfig(num_envs=64, trajectory_plots=0))
    pairs = [(Member.handcrafted(Role.PURSUER, p), Member.handcrafted(Role.EVADER, e))
             for p in ("frpn", "pure_pursuit") for e in ("hover", "apf")]
    local = make_world(config, tmp_path).evaluate(pairs, 3, "training", 17)
    remote = ExecutorWorld(config, tmp_path, RayExecutor(), chunk_size=1).evaluate(pairs, 3, "training", 17)
    pd.testing.assert_frame_equal(remote, local)
    assert (local["episodes"] == 3).all()
