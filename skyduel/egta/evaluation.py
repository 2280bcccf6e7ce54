"""The evaluation engine: fill missing matchups of an ``EmpiricalGame`` in vectorized passes over many games.

Games are assigned to matchups in contiguous blocks; each step makes one batched
``act(obs[rows], index=rows)`` call per policy, never a Python loop per game. Each game plays exactly one
episode (games that finish keep running inside the vectorized environment but are ignored). Every matchup
block draws its spawns, its domain-randomization multipliers and its policies' per-episode randomness
from one ``np.random.Generator`` seeded by ``(seed, pursuer name, evader name, episodes already recorded)``,
so results do not depend on batch layout, chunking or on which other matchups share the pass.

The engine never imports the quadrotor game at module level: it receives an environment factory
(``num_envs -> env`` with the ``PursuitEvasionEnv`` reset/step shape) and an initial-condition sampler.
``pursuit_evasion_setup`` builds both for ``skyduel.game`` (imported lazily).
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from skyduel.egta.empirical_game import STAT_PREFIX, EmpiricalGame
from skyduel.egta.executor import Executor, LocalExecutor
from skyduel.egta.members import PURSUIT_EVASION, EmpiricalGameError

__all__ = [
    "OUTCOME_NAMES",
    "EvaluationJob",
    "InitialConditions",
    "Matchup",
    "PursuitEvasionEvaluator",
    "chunk_matchups",
    "evaluate_matchups",
    "evaluate_missing",
    "matchup_rng",
    "plan_missing",
    "pursuit_evasion_setup",
    "run_evaluation_job",
]

# Outcome codes of ``skyduel.game.Outcome`` (RUNNING = 0) -> outcome column names of the scheme.
OUTCOME_NAMES: dict[int, str] = {1: "capture", 2: "escape", 3: "pursuer_oob", 4: "evader_oob"}
_ROLES = ("pursuer", "evader")
_NOT_STATISTICS = ("index", "outcome")  # keys of info["episode"] that are not summed

InitialConditions = Callable[[Sequence[tuple[int, np.random.Generator]]], Mapping[str, Any]]
"""``[(games in block, block generator), ...] -> env.reset options`` covering all games in block order."""


@dataclasses.dataclass(frozen=True)
class Matchup:
    """``episodes`` more episodes of ``pursuer`` vs ``evader``; ``first_episode`` are already recorded."""

    pursuer: str
    evader: str
    episodes: int
    first_episode: int = 0


def matchup_rng(seed: int, matchup: Matchup) -> np.random.Generator:
    """Return the generator of one matchup block, a pure function of seed, names and ``first_episode``."""
    key = f"{matchup.pursuer}\0{matchup.evader}\0{matchup.first_episode}".encode()
    words = np.frombuffer(hashlib.sha256(key).digest()[:16], dtype=np.uint32).tolist()
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), *words])))


def plan_missing(game: EmpiricalGame, episodes: int, pursuers: Sequence[str] | None = None,
                 evaders: Sequence[str] | None = None) -> list[Matchup]:
    """Return the matchups of ``game`` with fewer than ``episodes`` episodes, topped up to that count."""
    return [Matchup(row, col, needed, game.episodes_of(row, col))
            for row, col, needed in game.missing(episodes, pursuers, evaders)]


def chunk_matchups(matchups: Sequence[Matchup], max_games: int) -> list[list[Matchup]]:
    """Pack whole matchups into chunks of at most ``max_games`` games (a larger matchup gets its own)."""
    if max_games < 1:
        raise EmpiricalGameError(f"max_games must be >= 1, got {max_games}")
    chunks: list[list[Matchup]] = []
    current: list[Matchup] = []
    size = 0
    for matchup in matchups:
        if current and size + matchup.episodes > max_games:
            chunks.append(current)
            current, size = [], 0
        current.append(matchup)
        size += matchup.episodes
    if current:
        chunks.append(current)
    return chunks


def _numpy(array: Any) -> np.ndarray:
    """Return a numpy view/copy of a numpy array or torch tensor."""
    if hasattr(array, "detach"):
        return array.detach().cpu().numpy()
    return np.asarray(array)


def _zeros_like(obs: Any, shape: tuple[int, ...]) -> Any:
    """Return float zeros of ``shape`` on ``obs``'s backend (numpy or torch)."""
    if hasattr(obs, "new_zeros"):
        return obs.new_zeros(shape)
    return np.zeros(shape, dtype=np.asarray(obs).dtype if np.asarray(obs).dtype.kind == "f" else np.float32)


