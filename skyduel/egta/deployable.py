"""The run's output: per role, the agent a PSRO run deploys, chosen for the population, not the last member.

PSRO's output is its meta-strategy (Lanctot et al. 2017): a mixture over the population. Here, per role:

- ``nash``: the maximin (Nash) mixture of the empirical game restricted to the two populations, in win
  rates (zero-sum: the pursuer's win rate against the evader's). Deployed, it samples one member per
  engagement; its guarantee, ``value``, is its worst expected win rate against any opposite member.
- ``best_member``: the single member with the best worst case (its lowest win rate against any opposite
  member; ties go to the higher mean win rate, then to the later member), for a user who flies one network.

Only the population enters the choice: opponents that are played for evaluation alone (held-out or unseen
policies) are left out by the caller, so the agent is never selected on the opponents it is judged on.

Which members the agent may deploy (``candidates``, ``AGENT_CANDIDATES``):

- ``"population"`` (default, PSRO's rule): every member of the role's population, handcrafted ones
  included (the pretraining opponents, such as FRPN or the trajectory evaders, are members because the
  other role's first best response trained against them). The two mixtures are one Nash equilibrium of
  the restricted game.
- ``"learned"``: only the members the run trained (``kind == "learned"``); each role's mixture is then its
  maximin over its learned members against the *whole* opposite population, handcrafted members included.
  A role without a learned member keeps its population.

How sure the mixture's worst case must be (``tolerance``, default 0): the linear program's maximin is a
vertex that drops every member whose worst case is a little below the best, however well it does against
the other opponents, though each win rate is known only to the noise of its games. With ``tolerance > 0``
each role's mixture is instead the one of largest entropy among those whose worst case is within
``tolerance`` of the maximin value (``skyduel.meta_solvers.max_entropy_maximin``): it gives up at most
``tolerance`` of the guarantee to keep every member the tolerance allows. The two roles are then solved
separately (each against the whole opposite population), so the pair is a ``2 * tolerance``-equilibrium.

Each agent records the share of its weight on handcrafted members (``handcrafted_share``): a Nash evader
agent that is mostly the non-reactive trajectory evaders is a correct equilibrium of the restricted game
and a poor evader to deploy, and the report says so.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from skyduel.egta.empirical_game import EmpiricalGame
from skyduel.egta.members import EmpiricalGameError
from skyduel.meta_solvers import max_entropy_maximin, nash_zero_sum

__all__ = ["AGENT_CANDIDATES", "AGENT_RULES", "DeployableAgent", "agent_win_rates", "check_tolerance",
           "deployable_agents"]

AGENT_RULES = ("nash", "best_member")
"""The deployable agents written per role: the Nash mixture and the best worst-case member."""
AGENT_CANDIDATES = ("population", "learned")
"""Which members an agent may deploy: the whole population (PSRO) or the run's learned members only."""


