"""Hardening a finished run's deployable agents against fresh exploiters, cached and resumable on disk.

``harden_run`` applies ``skyduel.egta.hardening`` to a run: per role, the population and the opponents its
agent was chosen from (``RUN/agents/<role>/agent.json``) and their win rates in the final evaluation; each
round trains ``exploiters`` fresh exploiters (the run's own oracle for the exploiter's role, no warm start,
a fixed frame budget, the learner seeds ``step_seed(run seed, "harden/<role>/round<k>")`` for the first and
``step_seed(run seed, "harden/<role>/round<k>/exploiter<j>")`` for the j-th, so never one of ``skyduel
exploit``'s seeds) against the current mixture, plays them against every member of the population under the
paper's evaluation protocol, and re-solves. A round's exploiters, of both roles, train at once when the
world has workers. The result is a new agent per role, beside the run's own (which stays untouched):

```
RUN/agents/<role>-hardened/agent.json      the hardened agent (scorecard, replay, fly, exploit take it)
RUN/hardening/<frames>/manifest.json       the request and the populations (a different one is refused)
RUN/hardening/<frames>/members/...         copies of the learned members, and each exploiter
                                           (<exploiter role>/H-<role>-round<k>[-<j>]/, member.json:
                                           complete)
RUN/hardening/<frames>/rounds.csv          each exploiter's wins and games against each member
```

A killed call resumes: complete exploiters are not trained again and scored rounds are not played again;
asking for more rounds later adds them. Exploiters never enter the run's populations or its agents' member
lists; they are opponents only.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from skyduel.egta.deployable import DeployableAgent
from skyduel.egta.hardening import Hardening, HardeningRound, harden, training_support
from skyduel.egta.members import EmpiricalGameError
from skyduel.egta.oracle import step_seed
from skyduel.errors import ConfigError
from skyduel.io import atomic_write_text
from skyduel.oracles.mixture_policy import AGENT_FILE
from skyduel.policy import ROLES, Role, opposite
from skyduel.runner.agents import AGENTS_FOLDER, read_agents
from skyduel.runner.config import RunConfig, load_run_config
from skyduel.runner.exploit import GAMES_SEED
from skyduel.runner.exploiters import (
    TrainedExploiters,
    complete_exploiter,
    copy_member,
    fresh_request,
    read_checked_csv,
    world_evaluator,
)
from skyduel.runner.members import Member, read_member
from skyduel.runner.world import World, make_world, train_all

__all__ = ["HARDENED_SUFFIX", "HARDENING_FOLDER", "HardeningRequest", "exploiter_folder", "exploiter_name",
           "exploiter_seed", "harden_run",
           "hardened_agent_folder", "hardened_records", "hardening_world", "read_hardened_agents",
           "read_hardening"]

HARDENING_FOLDER = "hardening"
"""A run's hardening cache: ``RUN/hardening/<frames>/``."""
HARDENED_SUFFIX = "-hardened"
"""The hardened agent's folder and label: ``RUN/agents/pursuer-hardened``."""
_ROUND_COLUMNS = ("role", "round", "exploiter", "member", "probability", "wins", "games")


def exploiter_name(role: Role | str, round_number: int, index: int = 0) -> str:
    """The exploiter of ``role``'s agent in round ``round_number``: ``H-pursuer-round1`` (an evader) for a
    round's first (``index`` 0), ``H-pursuer-round1-2`` for its second, and so on."""
    base = f"H-{Role(role).value}-round{round_number}"
    return base if index == 0 else f"{base}-{index + 1}"


def exploiter_seed(run_seed: int, role: Role | str, round_number: int, index: int = 0) -> int:
    """The learner seed of that exploiter (module docstring): a round's first keeps the one-exploiter seed."""
    key = f"harden/{Role(role).value}/round{round_number}"
    return step_seed(run_seed, key if index == 0 else f"{key}/exploiter{index + 1}")


def hardened_agent_folder(root: str | Path, role: Role | str) -> Path:
    """``RUN/agents/<role>-hardened``."""
    return Path(root) / AGENTS_FOLDER / f"{Role(role).value}{HARDENED_SUFFIX}"