def _rows_for(obs: Any, rows: np.ndarray) -> Any:
    """Return an index for ``obs``'s backend (torch needs a tensor on its device)."""
    if hasattr(obs, "new_zeros"):
        import torch

        return torch.as_tensor(rows, device=obs.device)
    return rows


class _Tally:
    """Per-matchup sums of outcomes and episode statistics, accumulated with bincount."""

    def __init__(self, matchup_of_game: np.ndarray, num_matchups: int) -> None:
        self.matchup_of_game = matchup_of_game
        self.num = num_matchups
        self.outcomes = {name: np.zeros(num_matchups, dtype=np.int64) for name in OUTCOME_NAMES.values()}
        self.stats: dict[str, np.ndarray] = {}

    def add(self, games: np.ndarray, outcome: np.ndarray, episode: Mapping[str, Any]) -> None:
        """Count the first episodes of ``games`` that ended with ``outcome``; sum their statistics."""
        which = self.matchup_of_game[games]
        for code, name in OUTCOME_NAMES.items():
            self.outcomes[name] += np.bincount(which[outcome == code], minlength=self.num)
        index = _numpy(episode.get("index", np.zeros(0, dtype=np.int64))).astype(np.int64)
        if index.size == 0:
            return
        keep = np.isin(index, games)
        rows = self.matchup_of_game[index[keep]]
        for key, values in episode.items():
            if key in _NOT_STATISTICS:
                continue
            data = _numpy(values).astype(np.float64)
            if data.shape != index.shape:
                continue
            total = self.stats.setdefault(key, np.zeros(self.num))
            total += np.bincount(rows, weights=np.nan_to_num(data[keep], nan=0.0), minlength=self.num)


def evaluate_matchups(env_factory: Callable[[int], Any], policies: Mapping[str, Any],
                      matchups: Sequence[Matchup], *, seed: int = 0,
                      initial_conditions: InitialConditions | None = None,
                      max_steps: int = 100_000) -> pd.DataFrame:
    """Play every matchup's episodes in one vectorized pass; return an entries frame (one row each).

    ``policies`` maps member names to policies. Statistics of ``info["episode"]`` are summed per matchup
    (NaN values, such as the closing speed of an episode without capture, count as 0).
    """
    matchups = [m for m in matchups if m.episodes > 0]
    if not matchups:
        return _entries_frame([], None)
    missing = sorted({name for m in matchups for name in (m.pursuer, m.evader)} - set(policies))
    if missing:
        raise EmpiricalGameError(f"no policy given for members {missing}")
    sizes = np.array([m.episodes for m in matchups])
    total = int(sizes.sum())
    matchup_of_game = np.repeat(np.arange(len(matchups)), sizes)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    rngs = [matchup_rng(seed, m) for m in matchups]
    env = env_factory(total)
    if int(getattr(env, "num_envs", total)) != total:
        raise EmpiricalGameError(f"env_factory({total}) built {env.num_envs} games")
    options = None if initial_conditions is None else initial_conditions(list(zip(sizes.tolist(), rngs,
                                                                                  strict=True)))
    obs, _ = env.reset(seed=seed, options=options)
    slots = {role: _slots(matchups, role) for role in _ROLES}
    _reset_policies(policies, matchups, slots, starts, rngs, total)
    tally = _Tally(matchup_of_game, len(matchups))
    _play_first_episodes(env, obs, policies, slots, tally, total, max_steps)
    close = getattr(env, "close", None)
    if close is not None:
        close()
    return _entries_frame(matchups, tally)


