"""The report's section on the run's deployable agents: each role's Nash mixture against every opponent of
the final evaluation, beside the handcrafted reference of its role on the same games (FRPN for the pursuer
agent, APF for the evader agent) and the role's final member."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from skyduel.egta import EmpiricalGame
from skyduel.egta.deployable import DeployableAgent, agent_win_rates
from skyduel.game.outcome import OUTCOME_NAMES
from skyduel.game.outcome import OWN_OUT_OF_BOUNDS as OWN_OUT_OF_BOUNDS_OUTCOMES

__all__ = ["HANDCRAFTED_WARNING", "OWN_OUT_OF_BOUNDS", "REFERENCE", "agent_items", "agent_table",
           "agent_verdict", "hardened_items", "hardened_verdicts", "own_out_of_bounds"]

HANDCRAFTED_WARNING = 0.5
"""Above this share of handcrafted members in an agent's mixture the verdict says so."""
REFERENCE = {"pursuer": "frpn", "evader": "apf"}
"""The handcrafted policy of each role that the agent is compared with on the same games."""


def _row(game: EmpiricalGame, role: str, name: str) -> pd.Series | None:
    """``name``'s win rates (its role's) against each opponent, None when it is not in the game."""
    if name not in game.names(role):
        return None
    return game.win_rates(role).loc[name]


OWN_OUT_OF_BOUNDS = {role.value: OUTCOME_NAMES[int(code)]
                     for role, code in OWN_OUT_OF_BOUNDS_OUTCOMES.items()}
"""The outcome column of a game the role loses by flying out of the arena itself (role name -> column),
from ``skyduel.game.outcome.OWN_OUT_OF_BOUNDS``."""


def own_out_of_bounds(game: EmpiricalGame, agent: DeployableAgent) -> pd.Series | None:
    """Per opponent: the agent's expected share of games that end with its own flight out of the arena
    (the mixture-weighted rate of its members), None when the game's outcomes have no such column."""
    outcome = OWN_OUT_OF_BOUNDS.get(agent.role)
    if outcome not in game.scheme.outcomes:  # a game without arena bounds (toy, matrix games)
        return None
    rates = game.outcome_rates(outcome)
    if agent.role != game.roles[0]:
        rates = rates.T
    members = rates.loc[list(agent.members)]
    return pd.Series(np.asarray(agent.probabilities) @ members.to_numpy(dtype=np.float64),
                     index=members.columns)


def agent_table(game: EmpiricalGame, agent: DeployableAgent, final_member: str | None) -> pd.DataFrame:
    """Per opponent: the agent's expected win rate with its interval, the share of games it loses by
    leaving the arena itself, the reference's and the final member's win rates on the same games."""
    rates = agent_win_rates(game, agent)
    table = pd.DataFrame({"agent": rates["win_rate"], "low": rates["low"], "high": rates["high"]})
    out_of_bounds = own_out_of_bounds(game, agent)
    if out_of_bounds is not None:
        table["own out of bounds"] = out_of_bounds.reindex(table.index).to_numpy()
    reference = REFERENCE[agent.role]
    for label, name in ((reference, reference), ("final member", final_member)):
        row = _row(game, agent.role, name) if name else None
        if row is not None:
            table[f"{label} ({name})" if label != name else label] = row.reindex(table.index).to_numpy()
    table.attrs["name"] = f"agent_{agent.role}"
    table.attrs["caption"] = f"{agent.role.capitalize()} agent: win rate per opponent"
    return table


def agent_verdict(table: pd.DataFrame, agent: DeployableAgent) -> str:
    """One sentence: the mixture, its guarantee over the population and its rates against the opponents
    outside the population (where the reference is compared on the same games)."""
    support = ", ".join(f"{name} {p:.2f}" for name, p in agent.support(0.005).items())
    outside = [name for name in table.index if name not in agent.opponents]
    reference = REFERENCE[agent.role]
    parts = []
    for name in outside:
        text = f"{name} {table.loc[name, 'agent']:.2f}"
        if reference in table.columns and pd.notna(table.loc[name, reference]):
            text += f" ({reference} {table.loc[name, reference]:.2f})"
        parts.append(text)
    sentence = (f"Deployable {agent.role} (Nash mixture: {support}) wins at least {agent.value:.2f} against "
                f"every member of the opposite population (worst: {agent.worst_opponent}); best single "
                f"member {agent.best_member} (worst case {agent.best_member_worst_case:.2f}).")
    if parts:
        sentence += " Against opponents outside the population: " + ", ".join(parts) + "."
    share = agent.handcrafted_share()
    if share > HANDCRAFTED_WARNING:
        names = ", ".join(name for name in agent.support(0.005) if name in agent.handcrafted)
        sentence += (f" {share:.0%} of its weight is on handcrafted members the run did not train ({names}): "
                     f"against the opposite population they do better than every learned {agent.role}. "
                     "`[evaluation] agent_candidates = \"learned\"` deploys the learned members only.")
    return sentence


