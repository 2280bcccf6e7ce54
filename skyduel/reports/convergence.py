"""The report's "NashConv by generation" section: how far each generation's populations were from an
equilibrium of the final evaluation's win-rate game (``skyduel.egta.convergence``), written as
``tables/nash_conv.csv``.

The populations are the run's final ones: the deployable agents' (``RunSummary.agents``, exactly what the
runner's store held), or, for a run from before agents, every learned member plus the handcrafted members
that a training mixture names. Evaluation-only opponents never enter, as for the agents.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from skyduel.egta import EmpiricalGame, EmpiricalGameError
from skyduel.egta.convergence import nash_conv_by_generation
from skyduel.reports.run import RunSummary

__all__ = ["nash_conv_items", "run_nash_conv", "run_populations"]

_ROLES = ("pursuer", "evader")


def run_populations(summary: RunSummary) -> dict[str, list[str]]:
    """Each role's final population: the agents' members, else the learned members and the handcrafted
    ones named by a training mixture of the other role."""
    agents = summary.agents
    if all(role in agents for role in _ROLES):
        return {role: list(agents[role].members) for role in _ROLES}
    populations: dict[str, list[str]] = {}
    mixtures = summary.mixtures
    for role, trainee in (("pursuer", "evader"), ("evader", "pursuer")):
        named = (list(dict.fromkeys(map(str, mixtures.loc[mixtures["role"] == trainee, "opponent"])))
                 if not mixtures.empty else [])
        handcrafted = [member.name for member in summary.members
                       if member.role == role and not member.learned and member.name in named]
        learned = sorted((member for member in summary.members if member.role == role and member.learned),
                         key=lambda member: member.generation)
        populations[role] = [*handcrafted, *(member.name for member in learned)]
    return populations


def run_nash_conv(game: EmpiricalGame, summary: RunSummary) -> pd.DataFrame:
    """The run's NashConv-by-generation table (``nash_conv_by_generation`` over ``run_populations``)."""
    mixtures = summary.mixtures if not summary.mixtures.empty else None
    table = nash_conv_by_generation(game, run_populations(summary), summary.learned_generations, mixtures)
    table.attrs["name"] = "nash_conv"
    return table


def nash_conv_items(game: EmpiricalGame, summary: RunSummary) -> list[Any]:
    """The section's items: an explanation, a one-sentence reading and the table (nothing before the
    final evaluation; a sentence naming the problem when the table cannot be computed)."""
    if not summary.finished or game.entries().empty:
        return []
    try:
        table = run_nash_conv(game, summary)
    except EmpiricalGameError as error:
        return [f"No NashConv table: {error}."]
    if table.empty:
        return []
    items: list[Any] = [
        "NashConv (win-rate units: the win probability a best response among the members gains, summed "
        "over both roles; 0 at an equilibrium) in the final evaluation's win-rate game over the final "
        "populations, per generation k (the members up to k; the handcrafted population members in every "
        "row). restricted_value: the value (pursuer win rate) of the game restricted to those members; "
        "restricted_nash_vs_final: NashConv of that restricted game's Nash against the final populations "
        "(what the later members gain; 0 at the last generation); meta_solver_vs_restricted and "
        "meta_solver_vs_final: NashConv of the meta-solver's profile over those members (the mixtures "
        "generation k+1 trained against) inside the restricted game (PSRO's empirical NashConv) and "
        "against the final populations. The run measured only what its meta-solver read while it trained, "
        "so these use the final evaluation's games."]
    first = table.iloc[0]
    sentence = (f"Against the final populations, the Nash of the members up to generation {table.index[0]} "
                f"has NashConv {first['restricted_nash_vs_final']:.2f}")
    meta = table["meta_solver_vs_final"].dropna()
    if not meta.empty:
        sentence += (f"; the meta-solver's profile over the members up to generation {meta.index[-1]} has "
                     f"{meta.iloc[-1]:.2f} (largest {meta.max():.2f}, at generation {meta.idxmax()})")
    items += [sentence + ".", table]
    return items
