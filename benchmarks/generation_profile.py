"""Where a generation step of the quick default spends its time: one best response per role, timed by part.

Each role's best response of generation 0 (the pursuer ``imitation:frpn`` with its kickstart against the
trajectory and APF evaders, the evader ``ppo`` against FRPN: the quick default's oracles, budgets, game
counts and selection) runs the way ``skyduel run --workers 2`` runs it: through ``QuadrotorWorld.train`` in
its own spawned process, both roles at the same time (``--serial``: one after the other). Timers wrapped
around the oracle's parts give the breakdown, per role:

- ``start-up``: from the parent's spawn to the child's first line (interpreter, imports);
- ``imitation``: DAgger cloning and critic fit of an imitation oracle (before its PPO starts);
- ``rollout`` / ``update``: the trainer's own per-iteration timers, summed; ``kickstart``: the teacher's
  distillation steps inside the update (``KickstartBuffer.distill``), taken out of ``update``;
- ``compile``: the first update's excess over the median update (``torch.compile`` of the PPO loss);
- ``selection``: scoring the checkpoints (``PPOOracle._score`` outside the finalists);
  ``finalists``: the finalists' second scoring (``_recheck_finalists``);
- ``files``: ``train_log.csv`` rewrites, ``policy.pt``, ``policy.onnx`` and the member files;
- ``other``: the rest of the call (env and agent construction, policy loading, bookkeeping).

It prints one table per role (seconds and share of the call) and the learner's frames/s inside the call
against the trainer's own rate. ``--frames`` scales the PPO budget down (the selection's 16 checkpoints and
their games stay, so its share grows); ``--sequential`` turns on sequential checkpoint scoring.

Run: ``OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/generation_profile.py
[--frames 5000000] [--serial] [--sequential] [--config FILE]``; ``--config`` profiles generation 0 of
another run config (e.g. a variant's ``config.toml``) the same way
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import multiprocessing
import os
import statistics
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

PARTS = ("start-up", "imitation", "rollout", "update", "kickstart", "compile", "selection", "finalists",
         "files", "other")


class Timers:
    """Seconds per name from wrapped functions and methods (a call inside a call of the same name counts
    once, the outermost), with each outermost call's duration."""

    def __init__(self) -> None:
        """No time yet."""
        self.calls: dict[str, list[float]] = {}
        self._depth: dict[str, int] = {}

    def total(self, name: str) -> float:
        """Seconds spent under ``name``."""
        return float(sum(self.calls.get(name, ())))

    def wrap(self, owner: Any, attribute: str, name: str) -> Callable[[], None]:
        """Time every call of ``owner.attribute`` (a function of a module or class) under ``name``; return
        the undo. A class's method is wrapped where it is defined (a base class or mixin of ``owner``)."""
        if isinstance(owner, type):
            owner = next(klass for klass in owner.__mro__ if attribute in klass.__dict__)
        raw = owner.__dict__[attribute]
        original = getattr(owner, attribute)
        timers = self

        def timed(*args: Any, **kwargs: Any) -> Any:
            timers._depth[name] = timers._depth.get(name, 0) + 1
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                timers._depth[name] -= 1
                if timers._depth[name] == 0:
                    timers.calls.setdefault(name, []).append(time.perf_counter() - start)

        setattr(owner, attribute, timed)
        return lambda: setattr(owner, attribute, raw)

    @contextlib.contextmanager
    def installed(self) -> Iterator[None]:
        """Wrap the oracle's parts for the duration."""
        import skyduel.oracles.ppo.oracle as oracle_module
        import skyduel.runner.quadrotor as world_module
        from skyduel.oracles.ppo.kickstart import KickstartBuffer
        from skyduel.oracles.ppo.oracle import PPOOracle
        from skyduel.oracles.ppo.trainer import Trainer

        undo = [self.wrap(PPOOracle, "train", "ppo"), self.wrap(PPOOracle, "_score_many", "scoring"),
                self.wrap(PPOOracle, "_play_rounds", "scoring"),
                self.wrap(PPOOracle, "_recheck_finalists", "finalists"),
                self.wrap(KickstartBuffer, "distill", "distill"),
                self.wrap(KickstartBuffer, "record", "teacher"), self.wrap(Trainer, "write_csv", "files"),
                self.wrap(oracle_module, "atomic_write_with", "files"),
                self.wrap(oracle_module, "export_onnx", "files"),
                self.wrap(world_module, "save_member_policy", "member files")]
        try:
            yield
        finally:
            for step in reversed(undo):
                step()


