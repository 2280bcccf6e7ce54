"""Hardening a deployable agent: fresh best responses to it join the opponents, and only its mixture answers.

A PSRO run ends with members that no best response was ever trained against: the last generation's pursuer
is a best response to the evaders, and no evader has answered it. The restricted game's Nash then often
deploys that member alone, and a fresh learner exploits it (the exploitability that ``skyduel.egta.exploit``
measures). Hardening asks the opposite role's oracle for exactly the missing best response, round after
round, and lets the agent's mixture over its *fixed* population answer:

    for k = 1..K:
        sigma_k = the maximin mixture of the population's win rates against the opponents so far
        X_k,1..X_k,N = N fresh best responses to sigma_k (no warm start, N seeds), by the opposite
                       role's oracle
        play each X_k,j against every member of the population; they join the opponents (never the
        population)
    the hardened agent = the maximin mixture against the opponents and every X_k,j
                         (``Hardening.agent(tolerance)``: with a tolerance, the maximum-entropy
                         mixture within it of that worst case; the exploiters always train against the
                         exact maximin sigma_k, the double oracle's target)

This is the double-oracle iteration (McMahan, Gordon and Blum, "Planning in the presence of cost functions
controlled by an adversary", ICML 2003) with the agent's strategy set held fixed: the mixture moves towards
the least exploitable mixture of the population, as far as the oracle finds best responses. Each round's
``exploiter_win_rate`` (X_k against the sigma_k it trained on) is sigma_k's measured exploitability, so
the rounds are also the agent's exploitability curve (with N > 1 exploiters per round, the best of them:
exploitability is a supremum over best responses). N exploiters of one round train independently, so a
world with N workers trains them at once: with one agent to harden and two cores, the second exploiter
costs no wall time. A population holding a handcrafted member (FRPN) can
always fall back on it, so with a consistent oracle the hardened mixture is exploited no more than that
member alone; whether a learned member adds to it is what the mixture's weights say.

Nothing here knows the quadrotor game: ``harden`` takes an egta ``Oracle`` and an ``Evaluator`` (the
matrix-game ones of ``skyduel.egta.exploit`` in the tests); ``skyduel.runner.hardening`` binds a run.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from skyduel.egta.deployable import check_tolerance
from skyduel.egta.exploit import Evaluator
from skyduel.egta.members import EmpiricalGameError
from skyduel.egta.oracle import Oracle
from skyduel.meta_solvers import max_entropy_maximin, nash_zero_sum

__all__ = ["Hardening", "HardeningRound", "harden", "maximin_mixture"]

SUPPORT_THRESHOLD = 1e-9
"""Members below this probability are left out of an exploiter's training mixture (they are still played)."""


def maximin_mixture(win_rates: np.ndarray) -> tuple[np.ndarray, float, int]:
    """The row player's maximin mixture of ``win_rates`` (rows: own members, columns: opponents), its value
    (the worst expected win rate over the columns) and the column attaining it."""
    rates = np.asarray(win_rates, dtype=np.float64)
    if rates.ndim != 2 or 0 in rates.shape:
        raise EmpiricalGameError(f"hardening: win rates must be a non-empty 2-D table, got {rates.shape}")
    if np.isnan(rates).any():
        raise EmpiricalGameError("hardening: the win-rate table has a matchup without games (NaN)")
    mixture = np.clip(np.asarray(nash_zero_sum(rates)[0], dtype=np.float64), 0.0, None)
    mixture /= mixture.sum()
    against = mixture @ rates
    worst = int(np.argmin(against))
    return mixture, float(against[worst]), worst


