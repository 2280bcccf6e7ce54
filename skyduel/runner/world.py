"""The seam between the generation loop and the world it trains in: train, evaluate, roll out.

The loop only handles ``Member`` records and folders; a ``World`` turns them into policies, trains
best responses into a member folder, and evaluates matchups into outcome counts. ``toy`` is a fast
analytic stand-in used by tests; ``quadrotor`` wires the paper's game, PPO and handcrafted oracles.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pandas as pd

from skyduel.egta.oracle import BestResponseRequest, step_seed  # step_seed: re-exported
from skyduel.errors import ConfigError
from skyduel.plugins import load_plugins
from skyduel.policy import Role
from skyduel.runner.config import RunConfig
from skyduel.runner.members import Member

__all__ = ["BatchWorld", "Rollout", "TrainRequest", "World", "make_world", "step_seed", "train_all",
           "train_one"]

Rollout = dict[str, Any]
"""One engagement for plots: ``pursuer`` (T,3), ``evader`` (T,3) positions, ``outcome`` int, labels."""


class World(Protocol):
    """What the generation loop needs from the environment, the oracle and the evaluation engine."""

    def train(self, role: Role, opponents: Sequence[Member], probabilities: np.ndarray, frames: int,
              warm_start: Member | None, seed: int, folder: Path, oracle: str = "ppo") -> pd.DataFrame:
        """Train a best response of ``role`` against the mixture with ``oracle`` (``ppo``, or
        ``imitation:<teacher>`` then PPO); write its checkpoint files into ``folder`` and return the
        training log (one row per iteration, a ``frames`` column first)."""
        ...

    def evaluate(self, pairs: Sequence[tuple[Member, Member]], episodes: int, condition: str,
                 seed: int) -> pd.DataFrame:
        """Return outcome counts (``OUTCOME_COLUMNS``) of each (pursuer, evader) pair under ``condition``
        (``training``: randomized spawn and dynamics; ``evaluation``: paper's spawn, nominal dynamics,
        deterministic actors), with the seed of each matchup derived from ``seed`` and the pair names."""
        ...

    def rollouts(self, pursuer: Member, evader: Member, count: int, seed: int) -> list[Rollout]:
        """Return ``count`` evaluation-condition engagements of the pair for top-view plots."""
        ...


@runtime_checkable
class BatchWorld(World, Protocol):
    """A ``World`` that trains several independent requests at once (worker processes, Ray)."""

    def train_many(self, requests: Sequence[TrainRequest]) -> list[pd.DataFrame]:
        """Train every request (each into its folder); return their logs in order."""
        ...


TrainRequest = BestResponseRequest
"""The world's request is the loop's: ``BestResponseRequest`` (``oracle`` names the registered oracle; its
``probabilities`` and ``frames`` are ``mixture`` and ``budget``)."""


def train_one(world: World, request: BestResponseRequest) -> pd.DataFrame:
    """Run one request on ``world.train``; return the training log."""
    if request.budget is None or request.folder is None:
        raise ConfigError(f"{request.role}: a world trains with a frame budget into a folder, got budget "
                          f"{request.budget!r} and folder {request.folder!r}")
    return world.train(Role(request.role), list(request.opponents), request.mixture, int(request.budget),
                       request.warm_start, request.seed, Path(request.folder), oracle=request.oracle or "ppo")


def train_all(world: World, requests: Sequence[TrainRequest]) -> list[pd.DataFrame]:
    """Train independent oracles: in parallel when ``world`` is a ``BatchWorld``, else one by one (each
    progress bar named for the member it trains, e.g. P-gen01)."""
    if isinstance(world, BatchWorld):
        return list(world.train_many(requests))
    from skyduel.progress import progress_label

    logs = []
    for request in requests:
        with progress_label(Path(request.folder).name if request.folder is not None else request.role):
            logs.append(train_one(world, request))
    return logs


def make_world(config: RunConfig, members_root: Path, progress: bool = False) -> World:
    """Return the world named by ``config.world``, resolving learned members under ``members_root``.

    The config's ``plugins`` are imported first: every process that builds a world (the run's, each worker's,
    each Ray worker's) has the user's oracles registered before one is built."""
    load_plugins(config.plugins)
    if config.world == "toy":
        from skyduel.runner.toy import ToyWorld

        return ToyWorld(config, members_root, progress=progress)
    from skyduel.runner.quadrotor import QuadrotorWorld

    return QuadrotorWorld(config, members_root, progress=progress)
