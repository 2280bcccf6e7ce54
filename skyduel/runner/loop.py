"""The population run as a configured egta PSRO loop: pretraining, generations, final evaluation, report.

``GenerationLoop`` binds ``skyduel.egta.PSRO`` to a run directory: ``RunStore`` keeps the populations
(handcrafted members first, then ``members/<role>/<name>/`` by generation) and ``mixtures.parquet``,
``RunJournal`` is ``progress.json``, ``RunGame`` measures matchups with the world into the run's outcome
table and its training-condition ``EmpiricalGame``, and each role's oracle is the registered one the config
names (``oracles.pursuer`` / ``oracles.evader``), trained through the world (in worker processes or on
Ray when the world is an executor world). AMSPBH, AMSPB and AMSDRL are configurations of the loop:
the meta-solver and the opponent mode (``population``: both roles of generation k against the
populations after k-1; ``latest_sequential``: the pursuer against the newest evader, then the evader
against that new pursuer).

Every step has a stable id (``gen03/pursuer/train``), is idempotent, and is recorded in ``progress.json``
only after its results are on disk, so ``run`` resumes a killed run from its first unrecorded step.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from skyduel.egta import EmpiricalGame
from skyduel.egta.executor import Executor
from skyduel.egta.oracle import BestResponseRequest, BestResponseResult
from skyduel.egta.psro import PSRO
from skyduel.errors import ConfigError
from skyduel.game.outcome import PURSUIT_EVASION
from skyduel.policy import ROLES, Role
from skyduel.runner.members import Member, handcrafted_role
from skyduel.runner.population import KILL_ENV, RunJournal, RunStore, training_seconds
from skyduel.runner.rundir import RunDirectory
from skyduel.runner.store import COUNT_COLUMNS, export_empirical_games, pursuer_win_rate, record_rows
from skyduel.runner.world import TrainRequest, World, step_seed, train_all

__all__ = ["KILL_ENV", "GenerationLoop", "RunGame", "WorldOracle", "final_win_rates"]

TRAINING = "training"
EVALUATION = "evaluation"


class WorldOracle:
    """The runner's oracle for both roles: the registered oracle each role's config names, trained by the
    world (``World.train``), several requests at once (``train_all``: worker processes, Ray)."""

    def __init__(self, world: World, specs: Mapping[Role, str]) -> None:
        """``specs`` names each role's registered oracle (``ppo``, ``imitation:frpn``, ``frozen:apf``)."""
        self.world = world
        self.specs = dict(specs)

    def _train_request(self, request: BestResponseRequest) -> TrainRequest:
        """The request with the oracle its role's config names (the same type all the way down)."""
        role = Role(request.role)
        if request.budget is None:
            raise ConfigError(f"gen{request.generation:02d}/{role.value}/train: the run gives every oracle a "
                              "frame budget, got none")
        return dataclasses.replace(request, oracle=self.specs[role])

    def best_responses(self, requests: Sequence[BestResponseRequest]) -> list[BestResponseResult]:
        """Train every request (in parallel where the world can); the members are in their folders."""
        logs = train_all(self.world, [self._train_request(request) for request in requests])
        return [BestResponseResult(None, log, training_seconds(log)) for log in logs]

    def best_response(self, role: str, opponents: Sequence[Any], mixture: np.ndarray, *,
                      budget: int | None = None, warm_start: Any | None = None, seed: int = 0,
                      folder: Any | None = None, generation: int = 0) -> BestResponseResult:
        """Train one request; return its training log and seconds (the member is in ``folder``)."""
        request = BestResponseRequest(role, tuple(opponents), np.asarray(mixture), budget, warm_start, seed,
                                      folder, generation)
        return self.best_responses([request])[0]


class RunGame:
    """The quadrotor game as the loop measures it: world evaluation into the run's outcome table."""

    def __init__(self, loop: GenerationLoop) -> None:
        """Measure for ``loop`` (its directory, world and budgets)."""
        self.loop = loop

    @property
    def roles(self) -> tuple[str, str]:
        """Pursuers are the rows."""
        return Role.PURSUER.value, Role.EVADER.value

    def new_empirical_game(self) -> EmpiricalGame:
        """An empty training-condition game (the loop adds the members and the stored outcomes)."""
        return EmpiricalGame(self.roles, scheme=PURSUIT_EVASION)

    def evaluate_pairs(self, empirical: EmpiricalGame, pairs: Sequence[tuple[Member, Member]],
                       seed: int) -> None:
        """Evaluate the pairs (training condition) and bring their counts in ``empirical`` up to the stored
        totals (an adaptive evaluation may have added episodes to a pair measured before)."""
        self.loop.evaluate(pairs, self.loop.config.evaluation.training_episodes, TRAINING, seed)
        frame = self.loop.directory.outcomes.frame
        wanted = pd.MultiIndex.from_tuples([(p.name, e.name) for p, e in pairs], names=["pursuer", "evader"])
        chosen = pd.MultiIndex.from_frame(frame[["pursuer", "evader"]]).isin(wanted)
        rows = frame[(frame["condition"] == TRAINING).to_numpy() & chosen]
        record_rows(empirical, rows, top_up=True)

    def evaluate(self, empirical: EmpiricalGame, policies: Mapping[str, Any], executor: Executor) -> None:
        """Evaluate every pair of the two populations without counts."""
        pursuers = [m for m in policies.values() if Role(m.role) is Role.PURSUER]
        evaders = [m for m in policies.values() if Role(m.role) is Role.EVADER]
        seed = step_seed(self.loop.config.seed, "evaluate")
        self.evaluate_pairs(empirical, [(p, e) for p in pursuers for e in evaders], seed)


