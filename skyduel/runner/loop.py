"""The generation loop: pretraining, then per generation and role evaluate -> meta-solve -> train -> append.

Every step has a stable id (``gen03/pursuer/train``), is idempotent, and is recorded in ``progress.json``
only after its results are on disk, so ``run`` resumes a killed run from its first unrecorded step.
Both roles of generation k train against the populations after generation k-1 (asynchronous multi-stage);
the ``latest_sequential`` opponent mode (AMSDRL) instead trains the pursuer against the latest evader and
then the evader against that new pursuer.
"""

from __future__ import annotations

import os
import shutil
import signal
import time
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from skyduel.errors import ConfigError
from skyduel.io import atomic_write_with
from skyduel.policy import ROLES, Role, opposite
from skyduel.runner.backend import Backend, TrainRequest, step_seed, train_all
from skyduel.runner.config import OpponentMode
from skyduel.runner.members import Member, handcrafted_role, learned_name, read_member, write_member_json
from skyduel.runner.mixtures import ROW_SOLVERS, solve_mixture
from skyduel.runner.rundir import RunDirectory
from skyduel.runner.store import export_empirical_games, pursuer_win_rate

__all__ = ["KILL_ENV", "GenerationLoop"]

KILL_ENV = "SKYDUEL_RUNNER_KILL_AT"
"""Test hook: ``<step id>:staged`` or ``<step id>:written`` makes the process SIGKILL itself there."""

TRAINING = "training"
EVALUATION = "evaluation"


def _maybe_kill(point: str) -> None:
    """SIGKILL this process at ``point`` when the test hook names it."""
    if os.environ.get(KILL_ENV) == point:
        os.kill(os.getpid(), signal.SIGKILL)