@dataclasses.dataclass(frozen=True)
class HardeningRequest:
    """How a run's agents are hardened: rounds, frames per exploiter, games per member, the roles, and the
    exploiters per round and role."""

    rounds: int
    frames: int
    games: int
    roles: tuple[str, ...] = ("pursuer", "evader")
    oracle: dict[str, str] | None = None  # exploiter oracle per exploiter role (None: the run config's)
    exploiters: int = 1
    tolerance: float = 0.0  # the hardened agent's worst case given up for entropy (the written agent only)

    def __post_init__(self) -> None:
        """Check the budget and the roles."""
        if self.rounds < 1:
            raise ConfigError(f"--rounds: must be >= 1, got {self.rounds}")
        if self.frames < 1:
            raise ConfigError(f"--frames: must be >= 1, got {self.frames}")
        if self.games < 1:
            raise ConfigError(f"--games: must be >= 1, got {self.games}")
        if self.exploiters < 1:
            raise ConfigError(f"--exploiters: must be >= 1, got {self.exploiters}")
        if not 0.0 <= self.tolerance < 1.0:
            raise ConfigError(f"--agent-tolerance: must be in [0, 1), got {self.tolerance}")
        if not self.roles or any(role not in [r.value for r in ROLES] for role in self.roles):
            raise ConfigError(f"--role: give pursuer and/or evader, got {list(self.roles)}")


class _Rounds:
    """``rounds.csv``: every scored round of every role, appended atomically."""

    def __init__(self, path: Path) -> None:
        """Read what earlier calls scored; a damaged file is a ``ConfigError`` naming it."""
        self.path = path
        self.frame = read_checked_csv(path, _ROUND_COLUMNS, "hardening rounds")

    def kept(self, role: str, number: int, exploiter: str, members: Sequence[str]) -> HardeningRound | None:
        """The stored games of ``exploiter`` in round ``number`` of ``role`` (None when not scored)."""
        frame = self.frame
        if frame.empty:
            return None
        rows = frame[(frame["role"] == role) & (frame["round"] == number)
                     & (frame["exploiter"] == exploiter)].set_index("member")
        if rows.empty or not set(members) <= set(rows.index):
            return None
        rows = rows.loc[list(members)]
        return HardeningRound(number, str(rows["exploiter"].iloc[0]),
                              rows["probability"].to_numpy(np.float64), rows["wins"].to_numpy(np.int64),
                              rows["games"].to_numpy(np.int64))

    def record(self, role: str, played: HardeningRound, members: Sequence[str]) -> None:
        """Append one round and save."""
        new = pd.DataFrame({"role": role, "round": played.round, "exploiter": played.exploiter,
                            "member": list(members), "probability": played.mixture, "wins": played.wins,
                            "games": played.games})
        self.frame = new if self.frame.empty else pd.concat([self.frame, new], ignore_index=True)
        atomic_write_text(self.path, self.frame.to_csv(index=False))


def _start(root: Path, role: Role) -> Hardening:
    """The role's hardening before any round: its agent's population and opponents, from the final games."""
    from skyduel.runner.summary import load_evaluation_game

    agents = read_agents(root)
    if role not in agents:
        raise ConfigError(f"{root} has no {role.value} agent yet (agents/{role.value}/{AGENT_FILE}); finish "
                          "the run first (skyduel run --resume)")
    agent = agents[role]
    from skyduel.oracles.heldout import check_not_heldout

    # exploiters train against the members and the agent is chosen on the opponents: the held-out pool
    # never enters either (a run never writes one into an agent; a hand-edited record could)
    check_not_heldout(f"the {role.value} agent's population", list(agent.members))
    check_not_heldout(f"the {role.value} agent's opponents", list(agent.opponents))
    table = load_evaluation_game(root).win_rates(role.value)
    missing = [name for name in (*agent.members, *agent.opponents)
               if name not in (table.index if name in agent.members else table.columns)]
    if missing:
        raise ConfigError(f"{root}: the final evaluation has no games of {', '.join(missing)}")
    rates = table.loc[list(agent.members), list(agent.opponents)].to_numpy(np.float64)
    return Hardening(role.value, agent.members, agent.opponents, rates)


def _members(root: Path, role: Role, names: Sequence[str], out: Path) -> list[Member]:
    """The population's members, learned ones copied under ``out`` (where the world resolves them)."""
    members = []
    for name in names:
        folder = root / "members" / role.value / name
        member = read_member(folder) if folder.is_dir() else None
        member = member or Member.handcrafted(role, name)
        copy_member(member, root / "members", out)
        members.append(member)
    return members