@dataclasses.dataclass(frozen=True, eq=False)
class HardeningRound:
    """One round: the exploiter trained against ``mixture`` and its games against every member."""

    round: int
    exploiter: str
    mixture: np.ndarray  # the agent the exploiter trained against, over the population
    wins: np.ndarray  # the exploiter's wins against each member
    games: np.ndarray  # games against each member

    def __post_init__(self) -> None:
        """Check the shapes and the counts."""
        mixture, wins, games = (np.asarray(values, dtype=np.float64)
                                for values in (self.mixture, self.wins, self.games))
        if not mixture.shape == wins.shape == games.shape or mixture.ndim != 1:
            raise EmpiricalGameError(f"hardening round {self.round}: mixture, wins and games need one entry "
                                     "per member")
        if (games < 1).any() or (wins < 0).any() or (wins > games).any():
            raise EmpiricalGameError(f"hardening round {self.round}: every member needs games >= 1 and "
                                     "0 <= wins <= games")
        object.__setattr__(self, "mixture", mixture)
        object.__setattr__(self, "wins", wins.astype(np.int64))
        object.__setattr__(self, "games", games.astype(np.int64))

    @property
    def exploiter_win_rate(self) -> float:
        """The exploiter's expected win rate against the mixture it trained on (sampled per engagement)."""
        return float(self.mixture @ (self.wins / self.games))

    def member_win_rates(self) -> np.ndarray:
        """Each member's win rate against the exploiter (a game the exploiter does not win counts for it)."""
        return 1.0 - self.wins / self.games


@dataclasses.dataclass(frozen=True, eq=False)
class Hardening:
    """One role's hardening so far: its population, the opponents it started from and the rounds played."""

    role: str
    members: tuple[str, ...]
    opponents: tuple[str, ...]
    win_rates: np.ndarray  # (members, opponents): each member's win rate against each starting opponent
    rounds: tuple[HardeningRound, ...] = ()

    def __post_init__(self) -> None:
        """Check the table against the names."""
        rates = np.asarray(self.win_rates, dtype=np.float64)
        if rates.shape != (len(self.members), len(self.opponents)):
            raise EmpiricalGameError(f"hardening {self.role}: win rates of shape {rates.shape} do not fit "
                                     f"{len(self.members)} members x {len(self.opponents)} opponents")
        object.__setattr__(self, "win_rates", rates)
        object.__setattr__(self, "members", tuple(self.members))
        object.__setattr__(self, "opponents", tuple(self.opponents))

    def table(self) -> np.ndarray:
        """The members' win rates against the starting opponents, then against each round's exploiter."""
        return np.column_stack([self.win_rates, *(r.member_win_rates() for r in self.rounds)])

    def all_opponents(self) -> tuple[str, ...]:
        """The starting opponents, then the exploiters in round order."""
        return (*self.opponents, *(r.exploiter for r in self.rounds))

    def mixture(self) -> np.ndarray:
        """The current agent: the maximin mixture over the members against every opponent so far."""
        return maximin_mixture(self.table())[0]

    def value(self) -> tuple[float, str]:
        """The current agent's worst expected win rate over every opponent so far, and that opponent."""
        _, value, worst = maximin_mixture(self.table())
        return value, self.all_opponents()[worst]

    def agent(self, tolerance: float = 0.0) -> tuple[np.ndarray, float, str]:
        """The agent to deploy, its worst expected win rate over every opponent so far and that opponent:
        ``mixture()``, or with ``tolerance > 0`` the maximum-entropy mixture whose worst case is within
        ``tolerance`` of the maximin value (``skyduel.meta_solvers.max_entropy_maximin``)."""
        tolerance = check_tolerance(tolerance, f"hardening {self.role}")
        table = self.table()
        if tolerance == 0.0:
            mixture, value, worst = maximin_mixture(table)
            return mixture, value, self.all_opponents()[worst]
        mixture = max_entropy_maximin(table, tolerance)[0]
        against = mixture @ table
        worst = int(np.argmin(against))
        return mixture, float(against[worst]), self.all_opponents()[worst]

    @property
    def rounds_played(self) -> int:
        """The number of the last round with an exploiter (0 before any)."""
        return self.rounds[-1].round if self.rounds else 0

    def add(self, played: HardeningRound) -> Hardening:
        """This hardening with one more exploiter: of the next round, or another one of the last round
        (trained against the same mixture)."""
        if played.mixture.shape != (len(self.members),):
            raise EmpiricalGameError(f"hardening {self.role}: round {played.round} has "
                                     f"{played.mixture.shape[0]} members, the population {len(self.members)}")
        same_round = bool(self.rounds) and played.round == self.rounds_played
        if same_round and not np.allclose(played.mixture, self.rounds[-1].mixture, rtol=0.0, atol=1e-12):
            raise EmpiricalGameError(f"hardening {self.role}: exploiter {played.exploiter} of round "
                                     f"{played.round} trained against another mixture than that round's")
        if not same_round and played.round != self.rounds_played + 1:
            raise EmpiricalGameError(f"hardening {self.role}: round {played.round} after "
                                     f"{self.rounds_played}")
        return dataclasses.replace(self, rounds=(*self.rounds, played))

    def exploitability_by_round(self) -> list[float]:
        """Per round, the best of its exploiters' win rates against the agent they trained on (the agents'
        exploitability, round by round)."""
        best: dict[int, float] = {}
        for played in self.rounds:
            best[played.round] = max(best.get(played.round, 0.0), played.exploiter_win_rate)
        return [best[number] for number in sorted(best)]