class GenerationLoop:
    """Runs (or resumes) one run directory to completion."""

    def __init__(self, directory: RunDirectory, backend: Backend,
                 log: Callable[[str], None] | None = None) -> None:
        """Bind the run directory and the backend; ``log`` receives one line per completed step."""
        self.directory = directory
        self.config = directory.config
        self.backend = backend
        self.log = log or (lambda line: None)
        self._clock = time.perf_counter()  # run clock: wall time since the last recorded step
        self.handcrafted = {
            Role.EVADER: [Member.handcrafted(Role.EVADER, name)
                          for name in self.config.pretrain.pursuer_opponents],
            Role.PURSUER: [Member.handcrafted(Role.PURSUER, name)
                           for name in self.config.pretrain.evader_opponents],
        }
        for role, members in self.handcrafted.items():
            for member in members:
                if handcrafted_role(member.name) is not role:
                    raise ConfigError(f"pretrain: {member.name!r} is a {handcrafted_role(member.name).value} "
                                      f"policy, but is listed as an opponent of the {opposite(role).value}")

    # ----- steps ---------------------------------------------------------------------------------

    def _step(self, step: str, action: Callable[[], None], seconds: float | None = None) -> None:
        """Run ``action`` unless ``step`` is recorded, then record it with its wall time.

        ``seconds`` records a time measured by the caller instead (steps whose work ran before, such as
        the oracles trained together by ``_train_roles``).
        """
        if self.directory.progress.done(step):
            return
        start = time.perf_counter()
        action()
        _maybe_kill(f"{step}:written")
        now = time.perf_counter()
        elapsed = now - start if seconds is None else seconds
        self.directory.progress.complete(step, elapsed, wall=now - self._clock)
        self._clock = now
        self.log(f"done {step} ({elapsed:.1f} s)")

    def population(self, role: Role, generation: int) -> list[Member]:
        """Members of ``role`` after ``generation``: handcrafted first, then learned by generation."""
        learned = [m for m in self.directory.learned_members(role) if m.generation <= generation]
        return [*self.handcrafted[role], *learned]

    def _learned(self, role: Role, generation: int) -> Member:
        """The learned member of ``role`` at ``generation`` (it must exist)."""
        member = read_member(self.directory.member_folder(role, learned_name(role, generation)))
        if member is None:
            raise RuntimeError(f"member {role.value}/{learned_name(role, generation)} is missing")
        return member

    def _evaluate(self, pairs: Sequence[tuple[Member, Member]], episodes: int, condition: str,
                  seed: int, chunk: int = 0) -> None:
        """Evaluate the pairs without stored counts, saving after every ``chunk`` pairs (0: all at once)."""
        names = [(pursuer.name, evader.name) for pursuer, evader in pairs]
        missing = set(self.directory.outcomes.missing(names, condition))
        todo = [pair for pair, key in zip(pairs, names, strict=True) if key in missing]
        size = chunk or max(len(todo), 1)
        for start in range(0, len(todo), size):
            rows = self.backend.evaluate(todo[start:start + size], episodes, condition, seed)
            self.directory.outcomes.add(rows)
        self._export_games()

    def _export_games(self) -> None:
        """Mirror the outcomes into ``game/<condition>/`` as egta empirical games."""
        frame = self.directory.outcomes.frame
        names = set(frame["pursuer"]) | set(frame["evader"])
        members = list(self.population(Role.PURSUER, 10**6) + self.population(Role.EVADER, 10**6))
        known = {m.name for m in members}
        members += [Member.handcrafted(handcrafted_role(name), name) for name in sorted(names - known)]
        export_empirical_games(frame, members, self.directory.root / "game", self.config.method.name,
                               self.config.seed)

    def _mixture(self, generation: int, role: Role, opponents: list[Member]) -> None:
        """Evaluate the gen k-1 policy against ``opponents`` and store the meta-solver's mixture."""
        method = self.config.method
        current = self._learned(role, generation - 1)
        trainees = [current]
        if method.meta_solver.name not in ROW_SOLVERS:
            trainees = list(self.population(role, generation - 1))
        pairs = [(t, o) if role is Role.PURSUER else (o, t) for t in trainees for o in opponents]
        seed = step_seed(self.config.seed, f"gen{generation:02d}/{role.value}/evaluate")
        self._evaluate(pairs, self.config.evaluation.training_episodes, TRAINING, seed)
        rates = self.directory.outcomes.win_rates(TRAINING)
        names = [member.name for member in opponents]
        if role is Role.PURSUER:
            payoff = rates.loc[[t.name for t in trainees], names].to_numpy(dtype=np.float64)
        else:
            payoff = 1.0 - rates.loc[names, [t.name for t in trainees]].to_numpy(dtype=np.float64).T
        win_rates = payoff[trainees.index(current)]
        ordered = np.vstack([np.delete(payoff, trainees.index(current), axis=0), win_rates])
        probabilities = solve_mixture(method.meta_solver, role, ordered)
        episodes = np.full(len(opponents), self.config.evaluation.training_episodes)
        self.directory.mixtures.set(generation, role.value, names, probabilities, win_rates, episodes)

    def _train_request(self, generation: int, role: Role, opponents: list[Member]) -> TrainRequest | None:
        """The ``TrainRequest`` of the generation's best response of ``role`` (None: already written)."""
        step = f"gen{generation:02d}/{role.value}/train"
        if read_member(self.directory.member_folder(role, learned_name(role, generation))) is not None:
            return None  # written before a kill, not yet recorded
        mixture = self.directory.mixtures.get(generation, role.value)
        if list(mixture["opponent"]) != [member.name for member in opponents]:
            raise RuntimeError(f"{step}: stored mixture does not match the opponents")
        warm_start = self._learned(role, generation - 1) if generation > 0 else None
        frames = self.config.pretrain_frames if generation == 0 else self.config.frames_per_oracle
        oracle = self.config.pretrain.oracle(role.value) if generation == 0 else "ppo"
        return TrainRequest(role, tuple(opponents), mixture["probability"].to_numpy(), frames, warm_start,
                            step_seed(self.config.seed, step),
                            self.directory.staging_folder(role, learned_name(role, generation)), oracle)

    def _install(self, generation: int, request: TrainRequest, log: pd.DataFrame) -> None:
        """Write the trained member's log and ``member.json``, then move it into the population."""
        role = request.role
        step = f"gen{generation:02d}/{role.value}/train"
        name = learned_name(role, generation)
        staging, warm_start = request.folder, request.warm_start
        atomic_write_with(staging / "train_log.csv", lambda path: log.to_csv(path, index=False))
        write_member_json(staging, Member(role, name, "learned", generation),
                          {"frames": request.frames, "seed": request.seed, "oracle": request.oracle,
                           "warm_start": warm_start.name if warm_start else None,
                           "opponents": [m.name for m in request.opponents],
                           "probabilities": [float(p) for p in request.probabilities]})
        _maybe_kill(f"{step}:staged")
        folder = self.directory.member_folder(role, name)
        if folder.exists():
            shutil.rmtree(folder)
        os.replace(staging, folder)
        self._write_members_table()

    def _train_roles(self, generation: int, opponents: dict[Role, list[Member]]) -> None:
        """Train the unrecorded roles' best responses together (parallel jobs on a distributed backend)."""
        steps = {role: f"gen{generation:02d}/{role.value}/train" for role in opponents}
        roles = [role for role in opponents if not self.directory.progress.done(steps[role])]
        start = time.perf_counter()
        requests = {role: self._train_request(generation, role, opponents[role]) for role in roles}
        todo = [request for request in requests.values() if request is not None]
        own_seconds: dict[Role, float] = {}
        for request, log in zip(todo, train_all(self.backend, todo), strict=True):
            self._install(generation, request, log)
            own_seconds[request.role] = _training_seconds(log)
        self.directory.clear_staging()
        elapsed = time.perf_counter() - start  # the wall time of the roles trained together
        for role in roles:
            # Each role's own training time (its log's clock); the shared wall time when it has none.
            self._step(steps[role], lambda: None, seconds=own_seconds.get(role) or elapsed)
        if roles:
            self.log(f"trained {', '.join(role.value for role in roles)} of generation {generation} "
                     f"({elapsed:.1f} s wall)")

    def _train(self, generation: int, role: Role, opponents: list[Member]) -> None:
        """Train the generation's best response of ``role`` and move it into the population."""
        request = self._train_request(generation, role, opponents)
        if request is not None:
            self._install(generation, request, train_all(self.backend, [request])[0])
            self.directory.clear_staging()

    def _write_members_table(self) -> None:
        """Snapshot both populations to ``game/members.parquet``."""
        rows = [member.to_dict() for role in ROLES for member in self.population(role, 10**6)]
        frame = pd.DataFrame(rows)
        atomic_write_with(self.directory.root / "game" / "members.parquet",
                          lambda path: frame.to_parquet(path, index=False))

    # ----- the loop ------------------------------------------------------------------------------

    def _opponents(self, generation: int, role: Role) -> list[Member]:
        """Opponents of ``role`` at ``generation`` under the configured opponent mode."""
        other = opposite(role)
        if generation == 0:
            return list(self.handcrafted[other])
        if self.config.method.opponents is OpponentMode.LATEST_SEQUENTIAL:
            latest = generation if role is Role.EVADER else generation - 1
            return [self._learned(other, latest)]
        return self.population(other, generation - 1)

    def _generation(self, generation: int) -> None:
        """Run the steps of one generation: both mixtures, then both oracles (parallel jobs when the
        opponent mode makes them independent; AMSDRL trains the evader after the new pursuer)."""
        parallel = self.config.method.opponents is not OpponentMode.LATEST_SEQUENTIAL
        opponents: dict[Role, list[Member]] = {}
        for role in ROLES:
            prefix = f"gen{generation:02d}/{role.value}"
            opponents[role] = self._opponents(generation, role)
            if generation == 0:
                def pretrain_mixture(role: Role = role, opponents: list[Member] = opponents[role]) -> None:
                    count = len(opponents)
                    self.directory.mixtures.set(0, role.value, [m.name for m in opponents],
                                                np.full(count, 1.0 / count), np.full(count, np.nan),
                                                np.zeros(count, dtype=np.int64))
                self._step(f"{prefix}/mixture", pretrain_mixture)
            else:
                self._step(f"{prefix}/mixture", lambda role=role, opponents=opponents[role]:
                           self._mixture(generation, role, opponents))
            if not parallel:
                self._step(f"{prefix}/train", lambda role=role, opponents=opponents[role]:
                           self._train(generation, role, opponents))
        if parallel:
            self._train_roles(generation, opponents)

    def final_pairs(self) -> list[tuple[Member, Member]]:
        """Every final-evaluation matchup: all learned and handcrafted pursuers x all evaders."""
        extra = {Role.PURSUER: [], Role.EVADER: []}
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
        self._evaluate(pairs, self.config.evaluation.final_episodes, EVALUATION, seed, chunk=evaders)

    def run(self, report: Callable[[], None] | None = None, bar: bool = False) -> None:
        """Run every remaining step; ``report`` (if given) builds the report as the last step."""
        from skyduel.progress import progress_bar as tqdm  # bars on a terminal, lines in a log

        generations = range(self.config.generations + 1)
        self._clock = time.perf_counter()
        for generation in tqdm(generations, desc="generations", disable=not bar, unit="gen"):
            self._generation(generation)
        self._step("final/evaluate", self.final_evaluation)
        if report is not None:
            self._step("report", report)

    @property
    def finished(self) -> bool:
        """True when every step, report included, is recorded."""
        return self.directory.progress.done("report")


def _training_seconds(log: pd.DataFrame) -> float | None:
    """A best response's own training time: the last ``time/total_s`` of its log (None without one)."""
    if "time/total_s" not in log or log.empty:
        return None
    value = float(log["time/total_s"].iloc[-1])
    return value if np.isfinite(value) else None


def final_win_rates(directory: RunDirectory) -> pd.DataFrame:
    """Pursuer win rates of the final evaluation (rows pursuers, columns evaders)."""
    frame = directory.outcomes.frame
    frame = frame[frame["condition"] == EVALUATION]
    return frame.assign(win_rate=pursuer_win_rate(frame)).pivot(index="pursuer", columns="evader",
                                                               values="win_rate")
