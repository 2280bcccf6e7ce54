"""Sizing a run's frame budgets to a wall-clock target from a throughput probe (``skyduel run --minutes``).

The default stays fixed frames (reproducible per machine). ``--minutes M`` is for a user who has M minutes:
it probes this machine, plans the run's wall time with a cost model, and scales the frames per generation
(``frames_per_oracle``) and of the pretraining (``pretrain.frames``) by one factor so the plan comes to M.
The frames it picks are written to the run's ``config.toml`` like any others, so the run can be repeated
by its config; the minutes it takes depend on the machine, and on what else runs on it.

The cost model (``plan_seconds``) takes each best response's seconds on the reference machine of
``benchmarks/README.md`` and divides them by the role's speed on this one:

    speed of a role = probed rate of the role / REFERENCE_PROBE_RATE[role]
    seconds         = (frames / REFERENCE_IN_RUN_RATE[role, kind] + REFERENCE_FIXED_SECONDS[role, kind])
                      / speed of the role

- The probe trains one PPO learner per role with the run's shapes (games per rollout, networks, compiled
  update) against the role's pretraining opponents, for a few rollouts after a warm-up (``probe_rates``).
  Larger networks or more games per rollout slow the probe, and the plan with it.
- ``REFERENCE_IN_RUN_RATE`` and ``REFERENCE_FIXED_SECONDS``: per role and step kind (the pretraining with
  its clone and kickstart, a generation, a hardening exploiter), a line through a step's measured seconds at
  two frame budgets. What grows with the frames (rollouts, updates, checkpoints to score) sits in the rate;
  what does not (start-up, compiles, the clone) in the fixed seconds.
- A generation's two roles train at once with two workers (the longer one counts), one after the other
  with one; the final evaluation and the report, and each hardening round, come on top.

The lines were fitted to two quick-default runs on the reference machine (module constants): 17.2 minutes
for the generations at 4-5M frames per best response, and 8.1 minutes in all at 0.82-1.03M (a
``--minutes 12`` run with the first constants, which planned 12.0: the reason for the second point). For
other selection settings the fixed part is an estimate.
``skyduel run --minutes`` prints the plan before and the minutes taken after.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from skyduel.errors import ConfigError
from skyduel.policy import ROLES, Role, opposite
from skyduel.runner.config import RunConfig

__all__ = ["REFERENCE_FIXED_SECONDS", "REFERENCE_IN_RUN_RATE", "REFERENCE_PROBE_RATE", "RunPlan",
           "plan_seconds", "probe_rates", "size_to_minutes"]

PRETRAIN, GENERATION, EXPLOITER = "pretrain", "generation", "exploiter"

REFERENCE_PROBE_RATE: Mapping[str, float] = {"pursuer": 20_800.0, "evader": 17_350.0}
"""``probe_rates`` of the quick default on the reference machine, idle, as ``--minutes`` meets it (the first
probe in a fresh process; the mean of two on 2026-12-24 at speed line 0.90: pursuer 21,573 and 19,992,
evader 18,215 and 16,488 learner frames per second)."""
# Each (role, kind) below is a line through two quick-default runs on the reference machine: its train steps'
# seconds (progress.json) at 4-5M frames (the run of seed 5, 2026-12-23, nearly alone) and at 0.82-1.03M
# frames (skyduel run --minutes 12, seed 0, 2026-12-24, idle): seconds = fixed + frames / in-run rate.
REFERENCE_IN_RUN_RATE: Mapping[tuple[str, str], float] = {
    ("pursuer", PRETRAIN): 12_620.0, ("pursuer", GENERATION): 17_030.0, ("pursuer", EXPLOITER): 13_600.0,
    ("evader", PRETRAIN): 12_530.0, ("evader", GENERATION): 16_080.0, ("evader", EXPLOITER): 13_150.0}
"""A best response's frames per second over the whole step, past its fixed seconds (reference machine). The
pursuer exploiter (an evader's hardening, with its DAgger clone) has one point: 657-709 s for two 4M
rounds."""
REFERENCE_FIXED_SECONDS: Mapping[tuple[str, str], float] = {
    ("pursuer", PRETRAIN): 43.0, ("pursuer", GENERATION): 20.0, ("pursuer", EXPLOITER): 45.0,
    ("evader", PRETRAIN): 2.0, ("evader", GENERATION): 25.0, ("evader", EXPLOITER): 10.0}
"""A best response's seconds that do not grow with its frames (reference machine), by role and kind."""
REFERENCE_FINAL_SECONDS = 38.0
"""The final evaluation, the agents and the report on the reference machine (33-43 s in the two runs)."""
PROBE_WARMUP_ROLLOUTS = 3
"""Rollouts the probe trains before it times (the compiled update's first calls compile)."""
PROBE_ROLLOUTS = 8
"""Rollouts the probe times per role."""

Rates = Mapping[str, float]
_NO_FOLDER = Path(".")  # the probe's world resolves no learned member


@dataclasses.dataclass(frozen=True)
class RunPlan:
    """What ``--minutes`` chose: the frame scale, the frames, the probe's rates and the planned minutes."""

    minutes: float
    scale: float
    frames_per_oracle: int
    pretrain_frames: int
    rates: dict[str, float]
    planned_minutes: float
    probe_seconds: float

    def describe(self) -> str:
        """One line for the run's log."""
        rates = ", ".join(f"{role} {rate:,.0f}" for role, rate in self.rates.items())
        return (f"--minutes {self.minutes:g}: probed {rates} learner frames/s in {self.probe_seconds:.0f} "
                f"s; {self.frames_per_oracle:,} frames per generation and {self.pretrain_frames:,} of "
                f"pretraining per role (x{self.scale:.2f} the config's), planned {self.planned_minutes:.1f} "
                "min on this machine")

    def record(self, seconds: float | None = None) -> dict[str, Any]:
        """The plan as saved beside the run (``minutes_plan.json``), with the minutes taken if known."""
        data = dataclasses.asdict(self)
        if seconds is not None:
            data["taken_minutes"] = seconds / 60.0
        return data


def _role_steps(config: RunConfig, role: str, scale: float) -> list[tuple[str, float]]:
    """Each best response of ``role`` during the generations: (kind, frames) at frame ``scale``."""
    return [(PRETRAIN, config.pretrain_frames * scale),
            *[(GENERATION, config.frames_per_oracle * scale) for _ in range(config.generations)]]


def _step_seconds(role: str, kind: str, frames: float, rates: Rates) -> float:
    """The model's wall seconds of one best response of ``role`` (module docstring)."""
    speed = float(rates[role]) / REFERENCE_PROBE_RATE[role]
    return (frames / REFERENCE_IN_RUN_RATE[(role, kind)] + REFERENCE_FIXED_SECONDS[(role, kind)]) / speed


def plan_seconds(config: RunConfig, rates: Rates, workers: int, scale: float = 1.0) -> float:
    """The model's wall seconds of ``config`` with every frame budget times ``scale`` on a machine whose
    probe gave ``rates`` (module docstring); ``workers`` >= 2 trains a generation's roles at once."""
    for role in ROLES:
        if rates.get(role.value, 0.0) <= 0.0:
            raise ConfigError(f"plan: no positive probed rate for the {role.value}, got {dict(rates)}")
    slowdown = sum(REFERENCE_PROBE_RATE[r.value] / float(rates[r.value]) for r in ROLES) / len(ROLES)
    steps = {role.value: _role_steps(config, role.value, scale) for role in ROLES}
    total = 0.0
    for index in range(config.generations + 1):
        costs = [_step_seconds(role, *steps[role][index], rates) for role in steps]
        total += max(costs) if workers >= 2 else sum(costs)
    evaluation = config.evaluation
    if evaluation.hardening_rounds > 0:
        exploiters = [opposite(Role(role)).value for role in evaluation.hardening_roles]
        per_round = [_step_seconds(role, EXPLOITER, config.frames_per_oracle * scale, rates)
                     for role in exploiters]
        per_round = per_round * evaluation.hardening_exploiters  # a round's exploiters, every role
        batches = -(-len(per_round) // max(workers, 1))  # trained `workers` at a time
        total += evaluation.hardening_rounds * (max(per_round) * batches if workers >= 2 else sum(per_round))
    return total + REFERENCE_FINAL_SECONDS * slowdown


def _role_ppo(config: RunConfig, role: Role) -> Any:
    """The PPO settings ``role``'s learner trains with in a run of ``config`` (its own game count)."""
    from skyduel.runner.quadrotor import QuadrotorWorld

    return QuadrotorWorld(config, _NO_FOLDER).oracle_context(role).ppo


def _smallest_scale(config: RunConfig) -> float:
    """The scale below which a best response would have fewer rollouts than its checkpoints to score."""
    smallest = 0.0
    for role in ROLES:
        ppo = _role_ppo(config, role)
        rollouts = max(ppo.selection_points, 1) * ppo.frames_per_rollout
        smallest = max(smallest, rollouts / min(config.pretrain_frames, config.frames_per_oracle))
    return smallest


def probe_rates(config: RunConfig, rollouts: int = PROBE_ROLLOUTS,
                warmup: int = PROBE_WARMUP_ROLLOUTS) -> dict[str, float]:
    """Each role's learner frames per second on this machine: a PPO learner of the run's shapes (games per
    rollout, networks, compiled update; no checkpoint selection) against the role's pretraining opponents,
    timed over ``rollouts`` rollouts after ``warmup`` (in this process, one torch thread)."""
    import numpy as np
    import torch

    from skyduel.oracles import make_policy
    from skyduel.oracles.ppo import PPOOracle

    if config.world != "quadrotor":
        raise ConfigError(f"--minutes sizes PPO learners: the {config.world} world has none")
    torch.set_num_threads(1)
    rates = {}
    for role in ROLES:
        ppo = dataclasses.replace(_role_ppo(config, role), selection_points=0)
        names = getattr(config.pretrain, f"{role.value}_opponents")
        opponents = [make_policy(name, ppo.num_envs, config.game, config.seed + index)
                     for index, name in enumerate(names)]
        oracle = PPOOracle(ppo, config.game, progress=False, tensorboard=False)
        oracle.train(role, opponents, np.full(len(opponents), 1.0 / len(opponents)),
                     frames=(warmup + rollouts) * ppo.frames_per_rollout, seed=config.seed)
        timed = oracle.last_trainer.history[warmup:]
        seconds = sum(row["time/rollout_s"] + row["time/update_s"] for row in timed)
        rates[role.value] = len(timed) * ppo.frames_per_rollout / max(seconds, 1e-9)
    return rates


def _round_frames(frames: float, unit: int) -> int:
    """``frames`` rounded to whole rollouts of ``unit`` frames (at least one)."""
    return max(unit, round(frames / unit) * unit)


def size_to_minutes(config: RunConfig, minutes: float, workers: int,
                    probe: Callable[[RunConfig], Rates] | None = None) -> tuple[RunConfig, RunPlan]:
    """``config`` with its frame budgets scaled so the cost model plans ``minutes`` of wall time on this
    machine (``probe`` measures it), and the plan; a target the run's fixed work alone exceeds, or that
    leaves a best response fewer rollouts than its checkpoints, is a ``ConfigError`` naming the minimum."""
    if not math.isfinite(minutes) or minutes <= 0:
        raise ConfigError(f"--minutes: must be a positive number, got {minutes}")
    start = time.perf_counter()
    rates = {role: float(rate) for role, rate in (probe or probe_rates)(config).items()}
    probe_seconds = time.perf_counter() - start
    target = minutes * 60.0 - probe_seconds
    smallest = _smallest_scale(config)
    floor = plan_seconds(config, rates, workers, smallest)
    if target < floor:
        least = (floor + probe_seconds) / 60.0
        raise ConfigError(f"--minutes {minutes:g}: this run needs at least {least:.1f} min on this machine "
                          f"(its fixed work, and {smallest * config.frames_per_oracle:,.0f} frames per "
                          "generation so every scored checkpoint has a rollout); give more minutes or fewer "
                          "generations")
    low, high = smallest, max(2.0 * smallest, 1.0)
    while plan_seconds(config, rates, workers, high) < target:
        high *= 2.0
    for _ in range(60):  # plan_seconds grows with the scale: bisect
        middle = 0.5 * (low + high)
        low, high = (middle, high) if plan_seconds(config, rates, workers, middle) < target else (low, middle)
    unit = math.lcm(*(_role_ppo(config, role).frames_per_rollout for role in ROLES))
    frames = _round_frames(config.frames_per_oracle * low, unit)
    pretrain = _round_frames(config.pretrain_frames * low, unit)
    sized = config.with_changes(frames_per_oracle=frames,
                                pretrain=dataclasses.replace(config.pretrain, frames=pretrain))
    scale = frames / config.frames_per_oracle
    planned = (plan_seconds(sized, rates, workers) + probe_seconds) / 60.0
    return sized, RunPlan(float(minutes), scale, frames, pretrain, rates, planned, probe_seconds)
