"""Checkpoint selection by win rate: which of a best response's checkpoints is kept as the new member.

PPO maximizes the shaped return of the paper's rewards, but the empirical game scores members by their win
rate (capture or evader out of bounds for the pursuer; escape or pursuer out of bounds for the evader). The
two can disagree: a pursuer can learn gentler, more "rewarding" interceptions (the capture bonus decays
with the closing speed) that win fewer games. When ``PPOConfig.selection_points`` > 0 the oracle trains in
that many equal segments, saves the deterministic actor after each, scores every saved actor once training
ends on the same games against the training mixture (common random numbers; under each of
``selection_conditions``: the training conditions, and, if listed, the paper's evaluation spawn with
nominal dynamics, which is also the hardware trials' spawn, so that a member is chosen that also wins from
there) and keeps the checkpoint with the highest mean win rate, as an approximate best response in the
payoff of the empirical game (the meta-game of PSRO; Lanctot et
al. 2017, "A Unified Game-Theoretic Approach to Multiagent Reinforcement Learning").

``selection_rule = "mixture_then_worst"`` scores every opponent of the mixture on its own share of the games
(spread evenly over them, not by weight) and reweights those win rates by the mixture: among the
checkpoints within ``selection_tolerance`` of the best mixture win rate (near-equal best responses, given
the sampling error of a few hundred games), it keeps the one whose worst opponent it beats most often, so a
member does not trade away a low-weight opponent (the handcrafted ones, an early generation) for a
statistically invisible gain against the rest.

Both conditions of a scoring are played in one batched game (``condition_outcomes``): one env of
``len(conditions) x games`` games whose blocks start exactly as the separate env of each condition would
(its spawns and Table I multipliers, its opponents and their per-episode draws, from the same seed), so the
outcome of every game equals the one-condition-at-a-time scoring's while the learner's actor and each
opponent make one call per step instead of one per condition. The checkpoints go in the same env too
(``batched_condition_outcomes``: all checkpoints of a best response, the finalists, or a sequential round's
open checkpoints, each checkpoint's actor on its own rows), so that each opponent and the simulator step
once for all of them.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from skyduel.policy import Policy, Role

__all__ = ["Candidate", "batched_condition_outcomes", "batched_mixture_win_rates",
           "batched_opponent_win_rates", "choose_candidate", "condition_outcomes", "mixture_win_rate",
           "mixture_win_rates", "opponent_win_rates", "opponent_win_rates_by_condition", "rank_candidates"]


@dataclasses.dataclass
class Candidate:
    """One scored checkpoint: frames trained so far, its win rate and the agent state to restore."""

    frames: int
    win_rate: float
    state: dict[str, Any]
    iteration: int
    worst_win_rate: float = float("nan")

    @classmethod
    def of(cls, agent: Any, frames: int, win_rate: float, iteration: int,
           worst_win_rate: float = float("nan")) -> Candidate:
        """Snapshot ``agent`` (a deep copy of its state dict)."""
        return cls(frames, win_rate, copy.deepcopy(agent.state_dict()), iteration, worst_win_rate)


def rank_candidates(candidates: Sequence[Candidate], rule: str = "mixture",
                    tolerance: float = 0.0) -> list[Candidate]:
    """The candidates in the rule's order of preference (earlier first among equals): by mixture win rate
    (``"mixture"``); for ``"mixture_then_worst"``, those within ``tolerance`` of the best mixture win rate by
    worst-opponent win rate (the mixture win rate breaks exact ties), then the others by mixture win rate."""
    if not candidates:
        raise ValueError("checkpoint selection: no candidates")
    by_mixture = sorted(candidates, key=lambda candidate: candidate.win_rate, reverse=True)  # stable
    if rule == "mixture":
        return by_mixture
    if rule != "mixture_then_worst":
        raise ValueError(f"unknown selection rule {rule!r} (known: mixture, mixture_then_worst)")
    floor = by_mixture[0].win_rate - tolerance
    eligible = [candidate for candidate in candidates if candidate.win_rate >= floor]
    eligible.sort(key=lambda candidate: (candidate.worst_win_rate, candidate.win_rate), reverse=True)
    return eligible + [candidate for candidate in by_mixture if candidate.win_rate < floor]


def choose_candidate(candidates: Sequence[Candidate], rule: str = "mixture",
                     tolerance: float = 0.0) -> Candidate:
    """The kept checkpoint: the first of ``rank_candidates``, i.e. the first with the highest mixture win
    rate (``"mixture"``), or, for ``"mixture_then_worst"``, among those within ``tolerance`` of it the first
    with the highest worst-opponent win rate (the mixture win rate breaks exact ties)."""
    return rank_candidates(candidates, rule, tolerance)[0]


def mixture_win_rate(policy: Policy, role: Role | str, opponents: Sequence[Policy],
                     probabilities: Sequence[float], games: int, seed: int, game_config: Any = None,
                     condition: str = "training") -> float:
    """Win rate of ``policy`` over the first episode of ``games`` games under ``condition`` against
    opponents drawn from the mixture (the same games for the same ``seed``)."""
    from skyduel.game.outcome import wins

    outcome, _ = _first_outcomes(policy, role, opponents, probabilities, games, seed, game_config, condition)
    return float(wins(outcome, Role(role)).mean())


def opponent_win_rates(policy: Policy, role: Role | str, opponents: Sequence[Policy], games: int, seed: int,
                       game_config: Any = None, condition: str = "training") -> tuple[np.ndarray, np.ndarray]:
    """Win rate of ``policy`` against each opponent (NaN for one that drew no game) and its game count,
    over the first episode of ``games`` games whose opponents are drawn uniformly (the same games for the
    same ``seed``)."""
    count = len(opponents)
    outcome, opponent = _first_outcomes(policy, role, opponents, np.full(count, 1.0 / count), games, seed,
                                        game_config, condition)
    return _rates_per_opponent(outcome, opponent, count, role)


def _rates_per_opponent(outcome: np.ndarray, opponent: np.ndarray, count: int,
                        role: Role | str) -> tuple[np.ndarray, np.ndarray]:
    """``role``'s win rate against each of ``count`` opponents (NaN for one that drew no game) and its game
    count, from each game's outcome code and opponent index."""
    from skyduel.game.outcome import wins

    won = wins(outcome, Role(role)).astype(np.float64)
    played = np.bincount(opponent, minlength=count)
    totals = np.bincount(opponent, weights=won, minlength=count)
    return np.where(played > 0, totals / np.maximum(played, 1), np.nan), played