def _reset_policies(policies: Mapping[str, Any], matchups: Sequence[Matchup],
                    slots: Mapping[str, Mapping[str, np.ndarray]], starts: np.ndarray,
                    rngs: Sequence[np.random.Generator], total: int) -> None:
    """Size every policy for this pass, then reset each matchup block with the block's generator."""
    for name in dict.fromkeys(name for role in _ROLES for name in slots[role]):
        policies[name].reset(None)  # forget slots of any earlier pass; sized anew by the masks below
    for k, matchup in enumerate(matchups):
        mask = np.zeros(total, dtype=bool)
        mask[starts[k]:starts[k] + matchup.episodes] = True
        for name in (matchup.pursuer, matchup.evader):
            policies[name].reset(mask, rngs[k])


def _play_first_episodes(env: Any, obs: Mapping[str, Any], policies: Mapping[str, Any],
                         slots: Mapping[str, Mapping[str, np.ndarray]], tally: _Tally, total: int,
                         max_steps: int) -> None:
    """Step every game until each has finished its first episode; one act call per policy per step."""
    active = np.ones(total, dtype=bool)
    for _ in range(max_steps):
        actions = {}
        for role in _ROLES:
            actions[role] = _zeros_like(obs[role], (total, 4))
            for name, rows in slots[role].items():
                live = rows[active[rows]]
                if live.size:
                    index = _rows_for(obs[role], live)
                    actions[role][index] = policies[name].act(obs[role][index], index=live)
        obs, _, _, _, info = env.step(actions)
        outcome = _numpy(info["outcome"]).astype(np.int64)
        ended = active & (outcome != 0)
        if ended.any():
            games = np.flatnonzero(ended)
            tally.add(games, outcome[games], info.get("episode", {}))
            active &= ~ended
        if not active.any():
            return
    raise EmpiricalGameError(f"{int(active.sum())} games still running after max_steps={max_steps}")


def _slots(matchups: Sequence[Matchup], role: str) -> dict[str, np.ndarray]:
    """Return, per policy playing ``role``, the game rows it controls."""
    names = np.array([getattr(m, role) for m in matchups], dtype=object)
    sizes = np.array([m.episodes for m in matchups])
    per_game = np.repeat(names, sizes)
    return {str(name): np.flatnonzero(per_game == name) for name in dict.fromkeys(names.tolist())}


def _entries_frame(matchups: Sequence[Matchup], tally: _Tally | None) -> pd.DataFrame:
    """Build the entries frame (``EmpiricalGame.record_frame`` format) of one pass."""
    columns: dict[str, Any] = {
        "pursuer": [m.pursuer for m in matchups],
        "evader": [m.evader for m in matchups],
        "episodes": np.array([m.episodes for m in matchups], dtype=np.int64),
    }
    for name in PURSUIT_EVASION.outcomes:
        columns[name] = tally.outcomes[name] if tally is not None else np.zeros(0, dtype=np.int64)
    if tally is not None:
        pursuer_wins = sum(columns[name] for name in PURSUIT_EVASION.wins_for("pursuer"))
        evader_wins = sum(columns[name] for name in PURSUIT_EVASION.wins_for("evader"))
        counted = pursuer_wins + evader_wins
        if not np.array_equal(counted, columns["episodes"]):
            raise EmpiricalGameError(f"episode outcomes {counted.tolist()} do not add up to the episodes "
                                     f"{columns['episodes'].tolist()}")
        columns["payoff_sum"] = (pursuer_wins - evader_wins).astype(np.float64)
        columns["payoff_sq_sum"] = counted.astype(np.float64)
        for key, values in tally.stats.items():
            columns[STAT_PREFIX + key] = values
    else:
        columns["payoff_sum"] = np.zeros(0)
        columns["payoff_sq_sum"] = np.zeros(0)
    return pd.DataFrame(columns)


@dataclasses.dataclass(frozen=True)
class EvaluationJob:
    """One chunk of matchups for an executor (everything must be picklable for process executors)."""

    env_factory: Callable[[int], Any]
    policies: Mapping[str, Any]
    matchups: tuple[Matchup, ...]
    seed: int
    initial_conditions: InitialConditions | None


def run_evaluation_job(job: EvaluationJob) -> pd.DataFrame:
    """Evaluate one job's matchups (module-level so process executors can pickle it)."""
    return evaluate_matchups(job.env_factory, job.policies, job.matchups, seed=job.seed,
                             initial_conditions=job.initial_conditions)