def _check_manifest(path: Path, wanted: dict[str, Any]) -> None:
    """Write the manifest, or check that the folder holds the same request (else refuse, naming it)."""
    if path.is_file():
        try:
            stored = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as error:
            raise ConfigError(f"{path}: damaged hardening manifest ({error}); delete {path.parent} to start "
                              "again") from None
        stored.setdefault("exploiters_per_round", 1)  # written before the option: one exploiter a round
        changed = [key for key, value in wanted.items() if key in stored and stored[key] != value]
        if changed:
            raise ConfigError(f"{path.parent} holds another hardening ({', '.join(changed)} differ); delete "
                              "that folder or use other --frames")
        wanted = {**stored, **wanted}
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(wanted, indent=2))


def _write_agent(root: Path, state: Hardening, members: Sequence[Member], frames: int,
                 tolerance: float = 0.0) -> Path:
    """``RUN/agents/<role>-hardened/agent.json`` from the hardening so far (``tolerance``:
    ``Hardening.agent``)."""
    mixture, value, worst = state.agent(tolerance)
    table = state.table()
    worst_cases = table.min(axis=1)
    order = sorted(range(len(members)), key=lambda i: (worst_cases[i], table[i].mean(), i))
    best = order[-1]
    role = Role(state.role)
    folder = hardened_agent_folder(root, role)
    folder.mkdir(parents=True, exist_ok=True)
    record = {
        "role": role.value, "members": list(state.members), "probabilities": [float(p) for p in mixture],
        "value": value, "worst_opponent": worst, "best_member": state.members[best],
        "best_member_worst_case": float(worst_cases[best]), "opponents": list(state.all_opponents()),
        "handcrafted": [m.name for m in members if not m.learned], "candidates": "population",
        "tolerance": float(tolerance), "label": f"{role.value}{HARDENED_SUFFIX}",
        "member_folders": {m.name: f"../../members/{role.value}/{m.name}" if m.learned else None
                           for m in members},
        "rule": ("maximin mixture" if tolerance == 0.0 else
                 f"maximum-entropy mixture within {tolerance:g} of the maximin worst case") +
                " over the run agent's population against its opponents and each hardening "
                "round's fresh exploiter (skyduel.egta.hardening); best_member: the member with the best "
                "worst case over the same opponents",
        "game": "final evaluation (evaluation spawn, nominal dynamics, deterministic actors)",
        "hardening": {"frames": frames, "cache": f"{HARDENING_FOLDER}/{frames}",
                      "rounds": [{"round": r.round, "exploiter": r.exploiter,
                                  "exploiter_win_rate": r.exploiter_win_rate,
                                  "trained_against": {n: float(p) for n, p in zip(state.members, r.mixture,
                                                                                   strict=True) if p > 0}}
                                 for r in state.rounds]},
    }
    atomic_write_text(folder / AGENT_FILE, json.dumps(record, indent=2))
    return folder


def _play_round(state: Hardening, members: Sequence[Member], number: int, world: World, rounds: _Rounds,
                request: HardeningRequest, *, run_seed: int, members_root: Path) -> Hardening:
    """Score round ``number`` of one role (its exploiters are trained) and return the hardening with it."""
    role = Role(state.role)
    return harden(state, members, TrainedExploiters(), world_evaluator(world, opposite(role), GAMES_SEED),
                  rounds=number, games=request.games, budget=request.frames,
                  exploiter_role=opposite(role).value, exploiters_per_round=request.exploiters,
                  seed_of_round=lambda k, j: exploiter_seed(run_seed, role, k, j),
                  name_of_round=lambda k, j: exploiter_name(role, k, j),
                  folder=lambda k, j: exploiter_folder(members_root, role, k, j),
                  done=lambda k, j: rounds.kept(role.value, k, exploiter_name(role, k, j), state.members),
                  record=lambda played: rounds.record(role.value, played, state.members))


def exploiter_folder(members_root: Path, role: Role, number: int, index: int) -> Path:
    """Where the exploiter of ``role``'s agent, round ``number``, index ``index`` is kept."""
    return members_root / opposite(role).value / exploiter_name(role, number, index)


def hardening_world(world: World | None, config: RunConfig, root: str | Path, frames: int) -> World:
    """A world like the run's ``world`` that resolves members under ``RUN/hardening/<frames>/members``, where
    the exploiters and the members' copies live: the same executor and workers for a world that can be
    rerooted (``ExecutorWorld.with_members_root``), else the config's world in this process."""
    members_root = Path(root) / HARDENING_FOLDER / str(frames) / "members"
    reroot = getattr(world, "with_members_root", None)
    if reroot is not None:
        return reroot(members_root)
    return make_world(config, members_root)