def mixture_win_rates(policy: Policy, role: Role | str, opponents: Sequence[Policy],
                      probabilities: Sequence[float], games: int, seed: int, game_config: Any = None,
                      conditions: Sequence[str] = ("training",)) -> np.ndarray:
    """``mixture_win_rate`` under each of ``conditions`` (C,), all played in one batched game."""
    return batched_mixture_win_rates([policy], role, opponents, probabilities, games, seed, game_config,
                                     conditions)[0]


def batched_mixture_win_rates(policies: Sequence[Policy], role: Role | str, opponents: Sequence[Policy],
                              probabilities: Sequence[float], games: int, seed: int, game_config: Any = None,
                              conditions: Sequence[str] = ("training",)) -> list[np.ndarray]:
    """``mixture_win_rates`` of each of ``policies`` (the same games for all), in one batched game."""
    from skyduel.game.outcome import wins

    results = batched_condition_outcomes(policies, role, opponents, probabilities, games, seed, game_config,
                                         conditions)
    return [np.array([wins(outcome, Role(role)).mean() for outcome, _ in per_condition], dtype=np.float64)
            for per_condition in results]


def opponent_win_rates_by_condition(policy: Policy, role: Role | str, opponents: Sequence[Policy],
                                    games: int, seed: int, game_config: Any = None,
                                    conditions: Sequence[str] = ("training",)
                                    ) -> tuple[np.ndarray, np.ndarray]:
    """``opponent_win_rates`` under each of ``conditions``: rates and game counts (C, K), one batched game."""
    return batched_opponent_win_rates([policy], role, opponents, games, seed, game_config, conditions)[0]


def batched_opponent_win_rates(policies: Sequence[Policy], role: Role | str, opponents: Sequence[Policy],
                               games: int, seed: int, game_config: Any = None,
                               conditions: Sequence[str] = ("training",)
                               ) -> list[tuple[np.ndarray, np.ndarray]]:
    """``opponent_win_rates_by_condition`` of each of ``policies`` (the same games for all), in one
    batched game."""
    count = len(opponents)
    results = batched_condition_outcomes(policies, role, opponents, np.full(count, 1.0 / count), games, seed,
                                         game_config, conditions)
    per_policy = []
    for per_condition in results:
        rates, played = zip(*(_rates_per_opponent(outcome, opponent, count, role)
                              for outcome, opponent in per_condition), strict=True)
        per_policy.append((np.array(rates), np.array(played)))
    return per_policy