def evaluate_missing(game: EmpiricalGame, env_factory: Callable[[int], Any], policies: Mapping[str, Any], *,
                     episodes: int, seed: int = 0, initial_conditions: InitialConditions | None = None,
                     max_games: int = 16_384, executor: Executor | None = None,
                     pursuers: Sequence[str] | None = None, evaders: Sequence[str] | None = None,
                     ) -> pd.DataFrame:
    """Top every matchup of ``game`` (or of the given members) up to ``episodes`` and merge the results.

    Matchups are packed into chunks of at most ``max_games`` parallel games; each chunk is one job of
    ``executor`` (in-process by default). Returns the entries frame that was added.
    """
    if game.roles != _ROLES:
        raise EmpiricalGameError(f"the evaluation engine plays pursuit-evasion games, not roles {game.roles}")
    matchups = plan_missing(game, episodes, pursuers, evaders)
    if not matchups:
        return _entries_frame([], None)
    jobs = []
    for chunk in chunk_matchups(matchups, max_games):
        names = {name for m in chunk for name in (m.pursuer, m.evader)}
        jobs.append(EvaluationJob(env_factory, {name: policies[name] for name in names}, tuple(chunk), seed,
                                  initial_conditions))
    frames = (executor or LocalExecutor()).map(run_evaluation_job, jobs)
    result = pd.concat(frames, ignore_index=True)
    game.record_frame(result)
    return result


class _PursuitEvasionInitialConditions:
    """Spawns (``sample_spawn``) and, under training conditions, Table I multipliers per matchup block."""

    def __init__(self, config: Any, condition: str) -> None:
        from skyduel.game import Condition, GameConfig

        self.config = config if config is not None else GameConfig()
        self.condition = Condition.parse(condition)
        self.randomize = self.condition is Condition.TRAINING and self.config.domain_randomization

    def __call__(self, blocks: Sequence[tuple[int, np.random.Generator]]) -> dict[str, Any]:
        """Draw every block's spawns, then its multipliers, from the block's own generator."""
        from skyduel.dynamics import QuadrotorParams, QuadrotorState
        from skyduel.dynamics.randomization import ParameterMultipliers, Randomization
        from skyduel.game import sample_spawn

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

    config: Any
    condition: str
    backend: str = "numpy"
    device: str = "cpu"

    def __call__(self, num_envs: int) -> Any:
        from skyduel.game import PursuitEvasionEnv

        return PursuitEvasionEnv(num_envs, self.config, seed=0, backend=self.backend, device=self.device,
                                 condition=self.condition)


def pursuit_evasion_setup(config: Any = None, condition: str = "training", *, backend: str = "numpy",
                          device: str = "cpu") -> tuple[Callable[[int], Any], InitialConditions]:
    """Return ``(env_factory, initial_conditions)`` for ``skyduel.game`` under ``condition``.

    "training": randomized spawns and Table I domain randomization; "evaluation": the paper's fixed spawn
    within 0.1 m, nominal parameters (pass deterministic policies for the paper's evaluation protocol).
    """
    initial = _PursuitEvasionInitialConditions(config, condition)
    return _GameFactory(initial.config, str(initial.condition.value), backend, device), initial


class PursuitEvasionEvaluator:
    """The quadrotor game as a ``PSROGame``: fills missing entries with the evaluation engine."""

    roles = _ROLES

    def __init__(self, env_factory: Callable[[int], Any], initial_conditions: InitialConditions | None, *,
                 episodes: int = 600, seed: int = 0, max_games: int = 16_384) -> None:
        """Evaluate ``episodes`` episodes per matchup (the paper: about 600 under training conditions)."""
        self.env_factory = env_factory
        self.initial_conditions = initial_conditions
        self.episodes = episodes
        self.seed = seed
        self.max_games = max_games

    def new_empirical_game(self) -> EmpiricalGame:
        """Return an empty pursuit-evasion empirical game."""
        return EmpiricalGame()

    def evaluate(self, empirical: EmpiricalGame, policies: Mapping[str, Any],
                 executor: Executor | None = None) -> None:
        """Top every matchup up to ``episodes`` episodes."""
        evaluate_missing(empirical, self.env_factory, policies, episodes=self.episodes, seed=self.seed,
                         initial_conditions=self.initial_conditions, max_games=self.max_games,
                         executor=executor)