def harden_run(root: str | Path, request: HardeningRequest, world: World | None = None,
               config: RunConfig | None = None) -> dict[Role, Hardening]:
    """Harden the agents of the finished run ``root`` (module docstring); return each role's hardening.
    ``world`` must resolve members under ``RUN/hardening/<frames>/members`` (default: the run config's
    world in this process)."""
    root = Path(root)
    config = config or load_run_config(root / "config.toml")
    out = root / HARDENING_FOLDER / str(request.frames)
    members_root = out / "members"
    roles = [Role(role) for role in request.roles]
    states = {role: _start(root, role) for role in roles}
    members = {role: _members(root, role, states[role].members, members_root) for role in roles}
    oracles = {role: (request.oracle or {}).get(opposite(role).value) or config.oracles.of(opposite(role))
               for role in roles}
    _check_manifest(out / "manifest.json", {
        "frames": request.frames, "games": request.games, "world": config.world,
        "seed_of_games": GAMES_SEED, "run_seed": config.seed,
        **{f"{role.value}_population": list(states[role].members) for role in roles},
        **{f"{role.value}_opponents": list(states[role].opponents) for role in roles},
        **{f"{role.value}_exploiter_oracle": oracles[role] for role in roles},
        "exploiters_per_round": request.exploiters})
    world = world if world is not None else make_world(config, members_root)
    rounds = _Rounds(out / "rounds.csv")

    for number in range(1, request.rounds + 1):
        requests, pending = [], []
        for role in roles:
            mixture = states[role].mixture()
            support = training_support(mixture)
            weights = mixture[support] / mixture[support].sum()
            for index in range(request.exploiters):
                name = exploiter_name(role, number, index)
                folder = exploiter_folder(members_root, role, number, index)
                if rounds.kept(role.value, number, name, states[role].members) is not None \
                        or read_member(folder) is not None:
                    continue
                pending.append((role, folder))
                seed = exploiter_seed(config.seed, role, number, index)
                requests.append(fresh_request(opposite(role), [members[role][i] for i in support], weights,
                                              request.frames, seed, folder, oracles[role]))
        if requests:
            train_all(world, requests)  # every exploiter of the round, of every role, at once on the workers
            for role, folder in pending:
                complete_exploiter(folder, opposite(role))
        for role in roles:
            states[role] = _play_round(states[role], members[role], number, world, rounds, request,
                                       run_seed=config.seed, members_root=members_root)
            _write_agent(root, states[role], members[role], request.frames, request.tolerance)
    return states


def read_hardening(root: str | Path, frames: int) -> dict[Role, Hardening]:
    """The hardening cached in ``RUN/hardening/<frames>`` so far, per role that has a scored round."""
    root = Path(root)
    out = root / HARDENING_FOLDER / str(frames)
    if not (out / "manifest.json").is_file():
        raise ConfigError(f"{out}: no hardening here (`skyduel harden {root} --frames {frames}` makes one)")
    rounds = _Rounds(out / "rounds.csv")
    states = {}
    for role in ROLES:
        if rounds.frame.empty or not (rounds.frame["role"] == role.value).any():
            continue
        state = _start(root, role)
        rows = rounds.frame.loc[rounds.frame["role"] == role.value, ["round", "exploiter"]].drop_duplicates()
        for number, exploiter in rows.itertuples(index=False):  # in the order they were scored
            kept = rounds.kept(role.value, int(number), str(exploiter), state.members)
            if kept is None:
                break
            state = state.add(kept)
        states[role] = state
    return states


def hardened_records(root: str | Path) -> dict[str, dict]:
    """The ``agent.json`` records ``skyduel harden`` wrote for the run ``root``, by role name (only the roles
    it hardened); an unreadable one is a ``ConfigError`` naming it."""
    records = {}
    for role in ROLES:
        path = hardened_agent_folder(root, role) / AGENT_FILE
        if path.is_file():
            try:
                records[role.value] = json.loads(path.read_text(encoding="utf-8"))
            except ValueError as error:
                raise ConfigError(f"{path} is damaged ({error}); delete it and run `skyduel harden` again"
                                  ) from None
    return records


def read_hardened_agents(root: str | Path) -> dict[Role, DeployableAgent]:
    """The hardened agents ``skyduel harden`` wrote for the run ``root`` (only the roles it hardened); a
    damaged record is a ``ConfigError`` naming it."""
    agents = {}
    for role, record in hardened_records(root).items():
        try:
            agents[Role(role)] = DeployableAgent.from_dict(record)
        except (KeyError, EmpiricalGameError) as error:
            path = hardened_agent_folder(root, role) / AGENT_FILE
            raise ConfigError(f"{path} is damaged ({error}); delete it and run `skyduel harden` again"
                              ) from None
    return agents