def agent_items(game: EmpiricalGame, agents: Mapping[str, Any],
                final_members: Mapping[str, str | None]) -> tuple[list[str], list[Any]]:
    """The verdict sentences and the section's items (text and tables) for the run's agents."""
    verdicts: list[str] = []
    items: list[Any] = []
    if not agents:
        return verdicts, items
    items.append("PSRO's output is the population's meta-strategy: per role, the Nash (maximin) mixture of "
                 "the final evaluation's win rates over the two final populations (opponents played only "
                 "for evaluation never enter the choice). Deployed, it draws one member per engagement "
                 "(`skyduel scorecard RUN/agents/<role>`); its expected win rate against an opponent is "
                 "the mixture-weighted rate of its members, with a normal-approximation 95% interval; "
                 "`own out of bounds` is its expected share of games lost by flying out of the arena "
                 "itself.")
    for role in ("pursuer", "evader"):
        agent = agents.get(role)
        if agent is None:
            continue
        table = agent_table(game, agent, final_members.get(role))
        verdicts.append(agent_verdict(table, agent))
        items.append(table)
    return verdicts, items


def _hardened(records: Mapping[str, Mapping[str, Any]]) -> list[tuple[str, Mapping[str, Any], DeployableAgent,
                                                                     list[dict], str]]:
    """Per hardened role: the role, its record, the agent, the record's rounds and the mixture's support."""
    found = []
    for role in ("pursuer", "evader"):
        record = records.get(role)
        if record is not None:
            agent = DeployableAgent.from_dict(record)
            support = ", ".join(f"{name} {p:.2f}" for name, p in agent.support(0.005).items())
            found.append((role, record, agent, list(record.get("hardening", {}).get("rounds", [])), support))
    return found


def hardening_curve(rounds: Sequence[Mapping[str, Any]]) -> tuple[str, int]:
    """``agent.json``'s hardening entries as ``1.00 -> 0.78 / 1.00`` (a round's exploiters joined by " / ")
    and the number of rounds."""
    by_round: dict[int, list[str]] = {}
    for entry in rounds:
        by_round.setdefault(int(entry["round"]), []).append(f"{entry['exploiter_win_rate']:.2f}")
    return " -> ".join(" / ".join(rates) for _, rates in sorted(by_round.items())), len(by_round)


def hardened_verdicts(records: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """One sentence per hardened agent: its mixture and its exploitability by hardening round."""
    verdicts = []
    for role, _, _, rounds, support in _hardened(records):
        curve, count = hardening_curve(rounds)
        verdicts.append(f"Hardened {role} ({support}; `RUN/agents/{role}-hardened`): fresh exploiters won "
                        f"{curve} against the mixtures of its {count} hardening rounds; measure the "
                        f"final mixture with `skyduel exploit RUN/agents/{role}-hardened`.")
    return verdicts


def hardened_items(game: EmpiricalGame, records: Mapping[str, Mapping[str, Any]]) -> list[Any]:
    """The section's items for the agents ``skyduel harden`` wrote: per role, each round's exploiter and
    its win rate against the mixture it trained on, then the hardened agent against every opponent of the
    final evaluation (the rounds' exploiters are not in that game, so they have no row)."""
    items: list[Any] = []
    for role, record, agent, rounds, support in _hardened(records):
        curve = "; ".join(
            f"round {entry['round']}: {entry['exploiter']} won {entry['exploiter_win_rate']:.2f} against "
            + ", ".join(f"{name} {p:.2f}" for name, p in entry["trained_against"].items())
            for entry in rounds)
        items.append(f"Hardened {role} (`RUN/agents/{role}-hardened`, {hardening_curve(rounds)[1]} rounds of "
                     f"{record.get('hardening', {}).get('frames', '?')}-frame exploiters): {support}; worst "
                     f"case {agent.value:.2f} against {agent.worst_opponent}. Each round's exploiter against "
                     f"the mixture it trained on (the agent's exploitability by round): {curve}. A fresh "
                     f"exploiter measures the result: `skyduel exploit RUN/agents/{role}-hardened`.")
        table = agent_table(game, agent, None)
        table.attrs["name"] = f"agent_{role}_hardened"
        table.attrs["caption"] = f"Hardened {role} agent: win rate per opponent"
        items.append(table)
    return items
