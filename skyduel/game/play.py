"""The matchup-play engine: every game of many matchups played to the end of its first episode, vectorized.

Games are laid out in contiguous matchup blocks (``skyduel.matchup.Matchup``); each step makes one batched
``act(obs[rows], index=rows)`` call per policy, never a Python loop per game. Each game counts its first
episode only (games that finish keep running inside the vectorized environment but are ignored), so short
episodes are not over-represented. The one seeding scheme: every block draws its spawns, its Table I
multipliers and its policies' per-episode randomness from ``matchup_rng(seed, block)``, so counts do not
depend on batch layout, chunking, executors or on which other matchups share the pass.

The engine steps any environment with the ``PursuitEvasionEnv`` reset/step shape, built by an
``env_factory(num_envs)``, from the reset options an ``initial_conditions`` callable draws per block;
``pursuit_evasion_setup`` builds both for the quadrotor game (``skyduel.game.matchups``). Every door that
plays matchups goes through ``play_first_episodes``: ``play_matchup`` (``skyduel evaluate``, tests,
benchmarks), ``MatchupPlayer`` (egta's ``evaluate_missing``, the runner, the scorecard), the runner's
trajectory rollouts, the replay and the hardware reference.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from skyduel.errors import ConfigError
from skyduel.game.outcome import OUTCOME_NAMES, PURSUIT_EVASION, Outcome
from skyduel.matchup import STAT_PREFIX, Matchup, matchup_rng

__all__ = ["FirstEpisodes", "InitialConditions", "MatchupPlayer", "play_first_episodes"]

_ROLES = ("pursuer", "evader")
_NOT_STATISTICS = ("index", "outcome")  # keys of info["episode"] that are not statistics

InitialConditions = Callable[[Sequence[tuple[int, np.random.Generator]]], Mapping[str, Any]]
"""``[(games in block, block generator), ...] -> env.reset options`` covering all games in block order."""


@dataclasses.dataclass(frozen=True)
class FirstEpisodes:
    """What ``play_first_episodes`` measured: each game's first episode, games in matchup-block order."""

    matchups: tuple[Matchup, ...]
    outcome: np.ndarray  # (N,) outcome code of each game's first episode
    statistics: dict[str, np.ndarray]  # key -> (N,) float64 statistic of that episode (NaN: undefined)
    trace: np.ndarray | None = None  # (T, ...) what ``trace(env)`` returned before each step, if asked

    @property
    def matchup_of_game(self) -> np.ndarray:
        """Return the index (into ``matchups``) of each game's block."""
        return np.repeat(np.arange(len(self.matchups)), [m.episodes for m in self.matchups])

    def counts(self) -> dict[str, np.ndarray]:
        """Return outcome name -> (matchups,) count of first episodes that ended with it."""
        which = self.matchup_of_game
        return {name: np.bincount(which[self.outcome == code], minlength=len(self.matchups)).astype(np.int64)
                for code, name in OUTCOME_NAMES.items()}

    def statistic_sums(self) -> dict[str, np.ndarray]:
        """Return statistic -> (matchups,) sum over each block's games, NaN counted as 0."""
        which = self.matchup_of_game
        return {key: np.bincount(which, weights=np.nan_to_num(values, nan=0.0), minlength=len(self.matchups))
                for key, values in self.statistics.items()}

    def entries(self) -> pd.DataFrame:
        """Return one row per matchup in ``EmpiricalGame.record_frame`` format (pursuit-evasion scheme)."""
        counts = self.counts()
        columns: dict[str, Any] = {
            "pursuer": [m.pursuer for m in self.matchups],
            "evader": [m.evader for m in self.matchups],
            "episodes": np.array([m.episodes for m in self.matchups], dtype=np.int64),
            **counts,
        }
        pursuer_wins = sum(counts[name] for name in PURSUIT_EVASION.wins_for("pursuer"))
        evader_wins = sum(counts[name] for name in PURSUIT_EVASION.wins_for("evader"))
        columns["payoff_sum"] = (pursuer_wins - evader_wins).astype(np.float64)
        columns["payoff_sq_sum"] = (pursuer_wins + evader_wins).astype(np.float64)
        for key, values in self.statistic_sums().items():
            columns[STAT_PREFIX + key] = values
        return pd.DataFrame(columns)


def _numpy(array: Any) -> np.ndarray:
    """Return a numpy view/copy of a numpy array or torch tensor."""
    if hasattr(array, "detach"):
        return array.detach().cpu().numpy()
    return np.asarray(array)


def _zeros_like(obs: Any, shape: tuple[int, ...]) -> Any:
    """Return float zeros of ``shape`` on ``obs``'s backend (numpy or torch)."""
    if hasattr(obs, "new_zeros"):
        return obs.new_zeros(shape)
    dtype = np.asarray(obs).dtype
    return np.zeros(shape, dtype=dtype if dtype.kind == "f" else np.float32)


def _rows_for(obs: Any, rows: np.ndarray) -> Any:
    """Return an index for ``obs``'s backend (torch needs a tensor on its device)."""
    if hasattr(obs, "new_zeros"):
        import torch

        return torch.as_tensor(rows, device=obs.device)
    return rows


def _slots(matchups: Sequence[Matchup], role: str) -> dict[str, np.ndarray]:
    """Return, per policy playing ``role``, the game rows it controls."""
    names = np.array([getattr(m, role) for m in matchups], dtype=object)
    per_game = np.repeat(names, [m.episodes for m in matchups])
    return {str(name): np.flatnonzero(per_game == name) for name in dict.fromkeys(names.tolist())}


