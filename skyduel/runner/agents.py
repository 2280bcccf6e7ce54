"""The run's deployable agents: ``RUN/agents/<role>/agent.json``, written after the final evaluation.

Per role (``skyduel.egta.deployable``): the Nash mixture of the final evaluation's win-rate game restricted
to the two final populations (learned members and the handcrafted members that were in the population;
the evaluation-only opponents such as APF under the paper's pretraining or the held-out pool never enter
the choice), and the member with the best worst case. ``skyduel scorecard RUN/agents/pursuer`` plays the
mixture (one member drawn per engagement); ``--agent-rule best_member`` plays the single member.
The agent's expected win rate against any opponent of the final evaluation is the mixture-weighted win
rate of its members in that table (``agent_win_rates``), so the report compares it with FRPN / APF on the
very same games. ``[evaluation] agent_candidates = "learned"`` restricts each agent to the members the run
trained; ``[evaluation] agent_tolerance`` gives up that much of each agent's maximin worst case for the
maximum-entropy mixture within it; ``rechoose_agents`` applies any rule to a finished run without writing
anything.
"""

from __future__ import annotations

import json
from pathlib import Path

from skyduel.egta import EmpiricalGame
from skyduel.egta.deployable import DeployableAgent, agent_win_rates, deployable_agents
from skyduel.errors import ConfigError
from skyduel.io import atomic_write_text
from skyduel.oracles.mixture_policy import AGENT_FILE
from skyduel.policy import ROLES, Role

__all__ = ["AGENTS_FOLDER", "agent_folder", "agent_win_rates", "read_agents", "rechoose_agents",
           "write_agents"]

AGENTS_FOLDER = "agents"


def agent_folder(root: str | Path, role: Role | str) -> Path:
    """``RUN/agents/<role>``."""
    return Path(root) / AGENTS_FOLDER / Role(role).value


_RULE = {"population": "Nash (maximin) mixture of the final evaluation's win rates over the final "
                        "populations",
         "learned": "maximin mixture of the final evaluation's win rates over the role's learned members "
                    "against the whole opposite final population"}


def _rule(candidates: str, tolerance: float) -> str:
    """The rule an agent record states."""
    if tolerance == 0.0:
        return _RULE[candidates]
    return (f"{_RULE[candidates]}, refined: the maximum-entropy mixture within {tolerance:g} of its maximin "
            "worst case")


def write_agents(root: str | Path, game: EmpiricalGame, populations: dict[Role, list[str]],
                 learned: set[str], candidates: str = "population",
                 tolerance: float = 0.0) -> dict[Role, DeployableAgent]:
    """Choose and write both roles' agents from ``game`` over ``populations`` (``learned``: the names
    whose policies are member folders under ``RUN/members``; ``candidates``: the members an agent may
    deploy, ``skyduel.egta.deployable.AGENT_CANDIDATES``; ``tolerance``: the worst case given up for
    entropy)."""
    root = Path(root)
    agents = deployable_agents(game, {role.value: names for role, names in populations.items()}, candidates,
                               tolerance)
    written = {}
    for role in ROLES:
        agent = agents[role.value]
        folder = agent_folder(root, role)
        folder.mkdir(parents=True, exist_ok=True)
        folders = {name: f"../../members/{role.value}/{name}" if name in learned else None
                   for name in agent.members}
        record = {**agent.to_dict(), "label": f"{role.value}-agent", "member_folders": folders,
                  "rule": f"{_rule(candidates, tolerance)}; best_member: the member with the best worst case",
                  "game": "final evaluation (evaluation spawn, nominal dynamics, deterministic actors)"}
        atomic_write_text(folder / AGENT_FILE, json.dumps(record, indent=2))
        written[role] = agent
    return written


def read_agents(root: str | Path) -> dict[Role, DeployableAgent]:
    """The agents a run wrote (empty for a run from before agents, or one that has not finished)."""
    agents = {}
    for role in ROLES:
        path = agent_folder(root, role) / AGENT_FILE
        if path.is_file():
            try:
                record = json.loads(path.read_text(encoding="utf-8"))
                if "handcrafted" not in record:  # written before the field: no member folder = handcrafted
                    record["handcrafted"] = [name for name, folder in record["member_folders"].items()
                                             if folder is None]
                agents[role] = DeployableAgent.from_dict(record)
            except (ValueError, KeyError) as error:
                raise ConfigError(f"{path} is damaged ({error}); delete it and run `skyduel run --resume`"
                                  ) from None
    return agents


def rechoose_agents(root: str | Path, candidates: str, tolerance: float = 0.0) -> dict[Role, DeployableAgent]:
    """Both roles' agents of the finished run ``root`` under the rule ``candidates`` and ``tolerance``, over
    the populations its recorded agents were chosen from, on its final evaluation's games; nothing is
    written."""
    from skyduel.runner.summary import load_evaluation_game

    recorded = read_agents(root)
    if set(recorded) != set(ROLES):
        raise ConfigError(f"{root} has no deployable agents yet (agents/<role>/{AGENT_FILE}); finish the run")
    populations = {role.value: list(recorded[role].members) for role in ROLES}
    if recorded[Role.PURSUER].candidates != "population":  # the populations are the agents' opponents
        populations = {Role.PURSUER.value: list(recorded[Role.EVADER].opponents),
                       Role.EVADER.value: list(recorded[Role.PURSUER].opponents)}
    agents = deployable_agents(load_evaluation_game(root), populations, candidates, tolerance)
    return {role: agents[role.value] for role in ROLES}