def pooled_rows(game: EmpiricalGame, condition: str) -> pd.DataFrame:
    """The outcome table rows (``OUTCOME_COLUMNS``) of every measured matchup of ``game``."""
    entries = game.entries()
    entries = entries[entries["episodes"] > 0]
    rows = pd.DataFrame({"pursuer": entries["pursuer"], "evader": entries["evader"], "condition": condition})
    for column in (*COUNT_COLUMNS, "episodes"):
        rows[column] = entries[column].astype(np.int64).to_numpy()
    return rows.reset_index(drop=True)


class GenerationLoop:
    """Runs (or resumes) one run directory to completion on the egta PSRO loop."""

    def __init__(self, directory: RunDirectory, world: World | None,
                 log: Callable[[str], None] | None = None) -> None:
        """Bind the run directory and the world; ``log`` receives one line per completed step."""
        self.directory = directory
        self.config = directory.config
        self.world = world
        self.log = log or (lambda line: None)
        specs = {role: self.config.oracles.of(role) for role in ROLES}
        self.store = RunStore(directory, specs)
        self.handcrafted = self.store.handcrafted
        self.journal = RunJournal(directory, self.log)
        method = self.config.method
        oracle = WorldOracle(world, specs)
        self.psro = PSRO(RunGame(self), dict.fromkeys((role.value for role in ROLES), oracle),
                         method.meta_solver, method=method.name,
                         opponents=method.opponents, pretrain=True, evaluation="needed", budgets=self._budget,
                         seed=self.config.seed, store=self.store, journal=self.journal,
                         anchor_weight=method.anchor_weight)
        frame = directory.outcomes.frame
        record_rows(self.psro.empirical, frame[frame["condition"] == TRAINING])

    def _budget(self, role: str, generation: int) -> int:
        """Frames of the oracle of ``role`` at ``generation``: pretraining, then one generation's budget."""
        return self.config.pretrain_frames if generation == 0 else self.config.frames_per_oracle

    def population(self, role: Role, generation: int) -> list[Member]:
        """Members of ``role`` after ``generation``: handcrafted first, then learned by generation."""
        return self.store.population(role, generation)

    # ----- evaluation ----------------------------------------------------------------------------

    def evaluate(self, pairs: Sequence[tuple[Member, Member]], episodes: int, condition: str, seed: int,
                 chunk: int = 0) -> pd.DataFrame:
        """Evaluate the pairs without stored counts, saving after every ``chunk`` pairs (0: all at once);
        return the new rows. With ``evaluation.adaptive`` the pairs' table is evaluated adaptively."""
        if self.config.evaluation.adaptive is not None:
            return self._evaluate_adaptive(pairs, condition, seed)
        names = [(pursuer.name, evader.name) for pursuer, evader in pairs]
        missing = set(self.directory.outcomes.missing(names, condition))
        todo = [pair for pair, key in zip(pairs, names, strict=True) if key in missing]
        size = chunk or max(len(todo), 1)
        frames = []
        for start in range(0, len(todo), size):
            rows = self.world.evaluate(todo[start:start + size], episodes, condition, seed)
            self.directory.outcomes.add(rows)
            frames.append(rows)
        self._export_games()
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["pursuer", "evader"])

    def _evaluate_adaptive(self, pairs: Sequence[tuple[Member, Member]], condition: str,
                           seed: int) -> pd.DataFrame:
        """Adaptive evaluation of the pursuers x evaders table of ``pairs`` (``skyduel.egta.adaptive``).

        Rounds are played through the world (one call per episode count and first episode, seeded by
        both, so a round never replays earlier episodes); the pooled counts are stored after every round,
        so a killed run resumes at the round it was in (``max_rounds`` counts the rounds of one call:
        resume is exact whenever the budget, the target or ``max_episodes`` stops the evaluation, as with
        the defaults).
        """
        from skyduel.egta.adaptive import evaluate_adaptive, grouped_player

        members = {member.name: member for pair in pairs for member in pair}
        pursuers = list(dict.fromkeys(pursuer.name for pursuer, _ in pairs))
        evaders = list(dict.fromkeys(evader.name for _, evader in pairs))
        game = EmpiricalGame(self.psro.roles, scheme=PURSUIT_EVASION)
        for name in (*pursuers, *evaders):
            game.add_member(name=name, role=Role(members[name].role).value, kind=members[name].kind)
        frame = self.directory.outcomes.frame
        record_rows(game, frame[frame["condition"] == condition])  # the rounds a killed run finished

        def play(names: list[tuple[str, str]], episodes: int, block_seed: int) -> pd.DataFrame:
            rows = self.world.evaluate([(members[p], members[e]) for p, e in names], episodes, condition,
                                         block_seed)
            return rows.drop(columns=["condition"])

        def save(game: EmpiricalGame, _round: int) -> None:
            self.directory.outcomes.add(pooled_rows(game, condition))

        evaluate_adaptive(game, grouped_player(play, seed), self.config.evaluation.adaptive, pursuers,
                          evaders, on_round=save)
        self._export_games()
        return pooled_rows(game, condition)

    def _export_games(self) -> None:
        """Mirror the outcomes into ``game/<condition>/`` as egta empirical games."""
        frame = self.directory.outcomes.frame
        names = set(frame["pursuer"]) | set(frame["evader"])
        members = list(self.population(Role.PURSUER, 10**6) + self.population(Role.EVADER, 10**6))
        known = {m.name for m in members}
        members += [Member.handcrafted(handcrafted_role(name), name) for name in sorted(names - known)]
        export_empirical_games(frame, members, self.directory.root / "game", self.config.method.name,
                               self.config.seed)

    def final_pairs(self) -> list[tuple[Member, Member]]:
        """Every final-evaluation matchup: all learned and handcrafted pursuers x all evaders."""
        extra: dict[Role, list[Member]] = {Role.PURSUER: [], Role.EVADER: []}
        for name in self.config.evaluation.final_opponents:
            role = handcrafted_role(name)
            if all(member.name != name for member in self.handcrafted[role]):
                extra[role].append(Member.handcrafted(role, name))
        final = self.config.generations
        pursuers = [*self.population(Role.PURSUER, final), *extra[Role.PURSUER]]
        evaders = [*self.population(Role.EVADER, final), *extra[Role.EVADER]]
        return [(p, e) for p in pursuers for e in evaders]

    def final_evaluation(self) -> None:
        """Paper's final evaluation: evaluation spawn, nominal dynamics, deterministic actors."""
        pairs = self.final_pairs()
        seed = step_seed(self.config.seed, "final/evaluate")
        evaders = len({evader.name for _, evader in pairs})
        self.evaluate(pairs, self.config.evaluation.final_episodes, EVALUATION, seed, chunk=evaders)

    def write_agents(self) -> None:
        """The deployable agent of each role (``skyduel.runner.agents``): chosen on the final evaluation's
        table over the final populations only, so evaluation-only opponents never enter the choice."""
        from skyduel.runner.agents import write_agents
        from skyduel.runner.summary import load_evaluation_game

        members = {role: self.population(role, self.config.generations) for role in ROLES}
        populations = {role: [member.name for member in found] for role, found in members.items()}
        learned = {member.name for found in members.values() for member in found if member.learned}
        write_agents(self.directory.root, load_evaluation_game(self.directory.root), populations, learned,
                     self.config.evaluation.agent_candidates, self.config.evaluation.agent_tolerance)

    def harden_agents(self) -> None:
        """Harden the deployable agents (``[evaluation] hardening_rounds``; ``skyduel.runner.hardening``) on
        this run's workers, in a world that resolves members under the hardening folder."""
        from skyduel.runner.hardening import HardeningRequest, harden_run, hardening_world

        evaluation = self.config.evaluation
        request = HardeningRequest(evaluation.hardening_rounds, self.config.frames_per_oracle,
                                   evaluation.final_episodes, tuple(evaluation.hardening_roles),
                                   exploiters=evaluation.hardening_exploiters,
                                   tolerance=evaluation.agent_tolerance)
        harden_run(self.directory.root, request, hardening_world(self.world, self.config, self.directory.root,
                                                                 request.frames), self.config)

    # ----- the run -------------------------------------------------------------------------------

    def run(self, report: Callable[[], None] | None = None, bar: bool = False) -> None:
        """Run every remaining step; ``report`` (if given) builds the report as the last step."""
        from skyduel.progress import progress_bar as tqdm  # bars on a terminal, lines in a log

        if self.world is None:
            raise ConfigError("GenerationLoop.run needs a world (skyduel.runner.make_world(config, ...))")
        self.journal.clock = time.perf_counter()
        for generation in tqdm(range(self.config.generations + 1), desc="generations", disable=not bar,
                               unit="gen"):
            self.psro.generation_steps(generation)
            self.directory.clear_staging()
            self.store.write_members_table()  # also after a kill between a member's move and this table
        self.psro.step("final/evaluate", self.final_evaluation)
        self.psro.step("final/agents", self.write_agents)
        if self.config.evaluation.hardening_rounds > 0:
            self.psro.step("final/harden", self.harden_agents)
        if report is not None:
            self.psro.step("report", report)

    @property
    def finished(self) -> bool:
        """True when every step, report included, is recorded."""
        return self.directory.progress.done("report")


def final_win_rates(directory: RunDirectory) -> pd.DataFrame:
    """Pursuer win rates of the final evaluation (rows pursuers, columns evaders)."""
    frame = directory.outcomes.frame
    frame = frame[frame["condition"] == EVALUATION]
    return frame.assign(win_rate=pursuer_win_rate(frame)).pivot(index="pursuer", columns="evader",
                                                               values="win_rate")