@dataclasses.dataclass(frozen=True)
class DeployableAgent:
    """One role's deployable agent: its Nash mixture over the population and its best single member."""

    role: str
    members: tuple[str, ...]  # the role's population, in game order
    probabilities: tuple[float, ...]  # the Nash mixture over ``members``
    value: float  # the mixture's worst expected win rate against an opposite member
    worst_opponent: str  # the opposite member that attains ``value``
    best_member: str  # the member with the best worst case
    best_member_worst_case: float  # its lowest win rate against an opposite member
    opponents: tuple[str, ...]  # the opposite population the agent was chosen against
    handcrafted: tuple[str, ...] = ()  # the members of ``members`` that are handcrafted policies
    candidates: str = "population"  # the candidate rule (``AGENT_CANDIDATES``) that chose ``members``
    tolerance: float = 0.0  # the worst case given up for entropy (0: the linear program's maximin)

    def handcrafted_share(self) -> float:
        """The mixture's total probability on handcrafted members (0 for an agent of learned members)."""
        return float(sum(p for m, p in zip(self.members, self.probabilities, strict=True)
                         if m in self.handcrafted))

    def support(self, threshold: float = 1e-6) -> dict[str, float]:
        """Members with probability above ``threshold`` and their probabilities."""
        return {m: p for m, p in zip(self.members, self.probabilities, strict=True) if p > threshold}

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (``agent.json``)."""
        data = dataclasses.asdict(self)
        data["members"], data["probabilities"] = list(self.members), list(self.probabilities)
        data["opponents"], data["handcrafted"] = list(self.opponents), list(self.handcrafted)
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> DeployableAgent:
        """Rebuild an agent from ``to_dict`` output (a record from before ``handcrafted``, ``candidates`` and
        ``tolerance`` reads with their defaults)."""
        fields = dataclasses.fields(cls)
        required = {f.name for f in fields if f.default is dataclasses.MISSING}
        missing = sorted(required - set(data))
        if missing:
            raise EmpiricalGameError(f"agent record lacks {', '.join(missing)}")
        values = {f.name: data[f.name] for f in fields if f.name in data}
        for key in ("members", "probabilities", "opponents", "handcrafted"):
            if key in values:
                values[key] = tuple(values[key])
        check_tolerance(values.get("tolerance", 0.0), "agent record")
        if values.get("candidates", "population") not in AGENT_CANDIDATES:
            raise EmpiricalGameError(f"agent record: candidates {values['candidates']!r} is not one of "
                                     f"{', '.join(AGENT_CANDIDATES)}")
        return cls(**values)


def check_tolerance(tolerance: Any, where: str) -> float:
    """``tolerance`` as a float in [0, 1), or an ``EmpiricalGameError`` naming ``where``."""
    if isinstance(tolerance, bool) or not isinstance(tolerance, int | float | np.floating) \
            or not 0.0 <= float(tolerance) < 1.0:
        raise EmpiricalGameError(f"{where}: tolerance must be a number in [0, 1), got {tolerance!r}")
    return float(tolerance)


def _win_rates(game: EmpiricalGame, rows: Sequence[str], columns: Sequence[str]) -> np.ndarray:
    """The row role's win rates over ``rows`` x ``columns``; a missing matchup is an error naming it."""
    row_role = game.roles[0]
    table = game.win_rates(row_role)
    unknown = [name for name in (*rows, *columns) if name not in game]
    if unknown:
        raise EmpiricalGameError(f"deployable agents: {', '.join(unknown)} not in the empirical game")
    rates = table.loc[list(rows), list(columns)].to_numpy(dtype=np.float64)
    if np.isnan(rates).any():
        row, col = np.argwhere(np.isnan(rates))[0]
        raise EmpiricalGameError(f"deployable agents: matchup {rows[row]} vs {columns[col]} has no games")
    return rates


def _best_member(names: Sequence[str], rates: np.ndarray) -> tuple[str, float]:
    """The member (a row of ``rates``, its own win rates) with the best worst case, then mean, then later."""
    worst, mean = rates.min(axis=1), rates.mean(axis=1)
    order = sorted(range(len(names)), key=lambda i: (worst[i], mean[i], i))
    best = order[-1]
    return names[best], float(worst[best])