def condition_outcomes(policy: Policy, role: Role | str, opponents: Sequence[Policy],
                       probabilities: Sequence[float], games: int, seed: int, game_config: Any,
                       conditions: Sequence[str]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per condition, the outcome codes of the first episode of ``games`` games and each game's opponent
    index, equal game by game to ``_first_outcomes`` of that condition alone, all in one batched env."""
    return batched_condition_outcomes([policy], role, opponents, probabilities, games, seed, game_config,
                                      conditions)[0]


def batched_condition_outcomes(policies: Sequence[Policy], role: Role | str, opponents: Sequence[Policy],
                               probabilities: Sequence[float], games: int, seed: int, game_config: Any,
                               conditions: Sequence[str]) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Per policy and condition, ``condition_outcomes``: every policy plays the same games (the conditions'
    blocks repeated once per policy, each block starting as its condition's own env would), all in one
    env of ``len(policies) x len(conditions) x games`` games, where each policy acts on its own rows and
    each opponent makes one call per step for every policy's games."""
    if not policies:
        raise ValueError("batched_condition_outcomes: no policies")
    if len(policies) == 1 and len(conditions) == 1:
        return [[_first_outcomes(policies[0], role, opponents, probabilities, games, seed, game_config,
                                 conditions[0])]]
    from skyduel.dynamics import QuadrotorState
    from skyduel.dynamics.randomization import ParameterMultipliers
    from skyduel.game import OpponentMixtureEnv, PursuitEvasionEnv

    states: dict[str, list[Any]] = {"pursuer": [], "evader": []}
    multipliers: dict[str, list[Any]] = {"pursuer": [], "evader": []}
    pursuers, evaders = np.arange(games), np.arange(games, 2 * games)
    for condition in conditions:  # each block's start, drawn as its own env's reset(seed) would
        spawn, drawn = PursuitEvasionEnv(games, game_config, seed, condition=condition).draw_start(games)
        drawn = drawn if drawn is not None else ParameterMultipliers.ones(2 * games)
        for role_name, rows in (("pursuer", pursuers), ("evader", evaders)):
            states[role_name].append(spawn[role_name])
            multipliers[role_name].append(drawn[rows])
    copies = len(policies)
    options = {"states": {name: QuadrotorState.concatenate(parts * copies) for name, parts in states.items()},
               "multipliers": {name: ParameterMultipliers.concatenate(parts * copies)
                               for name, parts in multipliers.items()}}
    blocks = len(conditions) * copies
    total = games * blocks
    game = PursuitEvasionEnv(total, game_config, seed, condition="evaluation")  # parameters come per game
    env = OpponentMixtureEnv(game, Role(role), list(opponents), list(probabilities), seed=seed,
                             blocks=blocks)
    obs, info = env.reset(seed=seed, options=options)
    learner = policies[0] if copies == 1 else _RowSlices(policies, games * len(conditions))
    outcome = _play_out(env, learner, game.config.horizon_steps, total, obs)
    shape = (copies, len(conditions), games)  # rows: policy-major, then condition blocks
    outcome = outcome.reshape(shape)
    opponent = np.asarray(info["opponent"], dtype=np.int64).reshape(shape)
    return [[(outcome[p, k], opponent[p, k]) for k in range(len(conditions))] for p in range(copies)]


class _RowSlices:
    """Several policies as one: policy ``p`` acts on rows ``[p * rows, (p + 1) * rows)`` (one call each)."""

    def __init__(self, policies: Sequence[Policy], rows: int) -> None:
        """``policies`` in row order, ``rows`` each."""
        self.policies = list(policies)
        self.rows = int(rows)

    def act(self, obs: Any) -> Any:
        """Every policy's actions on its rows, stacked in row order."""
        parts = [policy.act(obs[p * self.rows:(p + 1) * self.rows]) for p, policy in enumerate(self.policies)]
        if isinstance(parts[0], np.ndarray):
            return np.concatenate(parts)
        import torch

        return torch.cat(parts)


def _play_out(env: Any, policy: Policy, horizon: int, games: int, obs: Any) -> np.ndarray:
    """Step ``env`` from its reset observations ``obs`` until every game's first episode ended; return
    their outcome codes (and close ``env``)."""
    outcome = np.zeros(games, dtype=np.int64)
    for _ in range(horizon + 1):
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        ended = (np.asarray(terminated) | np.asarray(truncated)) & (outcome == 0)
        outcome[ended] = np.asarray(info["outcome"])[ended]
        if (outcome != 0).all():
            break
    env.close()
    return outcome


def _first_outcomes(policy: Policy, role: Role | str, opponents: Sequence[Policy],
                    probabilities: Sequence[float], games: int, seed: int, game_config: Any,
                    condition: str) -> tuple[np.ndarray, np.ndarray]:
    """Outcome codes of the first episode of each of ``games`` games against the mixture, and the index of
    the opponent each game drew."""
    from skyduel.game import OpponentMixtureEnv, PursuitEvasionEnv

    game = PursuitEvasionEnv(games, game_config, seed, condition=condition)
    env = OpponentMixtureEnv(game, Role(role), list(opponents), list(probabilities), seed=seed)
    obs, info = env.reset(seed=seed)
    opponent = np.asarray(info["opponent"], dtype=np.int64)
    return _play_out(env, policy, game.config.horizon_steps, games, obs), opponent