def quick_config(frames: int | None, sequential: bool, path: str | None = None) -> Any:
    """The quick default (or the run config at ``path``), with the PPO budget of generation 0 replaced by
    ``frames`` if given."""
    from skyduel.runner import load_run_config, quick_default

    config = quick_default() if path is None else load_run_config(path)
    if sequential:
        config = config.with_changes(ppo=dataclasses.replace(config.ppo, selection_sequential=True))
    if frames is not None:
        config = config.with_changes(pretrain=dataclasses.replace(config.pretrain, frames=int(frames)))
    return config


def breakdown(log: Any, timers: Timers, whole: float, started: float) -> dict[str, float]:
    """Seconds per part of one best-response call (``PARTS``) from its training log and the timers."""
    rollouts = [float(value) for value in log.get("time/rollout_s", [])]
    distill = timers.calls.get("distill", [])
    # The trainer's update time includes the kickstart's distillation of the same iteration.
    updates = [float(value) - (distill[index] if index < len(distill) else 0.0)
               for index, value in enumerate(log.get("time/update_s", []))]
    compile_s = max(updates[0] - statistics.median(updates[1:]), 0.0) if len(updates) > 1 else 0.0
    teacher = timers.total("teacher")
    member_files = timers.total("member files")
    parts = {"start-up": started, "imitation": whole - timers.total("ppo") - member_files,
             "rollout": sum(rollouts) - teacher, "update": sum(updates) - compile_s,
             "kickstart": sum(distill) + teacher, "compile": compile_s,
             # the finalists' rescoring calls _score too: counted under finalists, not twice
             "selection": timers.total("scoring") - timers.total("finalists"),
             "finalists": timers.total("finalists"), "files": timers.total("files") + member_files}
    parts["other"] = whole - sum(value for name, value in parts.items() if name != "start-up")
    return parts


def profile_role(role: str, config: Any, spawned_at: float, results: Any) -> None:
    """Child process: train ``role``'s generation-0 best response as the run does; put its breakdown."""
    started = time.time() - spawned_at
    import torch

    from skyduel.policy import Role
    from skyduel.runner.members import Member, handcrafted_role
    from skyduel.runner.quadrotor import QuadrotorWorld

    torch.set_num_threads(1)
    role = Role(role)
    pursuer = role is Role.PURSUER
    names = config.pretrain.pursuer_opponents if pursuer else config.pretrain.evader_opponents
    oracle = config.oracles.of(role.value)
    frames = config.pretrain_frames
    opponents = [Member.handcrafted(handcrafted_role(name), name) for name in names]
    timers = Timers()
    with tempfile.TemporaryDirectory(prefix="skyduel-profile-") as scratch:
        world = QuadrotorWorld(config, Path(scratch) / "members")
        folder = Path(scratch) / "out"
        folder.mkdir()
        with timers.installed():
            start = time.perf_counter()
            mixture = [1.0 / len(opponents)] * len(opponents)
            log = world.train(role, opponents, mixture, frames, None, 0, folder, oracle=oracle)
            whole = time.perf_counter() - start
    trained = float(log["frames"].iloc[-1]) if len(log) else 0.0
    learner = sum(float(value) for value in log.get("time/rollout_s", [])) + \
        sum(float(value) for value in log.get("time/update_s", []))
    results.put({"role": role.value, "oracle": oracle, "whole": whole, "frames": trained,
                 "learner_seconds": learner, "parts": breakdown(log, timers, whole, started)})


