"""Matchups of the quadrotor game: its setup for the matchup-play engine, its player, and one-pair summaries.

``pursuit_evasion_setup`` returns the ``(env_factory, initial_conditions)`` pair of ``PursuitEvasionEnv``
under a condition: "training" draws each block's randomized spawns and then its Table I multipliers from
the block's generator; "evaluation" draws the paper's fixed spawn within 0.1 m, nominal parameters.
``pursuit_evasion_player`` wraps it as the ``MatchupPlayer`` that egta's ``evaluate_missing``, the runner
and the scorecard call; ``play_matchup`` plays one pursuer against one evader in blocks of ``batch_size``
games (block ``b`` is ``Matchup(pursuer, evader, size, first_episode=b * batch_size)``), optionally as jobs
of an executor, and summarizes the counts (``MatchupResult``). A matchup played in one block gives the
same counts through every door; ``given_states`` starts games from given states (the hardware reference).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from skyduel.dynamics import QuadrotorParams, QuadrotorState
from skyduel.dynamics.randomization import ParameterMultipliers, Randomization
from skyduel.errors import ConfigError
from skyduel.game.config import GameConfig
from skyduel.game.env import PursuitEvasionEnv
from skyduel.game.outcome import OUTCOME_NAMES, WINNING_OUTCOMES
from skyduel.game.play import FirstEpisodes, InitialConditions, MatchupPlayer, play_first_episodes
from skyduel.game.spawn import Condition, sample_spawn
from skyduel.matchup import Matchup
from skyduel.policy import Policy, Role

__all__ = ["MatchupResult", "given_states", "play_matchup", "pursuit_evasion_player", "pursuit_evasion_setup"]

_ROLES = ("pursuer", "evader")


class _PursuitEvasionInitialConditions:
    """Spawns (``sample_spawn``) and, under training conditions, Table I multipliers per matchup block."""

    def __init__(self, config: GameConfig | None, condition: Condition | str) -> None:
        self.config = config if config is not None else GameConfig()
        self.condition = Condition.parse(condition)
        self.randomize = self.condition is Condition.TRAINING and self.config.domain_randomization

    def __call__(self, blocks: Sequence[tuple[int, np.random.Generator]]) -> dict[str, Any]:
        """Draw every block's spawns, then its multipliers, from the block's own generator."""
        hover = QuadrotorParams.crazyflie_brushless().hover_rotor_speed
        states: dict[str, list[Any]] = {role: [] for role in _ROLES}
        multipliers: dict[str, list[Any]] = {role: [] for role in _ROLES}
        for count, rng in blocks:
            spawn = sample_spawn(count, self.config, rng, self.condition, rotor_speed=hover)
            if self.randomize:
                drawn = Randomization.paper().sample(2 * count, rng)
                # Rotors start at each drone's own hover speed: omega ~ sqrt(m / k_eta).
                speed = (hover * np.sqrt(drawn.mass / drawn.k_eta)).astype(np.float32)[:, None]
                for offset, role in ((0, "pursuer"), (count, "evader")):
                    spawn[role].rotor[:] = speed[offset:offset + count]
                    multipliers[role].append(drawn[np.arange(offset, offset + count)])
            for role in _ROLES:
                states[role].append(spawn[role])
        joint = {role: QuadrotorState.concatenate(states[role]) for role in _ROLES}
        options: dict[str, Any] = {"states": joint}
        if self.randomize:
            options["multipliers"] = {role: ParameterMultipliers.concatenate(multipliers[role])
                                      for role in _ROLES}
        return options


@dataclasses.dataclass(frozen=True)
class _GameFactory:
    """Picklable ``num_envs -> PursuitEvasionEnv`` factory."""

    config: GameConfig
    condition: str
    backend: str = "numpy"
    device: str = "cpu"

    def __call__(self, num_envs: int) -> PursuitEvasionEnv:
        return PursuitEvasionEnv(num_envs, self.config, seed=0, backend=self.backend, device=self.device,
                                 condition=self.condition)


def pursuit_evasion_setup(config: GameConfig | None = None, condition: Condition | str = "training", *,
                          backend: str = "numpy", device: str = "cpu"
                          ) -> tuple[Callable[[int], PursuitEvasionEnv], InitialConditions]:
    """Return ``(env_factory, initial_conditions)`` of the quadrotor game under ``condition``.

    "training": randomized spawns and Table I domain randomization; "evaluation": the paper's fixed spawn
    within 0.1 m, nominal parameters (pass deterministic policies for the paper's evaluation protocol).
    """
    initial = _PursuitEvasionInitialConditions(config, condition)
    return _GameFactory(initial.config, str(initial.condition.value), backend, device), initial


def pursuit_evasion_player(config: GameConfig | None = None, condition: Condition | str = "training", *,
                           backend: str = "numpy", device: str = "cpu") -> MatchupPlayer:
    """Return the ``MatchupPlayer`` of the quadrotor game under ``condition`` (``pursuit_evasion_setup``)."""
    return MatchupPlayer(*pursuit_evasion_setup(config, condition, backend=backend, device=device))


@dataclasses.dataclass(frozen=True)
class _GivenStates:
    """Initial conditions that put the games at given joint states (no draws from the block generators)."""

    states: Mapping[str, QuadrotorState]

    def __call__(self, blocks: Sequence[tuple[int, np.random.Generator]]) -> dict[str, Any]:
        return {"states": {role: self.states[role] for role in _ROLES}}


def given_states(states: Mapping[str, QuadrotorState]) -> InitialConditions:
    """Return initial conditions that start every game at ``states`` (``{"pursuer": ..., "evader": ...}``)."""
    missing = sorted(set(_ROLES) - set(states))
    if missing:
        raise ConfigError(f"start states lack the roles {missing}")
    return _GivenStates(dict(states))


@dataclasses.dataclass
class MatchupResult:
    """Outcome counts, win rates and mean episode statistics of one matchup."""

    pursuer: str
    evader: str
    episodes: int
    counts: dict[str, int]
    statistics: dict[str, float]  # mean over the episodes where the statistic is defined (finite)

    def win_rate(self, role: Role | str) -> float:
        """Return the share of episodes ``role`` won (the paper's win rule, ``skyduel.game.outcome``)."""
        won = sum(self.counts[OUTCOME_NAMES[int(code)]] for code in WINNING_OUTCOMES[Role(role)])
        return won / max(self.episodes, 1)

    @property
    def pursuer_win_rate(self) -> float:
        """Capture or evader out of bounds, over all episodes (the paper's definition)."""
        return self.win_rate(Role.PURSUER)

    @property
    def evader_win_rate(self) -> float:
        """Escape or pursuer out of bounds, over all episodes."""
        return self.win_rate(Role.EVADER)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        return {"pursuer": self.pursuer, "evader": self.evader, "episodes": self.episodes,
                "counts": dict(self.counts), "pursuer_win_rate": self.pursuer_win_rate,
                "evader_win_rate": self.evader_win_rate, "statistics": dict(self.statistics)}


@dataclasses.dataclass(frozen=True)
class _BlockJob:
    """One block of ``play_matchup``: picklable for process and Ray executors."""

    player: MatchupPlayer
    policies: Mapping[str, Policy]
    matchup: Matchup
    seed: int


def _play_block(job: _BlockJob) -> FirstEpisodes:
    """Play one block (module-level so process executors can pickle it)."""
    return play_first_episodes(job.player.env_factory, job.policies, [job.matchup], seed=job.seed,
                               initial_conditions=job.player.initial_conditions)


def play_matchup(pursuer: Policy, evader: Policy, episodes: int, seed: int = 0,
                 condition: Condition | str = "evaluation", config: GameConfig | None = None,
                 batch_size: int = 1024, executor: Any | None = None) -> MatchupResult:
    """Play ``episodes`` first episodes of ``pursuer`` vs ``evader`` and return their outcome summary.

    Games run in blocks of at most ``batch_size``, each a job of ``executor`` (anything with
    ``map(fn, jobs)``, e.g. a ``skyduel.egta`` executor; default: one after another in this process).
    Blocks are seeded by ``matchup_rng(seed, block)``, so the counts do not depend on the executor; with
    ``batch_size >= episodes`` they equal those of any other door that plays the matchup in one block.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int | np.integer) or episodes < 1:
        raise ConfigError(f"episodes must be at least 1, got {episodes!r}")
    if batch_size < 1:
        raise ConfigError(f"batch_size must be at least 1, got {batch_size!r}")
    names = (str(pursuer.name), str(evader.name))
    if names[0] == names[1]:
        raise ConfigError(f"the pursuer and the evader are both called {names[0]!r}; names key the seeding")
    player = pursuit_evasion_player(config, condition)
    policies = dict(zip(names, (pursuer, evader), strict=True))
    jobs = [_BlockJob(player, policies, Matchup(*names, min(batch_size, episodes - start), start), seed)
            for start in range(0, episodes, batch_size)]
    parts = list(executor.map(_play_block, jobs) if executor is not None else map(_play_block, jobs))
    outcome = np.concatenate([part.outcome for part in parts])
    counts = {name: int(np.sum(outcome == code)) for code, name in OUTCOME_NAMES.items()}
    statistics = {}
    for key in parts[0].statistics:
        values = np.concatenate([part.statistics[key] for part in parts])
        finite = values[np.isfinite(values)]
        statistics[key] = float(finite.mean()) if finite.size else float("nan")
    return MatchupResult(names[0], names[1], int(episodes), counts, statistics)