def _reset_policies(policies: Mapping[str, Any], matchups: Sequence[Matchup], starts: np.ndarray,
                    rngs: Sequence[np.random.Generator], total: int) -> None:
    """Size every policy for this pass, then reset each block (pursuer first) with the block's generator."""
    for name in dict.fromkeys(name for m in matchups for name in (m.pursuer, m.evader)):
        policies[name].reset(None)  # forget slots of any earlier pass; sized anew by the masks below
    for k, matchup in enumerate(matchups):
        mask = np.zeros(total, dtype=bool)
        mask[starts[k]:starts[k] + matchup.episodes] = True
        for name in (matchup.pursuer, matchup.evader):
            policies[name].reset(mask, rngs[k])


def play_first_episodes(env_factory: Callable[[int], Any], policies: Mapping[str, Any],
                        matchups: Sequence[Matchup], *, seed: int = 0,
                        initial_conditions: InitialConditions | None = None,
                        generators: Sequence[np.random.Generator] | None = None,
                        trace: Callable[[Any], Any] | None = None,
                        max_steps: int = 100_000) -> FirstEpisodes:
    """Play every matchup's games in one vectorized pass until each game has ended its first episode.

    ``policies`` maps member names to policies. Block ``k`` draws from ``matchup_rng(seed, matchups[k])``
    unless ``generators`` gives the blocks' generators (a hardware trial replays its own). ``trace(env)``
    is recorded before every step (e.g. the drones' positions for plots).
    """
    matchups = tuple(m for m in matchups if m.episodes > 0)
    missing = sorted({name for m in matchups for name in (m.pursuer, m.evader)} - set(policies))
    if missing:
        raise ConfigError(f"no policy given for members {missing}")
    if not matchups:
        return FirstEpisodes((), np.zeros(0, dtype=np.int64), {})
    sizes = np.array([m.episodes for m in matchups])
    total = int(sizes.sum())
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    rngs = [matchup_rng(seed, m) for m in matchups] if generators is None else list(generators)
    if len(rngs) != len(matchups):
        raise ConfigError(f"{len(rngs)} generators given for {len(matchups)} matchup blocks")
    env = env_factory(total)
    if int(getattr(env, "num_envs", total)) != total:
        raise ConfigError(f"env_factory({total}) built {env.num_envs} games")
    options = None if initial_conditions is None else initial_conditions(list(zip(sizes.tolist(), rngs,
                                                                                  strict=True)))
    obs, _ = env.reset(seed=seed, options=options)
    _reset_policies(policies, matchups, starts, rngs, total)
    result = _play(env, obs, policies, {role: _slots(matchups, role) for role in _ROLES}, total, max_steps,
                   trace)
    close = getattr(env, "close", None)
    if close is not None:
        close()
    return FirstEpisodes(matchups, *result)


def _play(env: Any, obs: Mapping[str, Any], policies: Mapping[str, Any],
          slots: Mapping[str, Mapping[str, np.ndarray]], total: int, max_steps: int,
          trace: Callable[[Any], Any] | None) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray | None]:
    """Step every game until each has finished its first episode; one act call per policy per step."""
    active = np.ones(total, dtype=bool)
    outcome = np.zeros(total, dtype=np.int64)
    statistics: dict[str, np.ndarray] = {}
    traced: list[Any] = []
    for _ in range(max_steps):
        if trace is not None:
            traced.append(_numpy(trace(env)))
        actions = {}
        for role in _ROLES:
            actions[role] = _zeros_like(obs[role], (total, 4))
            for name, rows in slots[role].items():
                live = rows[active[rows]]
                if live.size:
                    index = _rows_for(obs[role], live)
                    actions[role][index] = policies[name].act(obs[role][index], index=live)
        obs, _, _, _, info = env.step(actions)
        codes = _numpy(info["outcome"]).astype(np.int64)
        ended = active & (codes != int(Outcome.RUNNING))
        if ended.any():
            outcome[ended] = codes[ended]
            _record(statistics, info.get("episode", {}), ended, total)
            active &= ~ended
        if not active.any():
            return outcome, statistics, (np.stack(traced) if trace is not None else None)
    raise RuntimeError(f"{int(active.sum())} games still running after max_steps={max_steps}")


def _record(statistics: dict[str, np.ndarray], episode: Mapping[str, Any], ended: np.ndarray,
            total: int) -> None:
    """Store the statistics of ``info["episode"]`` rows of games whose first episode just ``ended``."""
    index = _numpy(episode.get("index", np.zeros(0, dtype=np.int64))).astype(np.int64)
    if index.size == 0:
        return
    keep = ended[index]
    for key, values in episode.items():
        if key in _NOT_STATISTICS:
            continue
        data = _numpy(values)
        if data.shape != index.shape:
            continue
        column = statistics.setdefault(key, np.full(total, np.nan))
        column[index[keep]] = data[keep].astype(np.float64)


@dataclasses.dataclass(frozen=True)
class MatchupPlayer:
    """A picklable ``(policies, matchups, seed) -> entries frame`` over one environment setup.

    This is what egta's ``evaluate_missing`` and ``MatchupEvaluator`` call (one call per chunk of matchup
    blocks, possibly in another process or on a Ray worker).
    """

    env_factory: Callable[[int], Any]
    initial_conditions: InitialConditions | None = None
    max_steps: int = 100_000

    def __call__(self, policies: Mapping[str, Any], matchups: Sequence[Matchup],
                 seed: int = 0) -> pd.DataFrame:
        """Play the blocks' first episodes and return their entries frame."""
        return play_first_episodes(self.env_factory, policies, matchups, seed=seed,
                                   initial_conditions=self.initial_conditions,
                                   max_steps=self.max_steps).entries()