def lone_role(role: str, config: Any, spawned_at: float, results: Any) -> None:
    """Child process: ``skyduel train``'s path for the same role, shapes, opponents and frames (no
    selection, no kickstart); put its frames/s over the call and in rollouts and updates."""
    started = time.time() - spawned_at
    import torch

    from skyduel.oracles import make_policy
    from skyduel.oracles.ppo import PPOOracle
    from skyduel.policy import Role

    torch.set_num_threads(1)
    role = Role(role)
    ppo = dataclasses.replace(config.ppo, num_envs=config.oracles.num_envs(role.value, config.ppo.num_envs))
    names = config.pretrain.pursuer_opponents if role is Role.PURSUER else config.pretrain.evader_opponents
    opponents = [make_policy(name, ppo.num_envs, config.game, 1000 * (index + 1))
                 for index, name in enumerate(names)]
    oracle = PPOOracle(ppo, config.game, progress=False)
    with tempfile.TemporaryDirectory(prefix="skyduel-lone-") as scratch:
        start = time.perf_counter()
        oracle.train(role, opponents, [1.0 / len(opponents)] * len(opponents),
                     frames=config.pretrain_frames, seed=0, log_dir=scratch, name="lone")
        whole = time.perf_counter() - start
    history = oracle.last_trainer.history
    learner = sum(row["time/rollout_s"] + row["time/update_s"] for row in history)
    results.put({"role": role.value, "oracle": "lone", "whole": whole, "started": started,
                 "frames": float(oracle.last_trainer.frames), "learner_seconds": learner})


def run_children(target: Callable[..., None], roles: list[str], config: Any) -> list[dict[str, Any]]:
    """Run ``target(role, config, spawn time, queue)`` for the roles in parallel spawned processes."""
    context = multiprocessing.get_context("spawn")
    results = context.Queue()
    processes = [context.Process(target=target, args=(role, config, time.time(), results)) for role in roles]
    for process in processes:
        process.start()
    outputs = [results.get() for _ in processes]
    for process in processes:
        process.join()
    return outputs


def report(result: dict[str, Any]) -> None:
    """Print one role's breakdown table."""
    whole = result["whole"] + result["parts"]["start-up"]
    print(f"{result['role']} ({result['oracle']}): {result['frames']:,.0f} PPO frames; "
          f"{result['frames'] / result['whole']:,.0f} frames/s over the call, "
          f"{result['frames'] / max(result['learner_seconds'], 1e-9):,.0f} frames/s in rollouts and updates")
    for name in PARTS:
        seconds = result["parts"][name]
        print(f"  {name:>10}: {seconds:8.1f} s  {seconds / whole:6.1%}")


def main() -> None:
    """Profile both roles' generation-0 best responses (in parallel unless ``--serial``)."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=None, help="PPO frames per role (default: the quick "
                        "default's generation 0)")
    parser.add_argument("--serial", action="store_true", help="one role after the other")
    parser.add_argument("--sequential", action="store_true", help="sequential checkpoint scoring")
    parser.add_argument("--roles", default="pursuer,evader", help="comma-separated roles to profile")
    parser.add_argument("--config", help="a run config TOML to profile instead of the quick default")
    args = parser.parse_args()
    from machine import machine_description  # benchmarks/machine.py, beside this script

    print(f"machine: {machine_description()} (wall times on a loaded machine are lower bounds)")
    config = quick_config(args.frames, args.sequential, args.config)
    roles = [role.strip() for role in args.roles.split(",") if role.strip()]
    outputs = []
    for batch in [[role] for role in roles] if args.serial else [roles]:
        outputs += run_children(profile_role, batch, config)
    for result in sorted(outputs, key=lambda item: item["role"]):
        report(result)


if __name__ == "__main__":
    main()