def _maximin(rates: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
    """The row player's maximin mixture of the win rates ``rates`` (rows: own, columns: opponents); with
    ``tolerance > 0`` the maximum-entropy mixture within ``tolerance`` of its worst case."""
    if tolerance > 0.0:
        return max_entropy_maximin(rates, tolerance)[0]
    mixture = np.clip(np.asarray(nash_zero_sum(rates)[0], dtype=np.float64), 0.0, None)
    return mixture / mixture.sum()


def _candidates(game: EmpiricalGame, own: Sequence[str], rule: str) -> list[int]:
    """Indices into ``own`` of the members the agent may deploy under ``rule``."""
    if rule not in AGENT_CANDIDATES:
        raise EmpiricalGameError("deployable agents: candidates must be one of "
                                 f"{', '.join(AGENT_CANDIDATES)}, got {rule!r}")
    every = list(range(len(own)))
    if rule == "population":
        return every
    learned = [i for i in every if game.member(own[i]).kind == "learned"]
    return learned or every


def deployable_agents(game: EmpiricalGame, populations: Mapping[str, Sequence[str]] | None = None,
                      candidates: str = "population", tolerance: float = 0.0) -> dict[str, DeployableAgent]:
    """Each role's deployable agent from the win rates of ``game`` over ``populations`` (default: every
    member of each role). With ``candidates="population"`` the two roles' Nash mixtures are one equilibrium
    of that zero-sum win-rate game; with ``"learned"`` each role's mixture is its maximin over its learned
    members against the whole opposite population; ``tolerance > 0`` takes each role's maximum-entropy
    mixture within ``tolerance`` of its maximin worst case (module docstring)."""
    tolerance = check_tolerance(tolerance, "deployable agents")
    row_role, column_role = game.roles
    chosen = populations or {role: game.names(role) for role in game.roles}
    rows, columns = list(chosen[row_role]), list(chosen[column_role])
    if not rows or not columns:
        raise EmpiricalGameError("deployable agents: both populations need a member")
    rates = _win_rates(game, rows, columns)
    row_keep, column_keep = _candidates(game, rows, candidates), _candidates(game, columns, candidates)
    if tolerance == 0.0 and len(row_keep) == len(rows) and len(column_keep) == len(columns):
        row_mixture, column_mixture, _ = nash_zero_sum(rates)  # one equilibrium of the whole game
        mixtures = [np.asarray(row_mixture, dtype=np.float64), np.asarray(column_mixture, dtype=np.float64)]
    else:
        mixtures = [_maximin(rates[row_keep], tolerance), _maximin(1.0 - rates[:, column_keep].T, tolerance)]
    agents = {}
    for role, own, other, keep, mixture, own_rates in (
            (row_role, rows, columns, row_keep, mixtures[0], rates),
            (column_role, columns, rows, column_keep, mixtures[1], 1.0 - rates.T)):
        members = [own[i] for i in keep]
        mixture = np.clip(mixture, 0.0, None)
        mixture = mixture / mixture.sum()
        against = mixture @ own_rates[keep]  # expected win rate against each opposite member
        worst = int(np.argmin(against))
        best, best_worst = _best_member(members, own_rates[keep])
        handcrafted = tuple(name for name in members if game.member(name).kind != "learned")
        agents[role] = DeployableAgent(role, tuple(members), tuple(float(p) for p in mixture),
                                       float(against[worst]), other[worst], best, best_worst, tuple(other),
                                       handcrafted, candidates, float(tolerance))
    return agents


def agent_win_rates(game: EmpiricalGame, agent: DeployableAgent, level: float = 0.95) -> pd.DataFrame:
    """The agent's expected win rate against every opponent of ``game`` it has games against: the
    mixture-weighted win rate of its members, with a normal-approximation interval (the members' binomial
    variances weighted by the squared probabilities; each variance uses the Jeffreys-smoothed rate
    (wins + 1/2) / (games + 1), so a member that won every game or none still has one). Rows: opponents;
    columns ``win_rate, low, high``."""
    from scipy import stats

    table = game.win_rates(agent.role)
    counts = game.episode_counts()
    if agent.role != game.roles[0]:
        counts = counts.T
    unknown = [name for name in agent.members if name not in table.index]
    if unknown:
        raise EmpiricalGameError(f"agent members {', '.join(unknown)} are not in the game")
    rates = table.loc[list(agent.members)]
    episodes = counts.loc[list(agent.members)].astype(np.float64)
    weights = np.asarray(agent.probabilities)[:, None]
    played = (episodes > 0).all(axis=0)
    rates, episodes = rates.loc[:, played], episodes.loc[:, played]
    mean = (weights * rates.to_numpy()).sum(axis=0)
    games = episodes.to_numpy()
    smoothed = (rates.to_numpy() * games + 0.5) / (games + 1.0)
    variance = (weights**2 * smoothed * (1 - smoothed) / games).sum(axis=0)
    half = stats.norm.ppf(0.5 + level / 2) * np.sqrt(variance)
    low, high = np.clip(mean - half, 0.0, 1.0), np.clip(mean + half, 0.0, 1.0)
    return pd.DataFrame({"win_rate": mean, "low": low, "high": high},
                        index=pd.Index(rates.columns, name="opponent"))