def training_support(mixture: np.ndarray) -> list[int]:
    """The members an exploiter trains against: those with probability above ``SUPPORT_THRESHOLD``."""
    return [index for index, p in enumerate(np.asarray(mixture)) if p > SUPPORT_THRESHOLD]


def harden(hardening: Hardening, members: Sequence[Any], oracle: Oracle, evaluate: Evaluator, *,
           rounds: int, games: int, budget: int | None, exploiter_role: str,
           seed_of_round: Callable[[int, int], int], name_of_round: Callable[[int, int], str] | None = None,
           folder: Callable[[int, int], Path | None] | None = None,
           done: Callable[[int, int], HardeningRound | None] | None = None,
           record: Callable[[HardeningRound], None] | None = None,
           exploiters_per_round: int = 1) -> Hardening:
    """Play rounds ``hardening.rounds_played + 1 .. rounds`` (module docstring): ``members`` are the oracle's
    and evaluator's objects for ``hardening.members``; each round's ``exploiters_per_round`` exploiters
    train against the current mixture's support and play ``games`` games against every member. The hooks
    take ``(round, index)``, index 0 being a round's first exploiter: ``done`` returns an exploiter kept
    from an earlier call (resume), ``record`` keeps each new one as soon as it is scored."""
    if len(members) != len(hardening.members):
        raise EmpiricalGameError(f"hardening {hardening.role}: {len(members)} member objects for "
                                 f"{len(hardening.members)} members")
    if rounds < 0 or games < 1 or exploiters_per_round < 1:
        raise EmpiricalGameError(f"hardening {hardening.role}: rounds must be >= 0, games and exploiters per "
                                 f"round >= 1, got {rounds}, {games} and {exploiters_per_round}")
    per_member = np.full(len(members), int(games), dtype=np.int64)
    for number in range(hardening.rounds_played + 1, rounds + 1):
        mixture = hardening.mixture()  # every exploiter of the round answers the same agent
        support = training_support(mixture)
        weights = mixture[support] / mixture[support].sum()
        played = []
        for index in range(exploiters_per_round):
            kept = done(number, index) if done is not None else None
            if kept is None:
                seed = seed_of_round(number, index)
                exploiter = oracle.best_response(exploiter_role, [members[i] for i in support], weights,
                                                 budget=budget, warm_start=None, seed=seed,
                                                 folder=folder(number, index) if folder is not None else None)
                wins = np.asarray(evaluate(exploiter, list(members), per_member, seed))
                name = (name_of_round(number, index) if name_of_round is not None
                        else str(getattr(exploiter, "name", exploiter)))
                kept = HardeningRound(number, name, mixture, wins, per_member)
                if record is not None:
                    record(kept)
            played.append(kept)
        for kept in played:
            hardening = hardening.add(kept)
    return hardening
